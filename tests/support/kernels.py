"""The density kernels (core/density_compiled.py) for the tests: numba is required where FIRE_REQUIRE_NUMBA=1
(tools/test.sh sets it: its environments bundle it, as the extension does), else a test of the compiled kernel
is skipped where numba is missing."""

import importlib.util
import os

import pytest

from blender_fire_addon.core import density_compiled

REQUIRE_VARIABLE = "FIRE_REQUIRE_NUMBA"


def require_numba():
    """Skip the calling test where numba is not installed, or fail it there when FIRE_REQUIRE_NUMBA=1."""
    if importlib.util.find_spec("numba") is not None:
        return
    if os.environ.get(REQUIRE_VARIABLE) == "1":
        pytest.fail(f"{REQUIRE_VARIABLE}=1 but numba is not installed in this Python")
    pytest.skip("numba is not installed: the compiled density kernel is not there to test")


def use_kernel(monkeypatch, name: str):
    """Make this process voxelize with kernel ``name`` ('numpy' or 'compiled'; forced, so a compiled kernel
    that fails raises instead of falling back)."""
    monkeypatch.setenv(density_compiled.KERNEL_VARIABLE, name)
