"""core/ is the engine: pure numpy, usable without Blender."""

import pathlib
import subprocess
import sys

CORE = pathlib.Path(__file__).resolve().parents[2] / "blender_fire_addon" / "core"


def test_no_module_under_core_imports_bpy():
    offenders = [p.name for p in CORE.glob("*.py")
                 if any(line.strip().startswith(("import bpy", "from bpy", "import mathutils", "from mathutils"))
                        for line in p.read_text().splitlines())]
    assert offenders == []


def test_core_imports_in_a_python_where_bpy_is_blocked():
    code = ("import sys; sys.modules['bpy'] = None; sys.modules['mathutils'] = None\n"
            "import blender_fire_addon.core as core\n"
            "sim = core.Simulation(core.FireSettings(), [core.SurfaceSource(*core.shapes.plane()[:2])])\n"
            "for _ in range(10): sim.step()\n"
            "print(len(sim.glimmers))")
    root = CORE.parents[1]
    result = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert int(result.stdout.strip()) > 0
