"""Dense references for the engine's grids, by the plainest possible method: every voxel of a small grid
against every glimmer segment (``brute_force_fields``, the fields ``core.density.voxelize`` makes) or every smoke
puff (``brute_force_smoke``, ``core.smoke.voxelize_smoke``'s). Tests on small grids only."""

import math

import numpy as np

from blender_fire_addon.core import DensitySettings, GlimmerFrame, GridSpec, SmokeFrame, flame_detail
from blender_fire_addon.core.density import peak_kept


def brute_force_fields(
    frame: GlimmerFrame, grid: GridSpec, settings: DensitySettings | None = None, *, apply_cutoff: bool = True
) -> dict:
    """The same grids as ``voxelize``, dense, in float64, by the plainest possible method: every voxel of
    the grid against every segment of every glimmer. For tests on small grids only.

    ``apply_cutoff``: drop a glimmer's contribution where it is below ``settings.cutoff``, as voxelize does.
    """
    s = settings or DensitySettings()
    n = grid.shape
    ijk = np.stack(np.meshgrid(*[np.arange(v) for v in n], indexing="ij"), axis=-1).reshape(-1, 3)
    x = grid.voxel_centres(ijk)  # world: the glimmers stay where they are
    # The box clips exactly: a voxel centred outside domain_min … domain_max (the last, partial voxel of an
    # axis) gets nothing.
    local = np.asarray(grid.domain_min) + (ijk + 0.5) * grid.voxel_size
    in_box = np.all(local <= np.asarray(grid.domain_max) + 1e-6 * grid.voxel_size, axis=1)
    q = 1.0 - s.narrow_width
    t_old, t_young = s.temperature_range
    survive = np.ones(len(x))
    survive_flame = np.ones(len(x))
    weight = np.zeros(len(x))
    weighted_youth = np.zeros(len(x))
    weighted_velocity = np.zeros((len(x), 3))
    for gi in range(len(frame)):  # reference: loops over glimmers and segments on purpose
        length = int(frame.lengths[gi])
        if length < 1:
            continue
        p = np.asarray(frame.positions[gi, :length], np.float64)
        v = np.asarray(frame.velocities[gi, :length], np.float64)
        age = min(max(float(frame.age_fraction[gi]), 0.0), 1.0)
        amplitude = min(max(s.amplitude * float(frame.mass[gi]) * (1 - s.amplitude_fade * age), 0.0), s.max_amplitude)
        sigma = s.sigma * s.thickness * (1 + s.sigma_growth * age) * float(frame.scale[gi])
        n_seg = max(length - 1, 1)
        best_r2 = np.full(len(x), np.inf)
        best_s = np.zeros(len(x))
        best_v = np.zeros((len(x), 3))
        best_point = np.zeros((len(x), 3))
        for k in range(n_seg):
            a = p[k]
            b = p[k + 1] if length > 1 else p[k]
            u = b - a
            l2 = float(u @ u)
            # A zero-length segment is its own midpoint (t = ½), as in voxelize.
            t = np.clip((x - a) @ u / l2, 0.0, 1.0) if l2 > 0 else np.full(len(x), 0.5)
            r2 = ((x - a - t[:, None] * u) ** 2).sum(axis=1)
            closer = r2 < best_r2
            best_r2[closer] = r2[closer]
            best_s[closer] = (k + t[closer]) / n_seg
            vb = v[k + 1] if length > 1 else v[k]
            best_v[closer] = v[k] + t[closer, None] * (vb - v[k])
            best_point[closer] = a + t[closer, None] * u
        if length == 1:
            width = np.ones(len(x))
        elif frame.detached[gi]:
            width = 1 - q * np.abs(2 * best_s - 1)
        else:
            width = 1 - q * best_s
        spread2 = (sigma * width) ** 2  # the glimmer's own σ²w²
        f2 = (s.voxel_filter * grid.voxel_size) ** 2
        filtered2 = spread2 + f2 * f2 / (spread2 + f2) if f2 > 0 else spread2
        # The prefilter: μ of the peak kept (density.peak_kept), and the share of the amplitude that keeps the
        # glimmer's density, one for the whole glimmer: ∫ σ²w² ds / ∫ (σ²w² + μ r) ds along the chain, summed on
        # a fine grid of s (density.filtered_share has it in closed form).
        mu = float(peak_kept(sigma, s.voxel_filter * grid.voxel_size))
        along = (np.arange(20000) + 0.5) / 20000
        profile = np.abs(2 * along - 1) if frame.detached[gi] else along
        w_along = np.ones_like(along) if length == 1 else 1 - q * profile
        x_along = (sigma * w_along) ** 2
        share = x_along.sum() / (x_along + mu * f2 * f2 / (x_along + f2)).sum() if f2 > 0 else 1.0
        with np.errstate(divide="ignore", invalid="ignore"):  # a zero-width tip (narrow_width 0, μ 0) adds nothing
            kept = mu + (1 - mu) * spread2 / filtered2
            d = np.where(filtered2 > 0, amplitude * share * kept * np.exp(-best_r2 / (2 * filtered2)), 0.0)
        if apply_cutoff:
            d[d < s.cutoff] = 0.0
        d[~in_box] = 0.0
        if s.detail > 0:  # flame_detail's wrinkles, in the glimmer's own frame
            size = s.detail_size * s.thickness * float(frame.scale[gi])
            phases = flame_detail.glimmer_phases(p[:1], [size], frame.scale[gi : gi + 1], frame.time, s.detail_rise)
            wavelength = np.full(len(x), size)
            offset = (x - best_point).T
            weights = flame_detail.octave_weights(wavelength, grid.voxel_size)
            m = flame_detail.factor(offset, best_s * n_seg, best_s, wavelength, phases.T, weights, s.detail)
            loose = np.full(len(x), bool(frame.detached[gi]) and length > 1)
            point = (x - flame_detail.SPLIT_FOLLOW * best_point).T
            m *= flame_detail.split(
                point,
                best_s,
                wavelength,
                phases.T,
                s.detail,
                loose=loose,
                age=np.full(len(x), age),
                voxel_size=grid.voxel_size,
            )
            m = np.where(d >= flame_detail.FLOOR, flame_detail.fade_in(d, m), 1.0)
            d = np.minimum(d * m, s.max_amplitude)
        youth = (1 - age) * (1 - s.age_along_chain * best_s)
        survive *= 1 - d
        survive_flame *= 1 - d * youth
        w = -np.log1p(-d)  # the glimmer's density weight (its share of −ln(1 − D))
        weight += w
        weighted_youth += w * youth
        weighted_velocity += w[:, None] * best_v
    reached = weight > 0
    safe = np.where(reached, weight, 1.0)
    return {
        "density": (1 - survive).reshape(n),
        "flame": (1 - survive_flame).reshape(n),
        "temperature": np.where(reached, t_old + (t_young - t_old) * weighted_youth / safe, 0.0).reshape(n),
        "velocity": (weighted_velocity / safe[:, None]).reshape(*n, 3),
    }


def brute_force_density(
    frame: GlimmerFrame, grid: GridSpec, settings: DensitySettings | None = None, *, apply_cutoff: bool = True
) -> np.ndarray:
    """Dense reference density D = 1 − Π(1 − dᵢ) on ``grid`` (see brute_force_fields)."""
    return brute_force_fields(frame, grid, settings, apply_cutoff=apply_cutoff)["density"]


def brute_force_smoke(frame: SmokeFrame, grid: GridSpec) -> np.ndarray:
    """Dense reference: every voxel against every puff's exact Gaussian (tests on small grids only)."""
    n = grid.shape
    ijk = np.stack(np.meshgrid(*[np.arange(v) for v in n], indexing="ij"), axis=-1).reshape(-1, 3)
    x = grid.voxel_centres(ijk)
    out = np.zeros(len(x))
    for p, sigma, m in zip(frame.positions, frame.sigmas, frame.masses):  # reference: a loop on purpose
        r2 = ((x - p) ** 2).sum(axis=1)
        out += m * np.exp(-r2 / (2 * sigma * sigma)) / (2 * math.pi * sigma * sigma) ** 1.5
    return out.reshape(n)
