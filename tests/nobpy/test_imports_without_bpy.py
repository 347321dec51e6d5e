"""What must run without Blender does: the engine, the bake's worker and file handling, the preview's
simulation and cache, and the hand-over types between them and the scene reader. A farm node, a test or
the bake's worker thread (which must never call into bpy) imports them where bpy cannot be imported."""

import pathlib
import subprocess
import sys

from blender_fire_addon import bake, preview, scene

PACKAGE = pathlib.Path(__file__).resolve().parents[2] / "blender_fire_addon"

BPY_FREE = [
    "blender_fire_addon",
    *(f"blender_fire_addon.core.{p.stem}" for p in sorted((PACKAGE / "core").glob("*.py")) if p.stem != "__init__"),
    *(f"{package.__name__}.{name}" for package in (scene, bake, preview) for name in package.BPY_FREE),
]
"""The whole engine, and the modules each package of the Blender layer lists as bpy-free (its ``BPY_FREE``)."""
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
