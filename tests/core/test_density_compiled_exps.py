"""The compiled kernel's own exp (density_compiled._exps, issue 29): float64 inside, rounded once to float32, so
its values are float32's nearest to exp but within a hair of halfway; and what the kernel feeds it (−inf past the
box, 0, NaN) gives what the kernel needs."""

import numpy as np

from blender_fire_addon.core import density_compiled as compiled_kernel
from tests.support.kernels import require_numba


def _compiled_exps():
    require_numba()
    compiled_kernel.slab_kernel()
    import numba

    return numba.njit(compiled_kernel._exps_python)


def _exps(exps, values):
    out = np.asarray(values, np.float32).copy()
    scale = np.empty(out.size, np.float64)
    exps(out, out.size, np.empty(out.size, np.float64), scale, scale.view(np.int64))
    return out


def test_the_compiled_exp_is_float32_s_nearest():
    exps = _compiled_exps()
    x = np.concatenate([np.linspace(-30.0, 0.0, 400_001), -np.geomspace(1e-9, 1.0, 10_001)]).astype(np.float32)
    got = _exps(exps, x)
    exact = np.exp(x.astype(np.float64))  # float64 exp: within an ulp of float64, far finer than float32's
    nearest = exact.astype(np.float32)
    relative = np.abs(got.astype(np.float64) - exact) / exact
    assert np.max(relative) < 6e-8  # half of float32's spacing (2⁻²⁴ relatively) and the rounding's hair
    assert np.count_nonzero(got != nearest) <= 2  # a value within 3e-13 of halfway may round the other way


def test_the_compiled_exp_of_the_kernel_s_edge_values():
    exps = _compiled_exps()
    got = _exps(exps, [-np.inf, -1e30, -104.0, 0.0, -0.0, np.nan])
    assert got[0] == 0.0 and got[1] == 0.0 and got[2] == 0.0  # beyond the box, and far below float32's range
    assert got[3] == 1.0 and got[4] == 1.0
    assert not got[5] >= 0.0  # NaN: never a hit (d ≥ cutoff is false)
