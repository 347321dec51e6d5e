"""What must run without Blender does: the engine, the bake's worker and file handling, the preview's
simulation and cache, and the hand-over types between them and the scene reader. A farm node, a test or
the bake's worker thread (which must never call into bpy) imports them where bpy cannot be imported."""

import pathlib
import subprocess
import sys

PACKAGE = pathlib.Path(__file__).resolve().parents[2] / "blender_fire_addon"

BPY_FREE = [
    "blender_fire_addon",
    *(f"blender_fire_addon.core.{p.stem}" for p in sorted((PACKAGE / "core").glob("*.py")) if p.stem != "__init__"),
    "blender_fire_addon.scene.inputs",
    "blender_fire_addon.scene.digest",
    "blender_fire_addon.scene.problems",
    "blender_fire_addon.scene.units",
    "blender_fire_addon.bake.state",
    "blender_fire_addon.bake.job",
    "blender_fire_addon.bake.pipeline",
    "blender_fire_addon.bake.folder",
    "blender_fire_addon.bake.fingerprint",
    "blender_fire_addon.bake.baked_size",
    "blender_fire_addon.bake.cache_options",
    "blender_fire_addon.bake.disk_usage",
    "blender_fire_addon.bake.vdb_io",
    "blender_fire_addon.bake.interrupt",
    "blender_fire_addon.preview.simulation",
    "blender_fire_addon.preview.cache",
]
BLENDER_MODULES = (
    "import bpy",
    "from bpy",
    "import mathutils",
    "from mathutils",
    "import bmesh",
    "from bmesh",
    "import gpu",
    "from gpu",
)


def _module_path(name):
    parts = name.split(".")[1:]
    path = PACKAGE.joinpath(*parts)
    return path / "__init__.py" if path.is_dir() else path.with_suffix(".py")


def test_no_bpy_free_module_imports_blender_at_the_top():
    offenders = [
        name
        for name in BPY_FREE
        if any(line.startswith(BLENDER_MODULES) for line in _module_path(name).read_text().splitlines())
    ]
    assert offenders == []


def test_they_import_in_a_python_where_bpy_is_blocked():
    code = (
        "import sys\n"
        "for name in ('bpy', 'mathutils', 'bmesh', 'gpu'): sys.modules[name] = None\n"
        f"for name in {BPY_FREE!r}: __import__(name)\n"
        "import blender_fire_addon.core as core\n"
        "sim = core.Simulation(core.FireSettings(), [core.SurfaceSource(*core.shapes.plane()[:2])])\n"
        "for _ in range(10): sim.step()\n"
        "print(len(sim.glimmers))"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=PACKAGE.parent, capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr
    assert int(result.stdout.strip()) > 0
