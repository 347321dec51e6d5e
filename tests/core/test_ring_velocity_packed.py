"""Ring vortices' constants made once per step (RingVortices.packed) give the velocities of the per-call form
bit for bit (issue 29: the simulation step's rings, cut)."""

import numpy as np

from blender_fire_addon.core.flow import _TINY, RingVortices, ring_velocity, vortex_profile


def _per_call_ring_velocity(points, rings):
    """ring_velocity as it was: every constant gathered and made again for each call."""
    points = np.asarray(points, dtype=float)
    n = points.shape[0]
    out = np.zeros((n, 3))
    c, a = rings.centres, rings.axes
    bound = rings.ring_radii + rings.reaches
    score = points @ (2.0 * c.T) + (bound * bound - np.einsum("ij,ij->i", c, c))
    pi, ei = np.nonzero(score > np.einsum("ij,ij->i", points, points)[:, None])
    o = points[pi] - c[ei]
    axis = a[ei]
    height = np.einsum("ij,ij->i", o, axis)
    radial = o - height[:, None] * axis
    rho = np.sqrt(np.einsum("ij,ij->i", radial, radial))
    unit_radial = radial / np.maximum(rho, _TINY)[:, None]
    d_rho = rho - rings.ring_radii[ei]
    s = np.sqrt(d_rho * d_rho + height * height)
    speed = vortex_profile(s, rings.powers[ei], rings.reaches[ei], rings.core_radii[ei], rings.falloffs[ei])
    per_s = speed / np.maximum(s, _TINY)
    v = (height * per_s)[:, None] * unit_radial - (d_rho * per_s)[:, None] * axis
    for axis_index in range(3):
        out[:, axis_index] = np.bincount(pi, weights=v[:, axis_index], minlength=n)
    return out


def _rings(rng, k):
    axes = rng.standard_normal((k, 3))
    axes /= np.linalg.norm(axes, axis=1)[:, None]
    radii = rng.uniform(0.05, 0.6, k)
    return RingVortices(
        rng.uniform(-0.5, 0.5, (k, 3)),
        axes,
        radii,
        rng.uniform(-2.0, 2.0, k),
        radii * rng.uniform(0.05, 1.2, k),  # cores narrower and wider than the reach (both fade widths)
        radii * rng.uniform(0.1, 1.0, k),
        radii * rng.uniform(0.3, 0.99, k),
    )


def test_packed_rings_give_the_per_call_velocities_bit_for_bit():
    rng = np.random.default_rng(29)
    for k in (1, 2, 7):
        rings = _rings(rng, k)
        near = rng.integers(0, k, 3000)  # round the rings, within and beyond their bounds
        points = (
            rings.centres[near] + rng.uniform(-1.2, 1.2, (3000, 3)) * (rings.ring_radii + rings.reaches)[near, None]
        )
        first = ring_velocity(points, rings)
        want = _per_call_ring_velocity(points, rings)
        assert np.count_nonzero(want) > 300  # the points reach the rings
        assert np.array_equal(first.view(np.uint64), want.view(np.uint64))
        # The constants are made once and used again: the next call on other points is still the same.
        again = rng.uniform(-1.2, 1.2, (500, 3))
        assert rings.packed() is rings.packed()
        assert np.array_equal(
            ring_velocity(again, rings).view(np.uint64), _per_call_ring_velocity(again, rings).view(np.uint64)
        )
