"""The compiled density kernel loads ahead of a session's first bake in Blender's interface (bake/session.py's
timer), not in background mode, where the bake loads it as it starts (bake/job.py)."""

import bpy

from blender_fire_addon.bake import session
from blender_fire_addon.core import density_compiled
from tests.support.kernels import require_numba


def test_background_mode_registers_no_load_timer_and_the_timer_loads_the_kernel(addon):
    require_numba()
    assert bpy.app.background
    assert not bpy.app.timers.is_registered(session._load_kernel_when_idle)
    assert session._load_kernel_when_idle() is None  # a timer that runs once
    assert density_compiled.slab_kernel() is not None  # the load it started, waited for: the compiled kernel
    assert density_compiled.load_seconds() is not None
