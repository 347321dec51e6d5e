"""The compiled density kernel loaded ahead of a session's first bake (core/density_compiled.py,
``load_in_background``): in a thread of its own, once, the same kernel a frame then voxelizes with; never when numpy
is forced."""

import os
import subprocess
import sys

from blender_fire_addon.core import density_compiled as compiled_kernel
from tests.support.kernels import require_numba

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

LOAD_THEN_VOXELIZE = (
    "import sys, threading\n"
    "from blender_fire_addon.core import density_compiled as k\n"
    "from blender_fire_addon.core.density import voxelize\n"
    "from blender_fire_addon.core.grid import GridSpec\n"
    "from tests.support.frames import make_frame, vertical_chain\n"
    "started = k.load_in_background()\n"
    "again = k.load_in_background()\n"
    "loading = [t.name for t in threading.enumerate() if t.name == 'glimmer-fire-kernel-load']\n"
    "v = voxelize(make_frame([vertical_chain()]), GridSpec(0.02, (-0.2, -0.2, -0.1), (0.2, 0.2, 0.5)))\n"
    "print(started, again, len(loading), v.stats['kernel'], 'numba' in sys.modules, k.load_seconds() is not None,"
    " k.load_in_background())\n"
)


def _run(code, kernel):
    result = subprocess.run(
        [sys.executable, "-c", code],
        cwd=ROOT,
        env={**os.environ, compiled_kernel.KERNEL_VARIABLE: kernel},
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    return result.stdout.split()


def test_the_kernel_loads_once_in_a_thread_and_the_first_frame_uses_it():
    require_numba()
    started, again, threads, kernel, numba_loaded, loaded, after = _run(LOAD_THEN_VOXELIZE, "")
    assert (started, again, threads) == ("True", "False", "1")  # one thread, started once
    assert (kernel, numba_loaded, loaded) == ("compiled", "True", "True")  # the frame waited for it and used it
    assert after == "False"  # chosen: nothing more to load


def test_nothing_loads_when_numpy_is_forced():
    started, again, threads, kernel, numba_loaded, loaded, after = _run(LOAD_THEN_VOXELIZE, "numpy")
    assert (started, threads, kernel, numba_loaded, loaded) == ("False", "0", "numpy", "False", "False")
