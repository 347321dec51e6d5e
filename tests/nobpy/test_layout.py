"""The Blender layer's dependencies run one way, and no imports go round in a circle.

    addon → operators, panels → properties → preview, bake, versioning → content → scene → core

(the preview may ask ``bake.state`` whether a bake runs and write its volume with ``bake.vdb_io``, nothing
else of the bake). Imports inside functions count too: a deferred import is still a dependency.
"""

import ast
import pathlib

PACKAGE = pathlib.Path(__file__).resolve().parents[2] / "blender_fire_addon"

LAYERS = {
    "core": 0,
    "scene": 1,
    "content": 2,
    "bake": 3,
    "preview": 3,
    "versioning": 3,
    "properties": 4,
    "operators": 5,
    "panels": 5,
    "addon": 6,
}
ALLOWED_ACROSS = {("preview", "bake.state"), ("preview", "bake.vdb_io")}
"""Imports between packages of the same layer that are allowed (module of the target named)."""


def _module_name(path: pathlib.Path) -> str:
    parts = path.relative_to(PACKAGE).with_suffix("").parts
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path: pathlib.Path, name: str) -> set:
    """The package's modules that ``path`` (module ``name``) imports, anywhere in it."""
    is_package = path.name == "__init__.py"
    here = name.split(".") if name else []
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level:
            base = here if is_package else here[:-1]
            base = base[: len(base) - (node.level - 1)] if node.level > 1 else base
            target = [*base, *(node.module.split(".") if node.module else [])]
            for alias in node.names:  # "from . import x" may name a module
                candidate = ".".join([*target, alias.name])
                found.add(candidate if _exists(candidate) else ".".join(target))
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
            for full in names:
                if full.startswith("blender_fire_addon."):
                    found.add(full.removeprefix("blender_fire_addon."))
    return {f for f in found if f and f != name}


def _exists(module: str) -> bool:
    path = PACKAGE.joinpath(*module.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def _graph() -> dict:
    graph = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        if "presets" in path.relative_to(PACKAGE).parts:  # preset files are data Blender runs
            continue
        name = _module_name(path)
        graph[name] = _imports(path, name)
    return graph


def _top(module: str) -> str:
    return module.split(".")[0] if module else ""


def test_the_graph_sees_the_packages():
    graph = _graph()
    assert {
        "core.simulation",
        "scene.reader",
        "bake.session",
        "preview.live",
        "content.material",
        "properties",
        "operators.bake",
        "panels.physics",
        "addon",
    } <= graph.keys()
    assert "scene.reader" in graph["bake.session"] and "bake.state" in graph["preview.live"]


def test_no_import_cycle():
    graph = _graph()
    state, cycles = {}, []

    def visit(node, stack):
        state[node] = "open"
        for target in sorted(graph.get(node, ())):
            if target not in graph:
                continue
            if state.get(target) == "open":
                cycles.append(stack[stack.index(target) :] + [target])
            elif target not in state:
                visit(target, [*stack, target])
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    assert cycles == []


def test_dependencies_run_one_way():
    wrong = []
    for module, targets in _graph().items():
        source = _top(module)
        if source not in LAYERS:
            continue
        for target in targets:
            top = _top(target)
            if top == source or top not in LAYERS:
                continue
            if LAYERS[top] < LAYERS[source] or (source, target) in ALLOWED_ACROSS:
                continue
            wrong.append(f"{module} → {target}")
    assert wrong == []
