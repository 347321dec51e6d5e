"""The fire's density field (paper §3.4, model-notes §5): glimmers → sparse voxel grids.

Per glimmer, at a voxel centre x::

    d(x) = A · exp(−r² / (2 · (σ · thickness · w(s))²))

r is the distance from x to the chain's closest segment (particles 0 … length−1; a length-1 glimmer is a
point). s ∈ [0, 1] is where x projects along the chain: s = (k + t) / n_segments for the closest segment k
and the clamped projection t ∈ [0, 1] on it. The width w(s) is the paper's linear disturbance:

* attached glimmer: w = 1 − (1 − narrow_width) · s          wide at the base, narrow at the top;
* detached glimmer: w = 1 − (1 − narrow_width) · |2s − 1|   widest at mid-length, narrow at both ends;
* point glimmer (length 1): w = 1 (it has no direction to narrow along).

Age a = ``age_fraction`` ∈ [0, 1] fades a glimmer out smoothly instead of thinning it to a line:
A = amplitude · mass · (1 − amplitude_fade · a), clamped to [0, max_amplitude], and
σ(a) = sigma · (1 + sigma_growth · a).

Glimmers combine without saturating, D = 1 − Π(1 − dᵢ) (the paper's D += d·(1 − D), in any order): we sum
−ln(1 − dᵢ) per voxel with ``np.bincount`` and take D = 1 − exp(−Σ) at the end. The grids are stored in
8³ tiles that the fire touches, and a glimmer is evaluated on 4³ bricks of them, only on the bricks within
reach of one of its segments (where d can reach the cutoff) and there only against the segments that can be
the closest one, so cost and memory follow the fire, not the domain. The grid is cut into slabs along x
(``voxelize_slabs``) that are evaluated and handed on one by one, so a frame's working memory is bounded
whatever the resolution.

Two kernels make the same grids: the numpy one here (the reference, vectorised over pairs), and the same
planning and evaluation in compiled loops (``core/density_compiled.py``, numba), used where numba imports
and compiles (``GLIMMER_FIRE_KERNEL`` forces either): its grids differ from numpy's only by float rounding in
exp, log and sin (within 10⁻⁶ of each grid's largest value, tests/core/test_density_compiled.py), with the same
tiles and counts. Frames with obstacles keep the numpy evaluation (the shadow test works on its hits).

Grids written besides ``density`` (all float32). "Density-weighted" means weighted by each glimmer's share
of the optical depth, wᵢ = −ln(1 − dᵢ) (≈ dᵢ; Σ wᵢ = −ln(1 − D)):

* ``flame``: 1 − Π(1 − dᵢ · youthᵢ), youth = (1 − age_fraction) · (1 − age_along_chain · s): the density of
  young gas, ≤ density. Drive emission strength with it: it fades with age and towards the edges. The
  factor in s (the position along the chain, 0 at the base) makes gas older downstream, as it is: a chain
  is the path gas takes from the burning surface, so its base is fresh gas and its tip gas that has risen
  for the chain's length (a point glimmer counts as s = ½). With ``DensitySettings.flame_shell`` K > 0 each
  glimmer's term is d · youth · G (1 − K p) instead, at most d (p its own profile, 1 on its chain): the
  luminous part a sheet round each glimmer rather than a filled blob (off in the add-on's domains for now:
  DOMAIN_FLAME_SHELL).
* ``temperature``: Kelvin. T = T_old + (T_young − T_old) · (density-weighted mean youth) where any glimmer
  reaches, 0 elsewhere. Feed it to a Blackbody node, or to Principled Volume's Temperature Attribute with
  the Temperature socket at 1 (Cycles multiplies the two). Principled Volume's emission is not scaled by
  density, so scale it by ``flame`` or ``density`` in the material.
* ``velocity``: m/s, world axes; the density-weighted mean gas velocity, each glimmer's velocity taken
  along its closest segment (linear between the two particles). For motion blur.

Voxel (i, j, k) is centred at ``domain_min + (ijk + 0.5) · voxel_size`` in the grid's space: the world, or
an oriented box's own frame (``GridSpec.grid_to_world``, a rotation and a translation: a rotated domain, or
one that moves during a bake, gets a grid of its own each frame). The box clips the fire exactly: a voxel
holds density only if its centre lies inside domain_min … domain_max.
"""

from __future__ import annotations

import math
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace

import numpy as np

from . import density_compiled, flame_detail
from .frame import GlimmerFrame
from .grid import TILE, TILE_VOXELS, GridSpec, SparseVolume
from .obstacles import ObstacleShadow
from .validation import FireSettingsError, check_number, check_range

_TILE_SHIFT = 3  # log2(TILE): a voxel index's tile by a shift

_CLAMP_BIAS = np.float32(1 + 2e-6)
_CLAMP_EPS = _CLAMP_BIAS - np.float32(1.0)  # exact: 1 + _CLAMP_EPS is _CLAMP_BIAS

DOMAIN_FLAME_SHELL = 0.0
"""DensitySettings.flame_shell of the add-on's domains: off (the paper's filled glimmers) until a strength
passes every look test on both Blenders. Measured in test_hero_look's framing (s41): K 0.9, G 1.8 lowers the
worst edges on frames 28, 32 and 36 (5.2) from 0.51, 0.63, 0.26 to 0.43, 0.49, 0.23 on the Campfire and from
0.16, 0.42, 0.67 to 0.13, 0.35, 0.34 on the Torch, but on 4.5 the default cube's median saturation falls to
0.597 (test_look asks 0.6) and twice the resolution shows 2 % less edge density (0.198 → 0.194); K 0.6, G 1.43
keeps the saturation and misses the edge density by 0.3 %; K 0.9, G 1.5 the other way round (0.590)."""
DOMAIN_FLAME_SHELL_GAIN = 1.0
"""DensitySettings.flame_shell_gain of the add-on's domains (1 / (1 − K / 2) keeps the flame: 1.8 for 0.9)."""


def _flame_shell_constants(g):
    """(G, G·K) in float32, as both kernels use them: the flame share is d · youth · (G − G·K · p)
    (DensitySettings.flame_shell)."""
    return np.float32(g.flame_shell_gain), np.float32(g.flame_shell_gain * g.flame_shell)


# ---------------------------------------------------------------------------------------------- settings
@dataclass(frozen=True)
class DensitySettings:
    """How a glimmer turns into density (paper §3.4). Lengths in metres."""

    thickness: float = 0.15
    """Distance scale of a glimmer, metres, in the reference fire (a glimmer of ``GlimmerFrame.scale`` k is
    k times as thick): with sigma 0.5 a newborn glimmer's density falls to 61 % of its peak at thickness / 2
    from the chain, at the wide end — the width of a flame tongue. 15 cm makes a handful of tongues across
    the reference fire, 1 m wide."""
    narrow_width: float = 0.3
    """Width at the narrow end(s) as a fraction of the widest part (1 = a tube of constant width)."""
    sigma: float = 0.5
    """Gaussian σ of a newborn glimmer, in units of thickness."""
    sigma_growth: float = 0.5
    """σ grows to sigma · (1 + sigma_growth) at the end of a glimmer's life, so it fades out wide."""
    amplitude: float = 0.6
    """Peak density of a newborn glimmer of mass 1 (clamped to max_amplitude)."""
    amplitude_fade: float = 1.0
    """Fraction of the amplitude lost over a life: A = amplitude · mass · (1 − amplitude_fade · age)."""
    max_amplitude: float = 0.99
    """Upper clamp of A; below 1 so that −ln(1 − d) stays finite."""
    cutoff: float = 1e-3
    """A glimmer is not evaluated where its density is below this (it sets the neighbourhood's size)."""
    temperature_range: tuple = (800.0, 2000.0)
    """Kelvin written for the oldest and the youngest gas (dull red … orange-yellow blackbody)."""
    age_along_chain: float = 0.0
    """Share of a glimmer's youth lost from its base to its tip (0: the same youth all along): young gas at
    the base of the flame, older towards the tips, for the ``flame`` and ``temperature`` grids."""
    voxel_filter: float = 0.5
    """Smallest spread a glimmer gets on the grid, in voxels, so glimmers thinner than a voxel do not alias
    (flicker and jump between voxel centres). With f = voxel_filter · voxel size and x = (σ·w)², a
    glimmer's spread becomes √(x + f⁴ / (x + f²)): f for a glimmer of no width, (σ·w) widened by under 1 %
    once it is 3 f wide (a smooth max of σ·w and f, so only glimmers thinner than the grid are smoothed
    and a tongue keeps its taper). The glimmer's whole amplitude is scaled by one factor, the mean of x over
    the mean of spread² along its chain (``filtered_share``), which keeps the density it makes in all: a
    coarse grid shows a softer version of the same fire, with the same light, and as tall, since its thin
    tips keep the peak of the rest of the glimmer (scaled point by point, by x / spread², they fell under
    the visible density and the top dropped with the grid). 0 switches it off."""
    detail: float = 0.0
    """Strength of the detail below a glimmer's width (core/flame_detail.py): wrinkles and sheets carried in
    each glimmer's own frame, as many octaves as the grid resolves, so a finer grid shows finer flames. 0
    (the default here; the add-on's domains use more): smooth tubes, the paper's glimmers."""
    detail_size: float = 1.5
    """Wavelength of the coarsest detail across a glimmer, in glimmer thicknesses."""
    detail_rise: float = 0.08
    """Seconds the detail takes to climb one chain segment (the chain step of the reference fire: it climbs
    with the gas)."""
    flame_shell: float = 0.0
    """How hollow each glimmer's luminous part is, K: its share of the ``flame`` grid is G · (1 − K · p) of its
    young density, p = exp(−r²/2S) its own profile (1 on its chain, → 0 outwards), G ``flame_shell_gain``,
    and at most its density. Soot glows in a thin sheet round a flame's fuel-rich inside, so a tongue's
    flame lies at its surface and its inside is seen through two thin walls: seen along a tangent to the
    sheet, a tongue's edge is its brightest part (limb brightening), and where glimmers cross inside the
    body their sheets show as folds. 0: the paper's filled glimmers. The density (the smoke's opacity),
    temperature and velocity do not change."""
    flame_shell_gain: float = 1.0
    """G of ``flame_shell``: 1 / (1 − K / 2) keeps a straight glimmer's flame over its cross-section."""

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "thickness", check_number("thickness", self.thickness, low=0, high=1e3, low_open=True))
        set_(self, "narrow_width", check_number("narrow_width", self.narrow_width, low=0, high=1))
        set_(self, "sigma", check_number("sigma", self.sigma, low=0, high=100, low_open=True))
        set_(self, "sigma_growth", check_number("sigma_growth", self.sigma_growth, low=0, high=100))
        set_(self, "amplitude", check_number("amplitude", self.amplitude, low=0, high=1e3))
        set_(self, "amplitude_fade", check_number("amplitude_fade", self.amplitude_fade, low=0, high=1))
        set_(
            self,
            "max_amplitude",
            check_number("max_amplitude", self.max_amplitude, low=0, high=0.999999, low_open=True),
        )
        set_(self, "cutoff", check_number("cutoff", self.cutoff, low=1e-9, high=0.5))
        set_(self, "temperature_range", check_range("temperature_range", self.temperature_range, low=0, high=1e5))
        set_(self, "voxel_filter", check_number("voxel_filter", self.voxel_filter, low=0, high=10))
        set_(self, "age_along_chain", check_number("age_along_chain", self.age_along_chain, low=0, high=1))
        set_(self, "detail", check_number("detail", self.detail, low=0, high=10))
        set_(self, "detail_size", check_number("detail_size", self.detail_size, low=0, high=100, low_open=True))
        set_(self, "detail_rise", check_number("detail_rise", self.detail_rise, low=0, high=100, low_open=True))
        set_(self, "flame_shell", check_number("flame_shell", self.flame_shell, low=0, high=1))
        set_(self, "flame_shell_gain", check_number("flame_shell_gain", self.flame_shell_gain, low=0, high=10))


def filtered_spread2(spread2, filter2):
    """A glimmer's squared spread on the grid, x + f⁴/(x + f²) for x = (σ·w)², f² = ``filter2`` (see
    DensitySettings.voxel_filter); x itself when the filter is off."""
    if filter2 <= 0:
        return spread2
    return spread2 + filter2 * filter2 / (spread2 + filter2)


PEAK_KEPT_BELOW = 1.5
"""A glimmer whose σ (its widest, before the width profile) is at most this many filters f (DensitySettings.
voxel_filter: f is half a voxel by default) keeps its peak all along its chain on the grid (``peak_kept``)."""
PEAK_KEPT_UNTIL = 3.0
"""… and from this many filters on, the prefilter scales it point by point (x / S) as it did before issue 27:
such a glimmer is smoothed only at its tip, which stays above the visible density anyway."""


def peak_kept(sigma_m, filter_m: float):
    """μ ∈ [0, 1] per glimmer of σ ``sigma_m`` (metres) under a prefilter of ``filter_m`` metres: how much of
    its peak it keeps where the prefilter widens it. On the grid its density at width w is A · share · (x + μ
    r) / S · exp(−r²/2S), x = σ²w², r = f⁴/(x + f²), S = x + r (``filtered_share``): μ = 0 scales it point by
    point, x / S, which keeps the density across the chain but leaves a glimmer thinner than the grid with
    thin tips under the visible density, so the visible top fell with the Resolution (issue 27: 0.79 of its
    128-voxel height at 32); μ = 1 keeps the same peak to its tip and scales the whole glimmer instead. 1 up
    to PEAK_KEPT_BELOW filters, 0 from PEAK_KEPT_UNTIL, smooth between; 0 with the filter off."""
    sigma_m = np.asarray(sigma_m, np.float64)
    if filter_m <= 0:
        return np.zeros_like(sigma_m)
    t = np.clip((PEAK_KEPT_UNTIL - sigma_m / filter_m) / (PEAK_KEPT_UNTIL - PEAK_KEPT_BELOW), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def filtered_share(sigma2, filter2, narrow_width: float, profiled, kept=0.0):
    """The share of its amplitude a glimmer of squared σ ``sigma2`` keeps under the prefilter f² =
    ``filter2`` (DensitySettings.voxel_filter) with ``kept`` μ of its peak (``peak_kept``): ∫ x ds / ∫ (x +
    μ r) ds along its chain, x = σ²w², r = f⁴/(x + f²), so that its density summed over the whole glimmer,
    A · share · 2π ∫ (x + μ r) ds, is the unfiltered 2π A ∫ x ds (at μ = 0 the share is 1 and x / S keeps
    it point by point). ``profiled`` (G,) bool: the glimmer has the width profile (a chain; a point glimmer
    has w = 1). Along a chain w runs linearly over [1 − q, 1], q = 1 − narrow_width (once, or down and back
    for a detached one), so the means over s are means over w, in closed form: ∫ f⁴ / (σ²w² + f²) dw =
    (f³/σ) atan(σw/f). 1 where the filter is off."""
    sigma2 = np.asarray(sigma2, np.float64)
    if filter2 <= 0:
        return np.ones_like(sigma2)
    kept = np.asarray(kept, np.float64)
    q = 1.0 - narrow_width
    f = math.sqrt(filter2)
    sigma = np.sqrt(sigma2)
    with np.errstate(divide="ignore", invalid="ignore"):
        plain = sigma2 / (sigma2 + kept * (filtered_spread2(sigma2, filter2) - sigma2))  # w = 1 throughout
        if q > 0:
            mean_x = sigma2 * (1.0 - (1.0 - q) ** 3) / (3.0 * q)
            mean_rest = filter2 * f / (q * sigma) * (np.arctan(sigma / f) - np.arctan(sigma * (1.0 - q) / f))
            plain = np.where(np.asarray(profiled, bool), mean_x / (mean_x + kept * mean_rest), plain)
    return np.where(sigma2 > 0, plain, np.where(kept > 0, 0.0, 1.0))


# ---------------------------------------------------------------------------------------------- glimmers
@dataclass
class _Glimmers:
    """Per-glimmer quantities of one frame, for the glimmers that reach the domain: float32 for the
    broadcast work, float64 where small arrays feed it (see _evaluate)."""

    index: np.ndarray  # (G,) rows of the frame
    seg_start: np.ndarray  # (G, S, 3) float64 segment starts
    seg_mid: np.ndarray  # (G, S, 3) float64 segment midpoints (distances are taken from them: see _evaluate)
    seg_dir: np.ndarray  # (G, S, 3) float64 segment vectors (end − start)
    seg_len2: np.ndarray  # (G, S) float32 squared lengths
    seg_reach: np.ndarray  # (G, S) float64 metres from a segment beyond which d < cutoff (−inf: no segment)
    n_segments: np.ndarray  # (G,) int, ≥ 1 (a point glimmer has one zero-length segment)
    amplitude: np.ndarray  # (G,)
    sigma2: np.ndarray  # (G,) (σ · thickness)² in m², before the width profile
    profile_scale: np.ndarray  # (G,) α/n_segments: |α s − β| = |kt · α/n − β| with kt = k + t
    profile_offset: np.ndarray  # (G,) β
    peak_kept: np.ndarray  # (G,) float32 μ: the prefilter scales d by μ + (1 − μ) x / S (see peak_kept)
    narrowing: np.float32  # q = 1 − narrow_width: w = 1 − q |α s − β|
    youth: np.ndarray  # (G,) 1 − age_fraction
    youth_loss: np.ndarray  # (G,) age_along_chain / n_segments: youth × (1 − youth_loss · kt) along the chain
    vel_start: np.ndarray  # (G, S, 3) gas velocity at each segment's start
    vel_delta: np.ndarray  # (G, S, 3) velocity change along each segment
    box_origin: np.ndarray  # (G, 3) int64 first voxel of the glimmer's evaluation box
    box_shape: np.ndarray  # (G, 3) int64 voxels per axis of that box
    detail: float = 0.0  # DensitySettings.detail (0: no flame_detail factor)
    detail_wavelength: np.ndarray | None = None  # (G,) float32 metres, octave 0 (flame_detail)
    detail_phase: np.ndarray | None = None  # (OCTAVES · WAVES + SPLIT_WAVES, G) float32 the glimmers' phases
    split_directions: np.ndarray | None = None  # (SPLIT_WAVES, 3) float64 the split's waves in the grid's space
    detail_weight: np.ndarray | None = None  # (OCTAVES, G) float32 their octaves' a_o on this grid
    max_amplitude: float = 1.0  # DensitySettings.max_amplitude: a glimmer's d after the detail factor
    flame_shell: float = 0.0  # DensitySettings.flame_shell K (0: the filled flame)
    flame_shell_gain: float = 1.0  # DensitySettings.flame_shell_gain G


def glimmer_parameters(frame: GlimmerFrame, s: DensitySettings, filter_m: float = 0.0):
    """Amplitude (the prefilter's share, ``filtered_share`` at ``peak_kept``, included for a filter of
    ``filter_m`` metres), σ (metres, before the width profile), profile and reach (at the widest point,
    prefilter included) of every glimmer of the frame; the volume preview's blobs (core/preview_density.py)
    share them."""
    age = np.clip(np.asarray(frame.age_fraction, np.float64), 0.0, 1.0)
    amplitude = np.clip(
        s.amplitude * np.asarray(frame.mass, np.float64) * (1.0 - s.amplitude_fade * age), 0.0, s.max_amplitude
    )
    sigma_m = s.sigma * s.thickness * (1.0 + s.sigma_growth * age) * np.asarray(frame.scale, np.float64)
    lengths = np.asarray(frame.lengths, np.int64)
    n_segments = np.maximum(lengths - 1, 1)
    point = lengths <= 1
    detached = np.asarray(frame.detached, bool)
    alpha = np.where(point, 0.0, np.where(detached, 2.0, 1.0))
    beta = np.where(point, 0.0, np.where(detached, 1.0, 0.0))
    amplitude = amplitude * filtered_share(
        sigma_m**2, filter_m**2, s.narrow_width, alpha > 0, peak_kept(sigma_m, filter_m)
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        reach = np.sqrt(filtered_spread2(sigma_m**2, filter_m**2)) * np.sqrt(
            2.0 * np.log(np.maximum(amplitude, s.cutoff) / s.cutoff)
        )
    return amplitude, sigma_m, n_segments, point, alpha, beta, reach


def _segments(frame: GlimmerFrame):
    """(start (G, S, 3), end (G, S, 3)) with S = max(P − 1, 1); a length-1 glimmer's segment 0 is its point."""
    p = np.asarray(frame.positions)
    start = p[:, :-1] if p.shape[1] > 1 else p
    end = p[:, 1:] if p.shape[1] > 1 else p
    end = np.where((np.asarray(frame.lengths) <= 1)[:, None, None], start, end)
    return start, end


def _segment_width_max(n_segments, alpha, beta, q, count):
    """(G, S) largest width 1 − q·|α s − β| over each segment's s-interval [k/n, (k+1)/n]."""
    k = np.arange(count)[None, :]
    s0 = k / n_segments[:, None]
    s1 = (k + 1) / n_segments[:, None]
    closest = np.maximum(0.0, np.maximum(alpha[:, None] * s0 - beta[:, None], beta[:, None] - alpha[:, None] * s1))
    return 1.0 - q * closest


def _prepare(frame: GlimmerFrame, grid: GridSpec, s: DensitySettings):
    filter_m = s.voxel_filter * grid.voxel_size
    amplitude, sigma_m, n_segments, point, alpha, beta, reach = glimmer_parameters(frame, s, filter_m)
    start, end = _segments(frame)
    count = start.shape[1]
    valid = np.arange(count)[None, :] < n_segments[:, None]
    live = (amplitude >= s.cutoff) & (np.asarray(frame.lengths) >= 1)

    # Each segment's reach: σ at its widest point on the segment, prefilter included — beyond it d < cutoff.
    # The glimmer's box is the union of the segments' bounding boxes grown by their reach. The filtered
    # spread grows with σ·w and the amplitude (its filtered_share included) is the same all along, so this bounds it.
    width_max = _segment_width_max(n_segments, alpha, beta, 1.0 - s.narrow_width, count)
    with np.errstate(divide="ignore", invalid="ignore"):
        widest = (
            np.sqrt(filtered_spread2((sigma_m[:, None] * width_max) ** 2, filter_m**2))
            / np.sqrt(filtered_spread2(sigma_m**2, filter_m**2))[:, None]
        )
    seg_reach = reach[:, None] * widest
    seg_lo = np.minimum(start, end) - seg_reach[..., None]
    seg_hi = np.maximum(start, end) + seg_reach[..., None]
    lo = np.where(valid[..., None], seg_lo, np.inf).min(axis=1)
    hi = np.where(valid[..., None], seg_hi, -np.inf).max(axis=1)
    dmin = np.asarray(grid.domain_min)
    h = grid.voxel_size
    n = np.asarray(grid.inside_shape)  # only voxels centred inside the box: the box clips exactly
    with np.errstate(invalid="ignore"):
        first = np.maximum(np.ceil((lo - dmin) / h - 0.5), 0)
        last = np.minimum(np.floor((hi - dmin) / h - 0.5), n - 1)
    live &= np.all(np.isfinite(first) & np.isfinite(last) & (first <= last), axis=1)

    idx = np.flatnonzero(live)
    first = first[idx].astype(np.int64)
    shape = last[idx].astype(np.int64) - first + 1
    sel = (idx,)
    f32 = np.float32
    a = start[sel].astype(np.float64)
    u = end[sel].astype(np.float64) - a
    vel = np.asarray(frame.velocities)
    v_start = vel[:, :count] if vel.shape[1] > count else vel[:, :1].repeat(count, axis=1)
    v_end = vel[:, 1 : count + 1] if vel.shape[1] > count else v_start
    v_end = np.where(point[:, None, None], v_start, v_end)
    return _Glimmers(
        index=idx,
        seg_start=a,
        seg_mid=a + 0.5 * u,
        seg_dir=u,
        seg_len2=np.einsum("gki,gki->gk", u, u).astype(f32),
        seg_reach=np.where(valid[sel], seg_reach[sel], -np.inf),
        n_segments=n_segments[sel],
        amplitude=amplitude[sel].astype(f32),
        sigma2=(sigma_m[sel] ** 2).astype(f32),
        profile_scale=(alpha[sel] / n_segments[sel]).astype(f32),
        profile_offset=beta[sel].astype(f32),
        peak_kept=peak_kept(sigma_m[sel], filter_m).astype(f32),
        narrowing=np.float32(1.0 - s.narrow_width),
        youth=(1.0 - np.clip(np.asarray(frame.age_fraction, np.float64)[sel], 0, 1)).astype(f32),
        youth_loss=(s.age_along_chain / n_segments[sel]).astype(f32),
        vel_start=v_start[sel].astype(f32),
        vel_delta=(v_end[sel] - v_start[sel]).astype(f32),
        box_origin=first,
        box_shape=shape,
        flame_shell=s.flame_shell,
        flame_shell_gain=s.flame_shell_gain,
        **_detail_fields(frame, s, sel, grid),
    )


def _detail_fields(frame: GlimmerFrame, s: DensitySettings, sel, grid: GridSpec) -> dict:
    """_Glimmers' flame_detail fields for the frame's glimmers ``sel`` (none when the detail is off), on
    ``grid`` (the split's lattice stands in the world: flame_detail.split_frame)."""
    if s.detail <= 0:
        return {}
    scale = np.asarray(frame.scale, np.float64)[sel]
    wavelength = s.detail_size * s.thickness * scale
    base = np.asarray(frame.positions, np.float64)[sel][:, 0]
    phases = flame_detail.glimmer_phases(base, wavelength, scale, float(frame.time), s.detail_rise, grid.grid_to_world)
    return {
        "detail": s.detail,
        "detail_wavelength": wavelength.astype(np.float32),
        "detail_phase": np.ascontiguousarray(phases.T).astype(np.float32),
        "split_directions": flame_detail.split_frame(grid.grid_to_world)[0],
        "detail_weight": flame_detail.octave_weights(wavelength, grid.voxel_size).astype(np.float32),
        "max_amplitude": s.max_amplitude,
    }


# ---------------------------------------------------------------------------------------------- brick pairs
BRICK = 4
"""Edge of an evaluation brick in voxels. A glimmer is evaluated brick by brick (a tile holds 2³ bricks):
only on the bricks within its reach, and there only against the segments that can be closest in the brick.
Bricks follow a glimmer's reach closer than tiles do and their runs of segments are shorter (Quick Fire at
128: 2.3× fewer evaluations than whole tiles); 4³ keeps the inner loop of a broadcast 16 voxels long."""
BRICK_VOXELS = BRICK**3
_BRICKS_PER_TILE = (TILE // BRICK) ** 3
_BRICK_ORIGIN = np.stack(np.unravel_index(np.arange(_BRICKS_PER_TILE), (TILE // BRICK,) * 3), axis=-1) * BRICK
"""(8, 3) first voxel of each brick of a tile, in the tile."""
_BRICK_VOXEL_IN_TILE = (lambda ijk: (ijk[..., 0] * TILE + ijk[..., 1]) * TILE + ijk[..., 2])(
    np.stack(np.unravel_index(np.arange(BRICK_VOXELS), (BRICK,) * 3), axis=-1)[:, None] + _BRICK_ORIGIN[None]
)
"""(64, 8): [v, b] is the index in the tile (i·64 + j·8 + k) of voxel v of brick b, v in the brick's own
(i, j, k) order."""
SLAB_TILES = 1 << 14
"""Most tiles a slab may span (its dense cross-section times its thickness): bounds a slab's per-voxel sums
(6 float32 channels: 200 MB) however big the grid."""


def _slabs(grid: GridSpec):
    """Tile-x ranges [a, b) cutting the grid into slabs of at most SLAB_TILES tiles (at least one tile thick).
    They depend on the grid alone, so a frame is cut the same way whoever evaluates it."""
    tiles = [-(-n // TILE) for n in grid.inside_shape]
    thickness = max(1, SLAB_TILES // (tiles[1] * tiles[2]))
    return [(a, min(a + thickness, tiles[0])) for a in range(0, tiles[0], thickness)]


@dataclass
class _Pairs:
    """(glimmer, brick) pairs of one slab to evaluate: the 4³ bricks some segment of the glimmer can reach,
    each with the run of consecutive segments that can be the closest one somewhere in the brick."""

    rows: np.ndarray  # (P,) int32 rows into _Glimmers  (small types: a slab holds many pairs)
    tile: np.ndarray  # (P,) int32 compact tile number in the slab
    brick: np.ndarray  # (P,) uint8 brick in the tile, 0 … 7 (its first voxel: _BRICK_ORIGIN[brick])
    first: np.ndarray  # (P,) int32 first segment of the run
    count: np.ndarray  # (P,) int32 segments in the run (≥ 1)
    coords: np.ndarray  # (T, 3) int64 tile coordinates of the slab's tiles, sorted (i, j, k)

    @property
    def evaluations(self) -> int:
        """Voxel–segment evaluations: 64 voxels times the run of segments, per pair."""
        return int(self.count.sum(dtype=np.int64)) * BRICK_VOXELS


def _bounds(points, start, direction, inv_len2, half: float):
    """Lower and upper bounds of the distances from the voxel centres of the cubes of half side ``half``
    around ``points`` to segments ``start`` + [0, 1] ``direction`` (``inv_len2`` = 1 / |direction|², 0 for
    a point). Points, start and direction are lists of 3 components, all broadcast together (a long last
    axis keeps numpy's inner loops long).

    With v = c − p from the segment's point p closest to the centre c (D = |v|), a voxel c + δ (|δ|∞ ≤
    half) is at most |v + δ| ≤ √(D² + 2·half·|v|₁ + 3·half²) from the segment, and at least D − half·|v|₁ / D:
    the distance is convex, so above its tangent plane at c. Both are tighter than D ± half·√3."""
    offset = [points[a] - start[a] for a in range(3)]
    along = offset[0] * direction[0]
    along += offset[1] * direction[1]
    along += offset[2] * direction[2]
    along *= inv_len2
    np.clip(along, 0.0, 1.0, out=along)
    square = l1 = None
    for a in range(3):
        offset[a] -= along * direction[a]
        size = np.abs(offset[a])
        l1 = size if l1 is None else np.add(l1, size, out=l1)
        offset[a] *= offset[a]
        square = offset[a] if square is None else np.add(square, offset[a], out=square)
    far = np.sqrt(square + (2.0 * half) * l1 + 3.0 * half * half)
    distance = np.sqrt(square, out=square)
    with np.errstate(invalid="ignore", divide="ignore"):
        slope = np.fmin(np.divide(l1, distance, out=l1), math.sqrt(3.0))  # |v|₁ / D ≤ √3 (0 / 0: √3)
    distance -= half * slope
    return distance, far


def _first_and_count(candidate):
    """(first index, count) of the run from the first to the last True along axis 0 (some True per column)."""
    size = candidate.shape[0]
    first = np.argmax(candidate, axis=0)
    last = size - 1 - np.argmax(candidate[::-1], axis=0)
    return first, last - first + 1


def _flat_segments(g: _Glimmers):
    """Per segment, flat (glimmer · S + segment): start and direction (3, G · S), 1 / length², and reach
    (slightly grown, so a segment's own bound keeps it; −inf past a glimmer's last segment: never kept); the
    tile and brick stages gather them into (segments, pairs) arrays."""
    start = g.seg_start.reshape(-1, 3).T
    direction = g.seg_dir.reshape(-1, 3).T
    with np.errstate(divide="ignore"):
        inv_len2 = np.where(g.seg_len2 > 0, 1.0 / g.seg_len2.astype(np.float64), 0.0).reshape(-1)
    reach = (g.seg_reach * (1 + 1e-6)).reshape(-1)
    return start, direction, inv_len2, reach


def _tiles(g: _Glimmers, grid: GridSpec, slab, candidates_per_chunk: int = 1 << 15, cutoff: float | None = None):
    """The tile stage of ``_pairs``: the (glimmer row, tile, first segment, segment run) of every tile of the
    slab some segment of the glimmer can reach, or None when no glimmer's box meets the slab. With ``cutoff``
    (the settings' cutoff), also each pair's bound of the glimmer's d in the tile, before the detail: the
    Gaussian of its widest width A·exp(−near²/2σ²) = A·(cutoff/A)^((near/reach)²) at the nearest distance."""
    t_first = g.box_origin >> _TILE_SHIFT
    t_last = (g.box_origin + g.box_shape - 1) >> _TILE_SHIFT
    t_first[:, 0] = np.maximum(t_first[:, 0], slab[0])
    t_last[:, 0] = np.minimum(t_last[:, 0], slab[1] - 1)
    dims = t_last - t_first + 1
    inside = np.flatnonzero(np.all(dims > 0, axis=1))
    if inside.size == 0:
        return None
    inside = inside[np.argsort(g.n_segments[inside], kind="stable")]  # a chunk's glimmers: alike in segments
    per_glimmer = dims[inside].prod(axis=1)
    h = grid.voxel_size
    dmin = np.asarray(grid.domain_min)
    count = g.seg_mid.shape[1]
    start, direction, inv_len2, reach = _flat_segments(g)
    ends = np.cumsum(per_glimmer)
    tile_parts = []
    begin = 0
    while begin < inside.size:  # chunks of glimmers with about candidates_per_chunk candidate tiles
        stop = max(
            begin + 1, int(np.searchsorted(ends, ends[begin] - per_glimmer[begin] + candidates_per_chunk, side="right"))
        )
        sel = inside[begin:stop]
        n = per_glimmer[begin:stop]
        rows = np.repeat(sel, n)
        local = np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
        d = dims[rows]
        k = local % d[:, 2]
        rest = local // d[:, 2]
        tiles = t_first[rows] + np.stack([rest // d[:, 1], rest % d[:, 1], k], axis=-1)
        centre = (dmin + (tiles * TILE + 0.5 * TILE) * h).T  # (3, C)
        at = rows * count + np.arange(int(g.n_segments[sel].max()))[:, None]  # (segments, C)
        near, far = _bounds(
            centre,
            [c.take(at) for c in start],
            [c.take(at) for c in direction],
            inv_len2.take(at),
            0.5 * (TILE - 1) * h,
        )
        none = np.isinf(reach.take(at))  # no such segment
        near[none] = far[none] = np.inf
        keep = np.logical_or.reduce(near <= reach.take(at), axis=0)
        far = far[:, keep].min(axis=0)
        first, runs = _first_and_count(near[:, keep] <= far * (1 + 1e-6) + 1e-9 * h)
        part = [rows[keep], tiles[keep], first, runs]
        if cutoff is not None:
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.maximum(near[:, keep], 0.0) / reach.take(at)[:, keep]
            ratio = np.where(np.isfinite(ratio) & (ratio >= 0), ratio, np.inf).min(axis=0)
            amplitude = g.amplitude[rows[keep]].astype(np.float64)
            part.append(amplitude * (cutoff / amplitude) ** np.minimum(ratio, 1.0) ** 2)
        tile_parts.append(tuple(part))
        begin = stop
    return tuple(np.concatenate([p[i] for p in tile_parts]) for i in range(len(tile_parts[0])))


def _pairs(g: _Glimmers, grid: GridSpec, slab, candidates_per_chunk: int = 1 << 15):
    """The slab's pairs, or None when no glimmer reaches it.

    Candidates are the tiles of each glimmer's box. Every voxel of a tile (a brick) is between near_k and
    far_k from segment k (``_bounds``). A tile is kept when near_k ≤ reach_k for some k (elsewhere each
    voxel's closest segment is beyond its reach: d < cutoff), with the run of segments k for which
    near_k ≤ min_j far_j (the others are never the closest). Then each of its bricks, against the tile's
    run: the same test gives the brick's run, and the brick is kept when one of its run's segments can reach
    it (near_k ≤ reach_k): exact, not an approximation.
    """
    stage = _tiles(g, grid, slab, candidates_per_chunk)
    if stage is None:
        return None
    rows, tiles, first, runs = stage
    h = grid.voxel_size
    dmin = np.asarray(grid.domain_min)
    count = g.seg_mid.shape[1]
    start, direction, inv_len2, reach = _flat_segments(g)

    # The kept tiles' bricks, grouped by the tile's run (its segments gathered once for its 8 bricks).
    offsets = ((_BRICK_ORIGIN + 0.5 * BRICK) * h).T[:, :, None]  # (3, 8, 1)
    parts = []
    per_chunk = max(1, candidates_per_chunk // _BRICKS_PER_TILE)
    order = np.argsort(runs, kind="stable")
    bounds = np.searchsorted(runs[order], np.arange(1, count + 2))
    for run in range(1, count + 1):
        group = order[bounds[run - 1] : bounds[run]]
        for c in range(0, group.size, per_chunk):
            pick = group[c : c + per_chunk]
            at = (rows[pick] * count + first[pick])[None, :] + np.arange(run)[:, None]  # (run, M)
            corner = (dmin + tiles[pick] * (TILE * h)).T[:, None, :] + offsets  # (3, 8, M)
            near, far = _bounds(  # (run, 8, M)
                corner[:, None],
                [s.take(at)[:, None] for s in start],
                [s.take(at)[:, None] for s in direction],
                inv_len2.take(at)[:, None],
                0.5 * (BRICK - 1) * h,
            )
            far = far.min(axis=0)
            candidate = near <= far * (1 + 1e-6) + 1e-9 * h
            keep = np.logical_or.reduce(candidate & (near <= reach.take(at)[:, None]), axis=0)
            brick, pair = np.nonzero(keep)
            brick_first, brick_runs = _first_and_count(candidate[:, brick, pair])
            parts.append((pick[pair], brick, first[pick[pair]] + brick_first, brick_runs))
    pick, brick, first, runs = (np.concatenate([p[i] for p in parts]) for i in range(4))
    if pick.size == 0:
        return None
    order = np.argsort(pick, kind="stable")  # the tile pairs' order, bricks in order within each
    pick, brick, first, runs = pick[order], brick[order], first[order], runs[order]
    return _tile_pairs(rows[pick], tiles[pick], brick, first, runs)


def _tile_pairs(rows, tiles, brick, first, runs, numbers=None) -> _Pairs:
    """_Pairs from pairs in ``_pairs``' order, their tiles (P, 3) numbered compactly in (i, j, k) order. With
    ``numbers`` (the compiled ``density_compiled._tile_numbers``) the same numbers and tiles, by marks on the
    pairs' box of tiles instead of np.unique's sort (where that box is not much bigger than a slab)."""
    made = -1
    if numbers is not None:
        tile = np.empty(len(tiles), np.int32)
        coords = np.empty((len(tiles), 3), np.int64)
        made = numbers(np.ascontiguousarray(tiles, np.int64), 8 * SLAB_TILES + 4 * len(tiles), tile, coords)
        coords = coords[: max(made, 0)]  # copied compact below (astype)
    if made < 0:  # numpy's (or a box of tiles too big to mark)
        key = (tiles[:, 0] * (1 << 21) + tiles[:, 1]) * (1 << 21) + tiles[:, 2]
        unique, tile = np.unique(key, return_inverse=True)
        coords = np.stack([unique >> 42, (unique >> 21) & ((1 << 21) - 1), unique & ((1 << 21) - 1)], axis=-1)
    return _Pairs(
        rows.astype(np.int32),
        tile.reshape(-1).astype(np.int32),
        brick.astype(np.uint8),
        first.astype(np.int32),
        runs.astype(np.int32),
        coords.astype(np.int64),
    )


def _pairs_compiled(plan, g: _Glimmers, grid: GridSpec, slab, numbers=None):
    """``_pairs``, the same pairs in the same order, made by the compiled planner (core/density_compiled.py);
    ``numbers`` the compiled tile numbering (``_tile_pairs``), else np.unique's."""
    t_first = g.box_origin >> _TILE_SHIFT
    t_last = (g.box_origin + g.box_shape - 1) >> _TILE_SHIFT
    inside = np.flatnonzero(
        (np.minimum(t_last[:, 0], slab[1] - 1) >= np.maximum(t_first[:, 0], slab[0]))
        & np.all(t_last[:, 1:] >= t_first[:, 1:], axis=1)
    )
    if inside.size == 0:
        return None
    inside = inside[np.argsort(g.n_segments[inside], kind="stable")]  # _tiles' order
    _, _, inv_len2, reach = _flat_segments(g)
    shape = g.seg_len2.shape
    c = np.ascontiguousarray
    arguments = (
        c(inside, np.int64),
        c(g.box_origin, np.int64),
        c(g.box_shape, np.int64),
        int(slab[0]),
        int(slab[1]),
        c(g.n_segments, np.int64),
        c(g.seg_start, np.float64),
        c(g.seg_dir, np.float64),
        c(inv_len2.reshape(shape), np.float64),
        c(reach.reshape(shape), np.float64),
        c(grid.domain_min, np.float64),
        float(grid.voxel_size),
        c(_BRICK_ORIGIN, np.int64),
    )
    capacity = 1 << 16  # most slabs' pairs fit; more are counted first, then made into arrays of their size

    def arrays(size):
        return (
            np.empty(size, np.int32),
            np.empty((size, 3), np.int64),
            np.empty(size, np.uint8),
            np.empty(size, np.int32),
            np.empty(size, np.int32),
        )

    out = arrays(capacity)
    made = plan(*arguments, *out)
    if made > capacity:
        del out
        out = arrays(made)
        plan(*arguments, *out)
    if made == 0:
        return None
    return _tile_pairs(*(a[:made] for a in out), numbers=numbers)


def reached_tiles(frame: GlimmerFrame, grid: GridSpec, settings: DensitySettings | None = None, clip: float = 0.0):
    """What a frame's voxelizing will hold, per slab (``_slabs``), known before it is made: the tile stage of
    ``_pairs`` alone, no voxel evaluated (``core.memory.frame_content``). An (S, 3) array: the 8³ tiles some
    glimmer can reach (the bricks' stage and the obstacles' shadow keep fewer), the (glimmer, tile) pairs, and
    at most the tiles whose density can reach ``clip`` (a file's ``CacheOptions.clip``; 0: every reached
    tile): where the sum of the glimmers' bounds (``_tiles``) reaches it (D = 1 − ∏(1 − dᵢ) ≤ Σ dᵢ; a glimmer
    whose bound reaches the detail's floor counts as max_amplitude, as its detail may raise it that far)."""
    settings = settings or DensitySettings()
    slabs = _slabs(grid)
    counts = np.zeros((len(slabs), 3), np.int64)
    if len(frame) == 0 or min(grid.inside_shape) == 0:
        return counts
    if grid.grid_to_world is not None:
        frame = replace(frame, positions=grid.to_grid(frame.positions))
    g = _prepare(frame, grid, settings)
    if g.index.size == 0:
        return counts
    first_tile = int(g.box_origin[:, 0].min()) >> _TILE_SHIFT
    last_tile = int((g.box_origin[:, 0] + g.box_shape[:, 0] - 1).max()) >> _TILE_SHIFT
    for number, slab in enumerate(slabs):
        if slab[1] <= first_tile or slab[0] > last_tile:
            continue
        stage = _tiles(g, grid, slab, cutoff=settings.cutoff if clip > 0 else None)
        if stage is None or stage[1].size == 0:
            continue
        tiles = stage[1]
        key = (tiles[:, 0] * (1 << 21) + tiles[:, 1]) * (1 << 21) + tiles[:, 2]
        unique, which = np.unique(key, return_inverse=True)
        kept = unique.size
        if clip > 0:
            bound = stage[4]
            if g.detail > 0:
                bound = np.where(bound >= flame_detail.FLOOR, max(g.max_amplitude, 1.0), bound)
            kept = int(np.count_nonzero(np.bincount(which.reshape(-1), bound, unique.size) >= clip * (1 - 1e-6)))
        counts[number] = unique.size, tiles.shape[0], kept
    return counts


# ---------------------------------------------------------------------------------------------- evaluation
class _Contributions:
    """One slab's per-voxel sums, added chunk by chunk: each chunk's contributions are added to the voxels of
    the range of tiles it touches (a chunk's pairs are sorted by tile, so they share few tiles) by np.add.at
    (faster than np.bincount and a sum: measured 2.3× on numpy 2.5, 1.5× on 1.26).

    Channels, summed over the glimmers reaching a voxel, with wᵢ = −ln(1 − dᵢ) (≈ dᵢ, the glimmer's share
    of the optical depth, used as its density weight): Σ wᵢ (→ density), Σ −ln(1 − dᵢ·youthᵢ) (→ flame),
    Σ wᵢ·youthᵢ (→ temperature) and Σ wᵢ·vᵢ (→ velocity).
    """

    CHANNELS = ("neg_log_density", "neg_log_flame", "weighted_youth", "vx", "vy", "vz")

    def __init__(self, tile_count: int, velocity: bool = True):
        # float32 sums: a voxel gathers a handful of terms, each known to ~1e-7. Without ``velocity`` only the
        # first three channels (a file without the velocity grid: the kernels then skip the velocity's work).
        channels = len(self.CHANNELS) if velocity else 3
        self.sums = np.zeros((channels, tile_count, TILE_VOXELS), np.float32)
        self.total = 0

    def add(self, tiles: slice, bins, weights):
        """``weights`` (channels, hits) of voxels ``bins`` (tile − tiles.start) · 512 + index in the tile, in
        the range of tiles ``tiles``."""
        self.total += bins.size
        for c in range(self.sums.shape[0]):  # one channel at a time, into a small, cache-resident range
            np.add.at(self.sums[c, tiles].reshape(-1), bins, weights[c])  # unbuffered: repeated bins add up


def _evaluate(
    pairs: _Pairs,
    chunk: np.ndarray,
    g: _Glimmers,
    grid: GridSpec,
    cutoff: float,
    filter2: float,
    out: _Contributions,
    shadow=None,
):
    """Density of a chunk of (glimmer, brick) pairs, as broadcast arrays (4, 4, 4, P): the pairs run along
    the last axis, so every operation's inner loop is P long, whether it broadcasts over the voxels of a
    brick or over the pairs.

    Distances are separable per axis: with dx[i, p] = x_i − m_x for the segment's midpoint m, |x − m|² and
    the projection τ = (x − m)·u / |u|² are sums of three small (4, P) arrays broadcast together, and
    r² = |x − m − τ u|² = |x − m|² − 2 τ (x − m)·u + τ² |u|² with τ clamped to [−½, ½]. The small arrays
    are formed in float64 and measuring from the midpoint keeps the cancellation in r² to float32 rounding
    of |u|²/4 near the chain, so the float32 work matches a float64 reference to ~1e-6. Level m of the loop
    evaluates segment first + m of every pair whose run is that long (pairs sorted by run, longest first).
    """
    shell_on = g.flame_shell > 0
    chunk = chunk[np.argsort(-pairs.count[chunk], kind="stable")]
    rows, first, runs = (a[chunk].astype(np.int64) for a in (pairs.rows, pairs.first, pairs.count))
    bricks = pairs.brick[chunk].astype(np.int64)
    brick_origin = pairs.coords[pairs.tile[chunk]] * TILE + _BRICK_ORIGIN[bricks]  # (P, 3) first voxels
    f32 = np.float32
    h = grid.voxel_size
    dmin = np.asarray(grid.domain_min)
    limit = np.asarray(grid.inside_shape)
    n = len(chunk)
    box = (BRICK, BRICK, BRICK, n)
    voxel = [np.arange(BRICK)[:, None] + brick_origin[None, :, a] for a in range(3)]  # (4, P) per axis
    centres = [dmin[a] + (voxel[a] + 0.5) * h for a in range(3)]
    # Past the box's last voxel centre: no density (an infinite square distance).
    outside = [np.where(voxel[a] >= limit[a], np.inf, 0.0) for a in range(3)]

    best = np.empty(box, f32)
    best_kt = np.empty(box, f32)
    dd = np.empty(box, f32)
    t_raw = np.empty(box, f32)
    t = np.empty(box, f32)
    tmp = np.empty(box, f32)
    closer = np.empty(box, bool)
    segments = g.seg_mid.shape[1]
    mids = g.seg_mid.reshape(-1, 3).T  # (3, G·S) per component, for flat gathers
    len2_64 = np.einsum("gsi,gsi->gs", g.seg_dir, g.seg_dir).reshape(-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        slopes = g.seg_dir.reshape(-1, 3).T * np.where(len2_64 > 0, 1.0 / len2_64, 0.0)  # u / |u|²
    len2 = g.seg_len2.reshape(-1)
    levels = np.searchsorted(-runs, -np.arange(1, int(runs[0]) + 1), side="right")
    for level, m in enumerate(levels):  # level ≤ longest run of segments
        seg = first[:m] + level
        at = rows[:m] * segments + seg
        offsets = [centres[a][:, :m] - mids[a].take(at) for a in range(3)]
        sq = [(o * o + outside[a][:, :m]).astype(f32) for a, o in enumerate(offsets)]
        pr = [(o * slopes[a].take(at)).astype(f32) for a, o in enumerate(offsets)]
        dd_, t_raw_, t_, tmp_, closer_, best_, kt_ = (a[..., :m] for a in (dd, t_raw, t, tmp, closer, best, best_kt))
        # y + z terms as a small (4, 4, m) array first, then one add over the brick.
        np.add(sq[0][:, None, None], sq[1][:, None] + sq[2][None], out=dd_)
        np.add(pr[0][:, None, None], pr[1][:, None] + pr[2][None], out=t_raw_)
        np.clip(t_raw_, f32(-0.5), f32(0.5), out=t_)
        r2 = best_ if level == 0 else tmp_  # the first segment is the best so far
        # r² = |x − m|² + |u|² τ (τ − 2 τ_raw), since (x − m)·u = τ_raw |u|².
        np.multiply(t_raw_, f32(-2.0), out=r2)
        np.add(r2, t_, out=r2)
        np.multiply(r2, t_, out=r2)
        np.multiply(r2, len2.take(at), out=r2)
        np.add(r2, dd_, out=r2)
        # Near a joint a clamped projection (onto the shared particle) and an interior one on the next
        # segment differ by less than float32 resolves, but the interior one is never farther and carries
        # the right s: clamped candidates compete with r² · (1 + ε), undone below.
        # Masks are arithmetic here (a factor 1 or 1 + ε, a blend by 0 or 1): exact, and far faster than
        # numpy's masked operations.
        np.not_equal(t_, t_raw_, out=closer_)
        np.multiply(closer_, _CLAMP_EPS, out=dd_)
        dd_ += f32(1.0)
        r2 *= dd_
        kt = (seg + 0.5).astype(f32)  # k + t with t = τ + ½ along segment k
        if level == 0:
            np.add(t_, kt, out=kt_)
            continue
        np.less(tmp_, best_, out=closer_)
        np.minimum(best_, tmp_, out=best_)
        np.add(t_, kt, out=t_)
        np.copyto(t_raw_, closer_)  # kt = kt · (1 − closer) + t · closer
        t_ *= t_raw_
        np.subtract(f32(1.0), t_raw_, out=t_raw_)
        kt_ *= t_raw_
        kt_ += t_
    np.floor(best_kt, out=tmp)
    np.equal(tmp, best_kt, out=closer)  # winner clamped to a segment end (kt whole): undo its 1 + ε
    np.multiply(closer, _CLAMP_EPS, out=tmp)
    tmp += f32(1.0)
    best /= tmp
    np.maximum(best, 0.0, out=best)  # rounding can leave −ε on the chain itself

    # Width profile w = 1 − q |α s − β|, s = kt / n; with the prefilter f (DensitySettings.voxel_filter),
    # x = σ²w² and S = x + f⁴/(x + f²):  d = A · (μ + (1 − μ) x / S) · exp(−r² / (2 S)), A with the glimmer's
    # filtered_share and μ its peak_kept.
    q = g.narrowing
    np.multiply(best_kt, g.profile_scale[rows], out=tmp)
    tmp -= g.profile_offset[rows]
    np.abs(tmp, out=tmp)
    tmp *= -q
    tmp += 1.0
    np.square(tmp, out=tmp)
    tmp *= g.sigma2[rows]  # x = σ²w²
    if filter2 > 0:
        np.add(tmp, f32(filter2), out=t)  # x + f²
        np.divide(f32(filter2 * filter2), t, out=t)  # f⁴ / (x + f²)
        t += tmp  # S
        np.divide(tmp, t, out=tmp)  # x / S
        mu = g.peak_kept[rows]
        tmp *= f32(1.0) - mu
        tmp += mu  # the amplitude's share left after filtering: μ + (1 − μ) x / S
        np.divide(best, t, out=t)
        t *= f32(-0.5)
        np.exp(t, out=t)
        np.multiply(t, tmp, out=tmp)
    else:
        np.divide(best, tmp, out=tmp)
        tmp *= f32(-0.5)
        np.exp(tmp, out=tmp)
        if shell_on:
            np.copyto(t, tmp)  # the profile exp(−r²/2S), for the flame's shell
    tmp *= g.amplitude[rows]
    np.greater_equal(tmp, f32(cutoff), out=closer)
    hit = np.flatnonzero(closer)
    if hit.size == 0:
        return
    if n & (n - 1) == 0:  # a whole chunk: shifts
        in_brick, pair = hit >> (n.bit_length() - 1), hit & (n - 1)
    else:
        in_brick, pair = np.divmod(hit, n)  # the voxel in the brick's own (i, j, k) order, and its pair
    lowest = int(pairs.tile[chunk].min())  # a chunk of pairs sorted by tile spans a range of tiles
    local_tile = pairs.tile[chunk] - lowest
    tiles = slice(lowest, lowest + int(local_tile.max()) + 1)

    # Per-hit glimmer quantities, gathered from this chunk's small per-pair tables.
    d = tmp.reshape(-1).take(hit)
    profile = t.reshape(-1).take(hit) if shell_on else None  # exp(−r²/2S): 1 on the chain, → 0 outside
    kt = best_kt.reshape(-1).take(hit)
    youth = g.youth[rows].take(pair)
    if g.youth_loss.any():
        youth = youth * (1.0 - g.youth_loss[rows].take(pair) * kt)
    segments = g.vel_start.shape[1]
    seg = np.floor(kt)
    np.minimum(seg, (g.n_segments[rows] - 1).astype(f32).take(pair), out=seg)
    along = kt - seg
    seg = seg.astype(np.int64)
    at = (rows * segments).take(pair) + seg
    if g.detail > 0:
        near = np.flatnonzero(d >= f32(flame_detail.FLOOR))  # the glimmers' faint outskirts get none
        if near.size:
            m = _detail_at_hits(
                g,
                grid,
                rows.take(pair.take(near)),
                at.take(near),
                along.take(near),
                kt.take(near),
                brick_origin.take(pair.take(near), axis=0),
                in_brick.take(near),
            )
            d[near] = np.minimum(d.take(near) * flame_detail.fade_in(d.take(near), m, f32), f32(g.max_amplitude))
    channels = out.sums.shape[0]  # 3: no velocity sums (``_Contributions``)
    weights = np.empty((channels, pair.size), f32)
    np.negative(np.log1p(-d), out=weights[0])
    if shell_on:  # the luminous shell: young gas's flame share G (1 − K p), at most d (flame ≤ density)
        gain, hollow = _flame_shell_constants(g)
        shell = profile * -hollow
        shell += gain
        young_d = d * youth
        young_d *= shell
        np.minimum(young_d, d, out=d)
    else:
        d *= youth
    np.negative(np.log1p(-d), out=weights[1])
    np.multiply(weights[0], youth, out=weights[2])
    for c in range(channels - 3):
        v = g.vel_start[:, :, c].reshape(-1).take(at)
        v += along * g.vel_delta[:, :, c].reshape(-1).take(at)
        np.multiply(weights[0], v, out=weights[3 + c])
    in_brick *= _BRICKS_PER_TILE
    in_brick += bricks.take(pair)
    bins = _BRICK_VOXEL_IN_TILE.reshape(-1).take(in_brick)  # the voxel's index in its tile
    bins += (local_tile.reshape(-1) * TILE_VOXELS).take(pair)
    if shadow is not None:  # obstacles: no density inside them, nor behind them as seen from the glimmer

        def closest(hits):  # the glimmers' closest chain points to the voxels of these hits
            return shadow.points_on_segments(at[hits], kt[hits].astype(np.float64) - seg[hits])

        seen = shadow.visible(bins + tiles.start * TILE_VOXELS, closest)
        bins, weights = bins[seen], weights[:, seen]
    out.add(tiles, bins, weights)


def _detail_at_hits(g: _Glimmers, grid: GridSpec, rows, at, along, kt, origin, in_brick):
    """flame_detail's factors (the wrinkles times the split) at evaluated voxels: glimmer rows ``rows``,
    closest segments ``at`` (flat) at ``along`` ∈ [0, 1] on them, ``kt`` along the chain, in bricks whose
    first voxels are ``origin`` (H, 3), ``in_brick`` the voxel in the brick's (i, j, k) order."""
    h = grid.voxel_size
    dmin = np.asarray(grid.domain_min)
    local = (in_brick >> 4, (in_brick >> 2) & 3, in_brick & 3)
    start = g.seg_start.reshape(-1, 3)
    direction = g.seg_dir.reshape(-1, 3)
    offset = [
        (
            dmin[a] + (origin[:, a] + local[a] + 0.5) * h - start[:, a].take(at) - along * direction[:, a].take(at)
        ).astype(np.float32)
        for a in range(3)
    ]
    used = [o for o in range(flame_detail.OCTAVES) if g.detail_weight[o].any()]
    waves = flame_detail.WAVES
    phases = [None] * (flame_detail.OCTAVES * waves)
    weights = [None] * flame_detail.OCTAVES
    for o in used:  # only the octaves this grid resolves are gathered
        weights[o] = g.detail_weight[o].take(rows)
        for w in range(waves):
            phases[o * waves + w] = g.detail_phase[o * waves + w].take(rows)
    phases += [g.detail_phase[len(phases) + j].take(rows) for j in range(flame_detail.SPLIT_WAVES)]
    share = kt / g.n_segments.take(rows).astype(np.float32)
    wavelength = g.detail_wavelength.take(rows)
    m = flame_detail.factor(offset, kt, share, wavelength, phases, weights, g.detail, np.float32)
    loose = g.profile_offset.take(rows) > 0  # β = 1: a detached glimmer (a flare)
    follow = flame_detail.SPLIT_FOLLOW  # the split's pattern at x − γ p (flame_detail.split), float64 first
    point = [
        (
            dmin[a]
            + (origin[:, a] + local[a] + 0.5) * h
            - follow * (start[:, a].take(at) + along * direction[:, a].take(at))
        ).astype(np.float32)
        for a in range(3)
    ]
    age = np.float32(1.0) - g.youth.take(rows)  # the glimmer's age fraction (youth is 1 − it)
    m *= flame_detail.split(point, share, wavelength, phases, g.detail, np.float32, loose, age, g.split_directions, h)
    return m


def _compiled_order(pairs: _Pairs, per_chunk: int, sort=None):
    """The pairs in the order ``_evaluate`` adds their contributions: chunks of ``per_chunk`` of the tile
    order (``np.argsort(pairs.tile, kind="stable")``, ``_voxelize_slab``'s), each sorted by its runs, longest
    first (stable). Summed in this order, the compiled kernel's float32 sums are added term for term as numpy's
    are. ``sort`` (the compiled ``density_compiled._pair_order``) makes the same permutation by counting sorts
    (int64); without it, numpy's two sorts."""
    if sort is not None:
        order = np.empty(pairs.tile.size, np.int64)
        if order.size:
            sort(pairs.tile, pairs.count, len(pairs.coords), per_chunk, int(pairs.count.max()), order)
        return order
    order = np.argsort(pairs.tile, kind="stable")
    chunk_of = np.arange(order.size) // per_chunk
    return order[np.lexsort((-pairs.count[order].astype(np.int64), chunk_of))]


def _segment_slopes(g: _Glimmers):
    """u / |u|² per segment (G, S, 3), 0 for a point, float64: as ``_evaluate`` forms them."""
    len2_64 = np.einsum("gsi,gsi->gs", g.seg_dir, g.seg_dir).reshape(-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        slopes = g.seg_dir.reshape(-1, 3).T * np.where(len2_64 > 0, 1.0 / len2_64, 0.0)
    return np.ascontiguousarray(slopes.T).reshape(g.seg_dir.shape)


def _detail_arguments(g: _Glimmers):
    """The compiled kernel's flame_detail arguments, as flame_detail.factor and fade_in form them in float32."""
    f32 = np.float32
    octaves, waves = flame_detail.OCTAVES, flame_detail.WAVES
    wave_vectors = (flame_detail.DIRECTIONS * (2.0 ** np.arange(octaves))[:, None, None]).astype(f32)
    chain_cycles = np.array([f32(2.0 * math.pi * flame_detail.CYCLES_PER_SEGMENT * 2**o) for o in range(octaves)])
    tip = (f32(1.0 - flame_detail.TIP_GROWTH), f32(2.0 * flame_detail.TIP_GROWTH))
    if g.detail <= 0:
        empty = np.empty((octaves, 0), f32)
        return (False, f32(0), f32(0), f32(0), f32(0), np.empty(0, f32), np.empty((octaves * waves, 0), f32), empty,
                wave_vectors, chain_cycles, *tip)  # fmt: skip
    return (
        True,
        f32(g.detail / math.sqrt(waves)),
        f32(flame_detail.FLOOR),
        f32(1.0 / flame_detail.FLOOR),
        f32(g.max_amplitude),
        (2.0 * math.pi / np.asarray(g.detail_wavelength)).astype(f32),
        np.ascontiguousarray(g.detail_phase, f32),
        np.ascontiguousarray(g.detail_weight, f32),
        wave_vectors,
        chain_cycles,
        *tip,
    )


def _split_arguments(g: _Glimmers, voxel_size: float):
    """The compiled kernel's flame_detail.split arguments on a grid of ``voxel_size``: its constants (float64;
    the kernel rounds them to float32 where ``split`` does), its waves' directions in the grid's space
    (SPLIT_WAVES, 3) and the glimmers' octave-0 wavelengths."""
    f32 = np.float32
    fd = flame_detail
    constants = np.array(
        [
            fd.SPLIT * min(1.0, g.detail),
            fd.SPLIT_FROM,
            1.0 / (1.0 - fd.SPLIT_FROM),
            fd.SPLIT_LAMINAR[0],
            1.0 / (fd.SPLIT_LAMINAR[1] - fd.SPLIT_LAMINAR[0]),
            fd.SPLIT_OLD[0],
            1.0 / (fd.SPLIT_OLD[1] - fd.SPLIT_OLD[0]),
            1.0 / fd.SPLIT_SIZE,
            fd.SPLIT_FOLLOW,
            fd.SPLIT_RESOLVED[0],
            1.0 / (fd.SPLIT_RESOLVED[1] - fd.SPLIT_RESOLVED[0]),
            fd.SPLIT_SIZE / voxel_size,
            *fd.split_shape(),  # 12–16: the waves' peaked shape's difference h, c⁴ … c⁰
            fd.SPLIT_PEAK,
            fd.SPLIT_PEAK_OLD[0],
            1.0 / (fd.SPLIT_PEAK_OLD[1] - fd.SPLIT_PEAK_OLD[0]),
        ],
        np.float64,
    )
    directions = np.ascontiguousarray(fd.SPLIT_DIRECTIONS if g.detail <= 0 else g.split_directions, f32)
    wavelength = np.empty(0, f32) if g.detail <= 0 else np.ascontiguousarray(g.detail_wavelength, f32)
    return constants, directions, wavelength


def _split_order(pairs: _Pairs, order, per_chunk: int):
    """``order`` (``_compiled_order``'s) cut in three for two threads: (first, second, late). ``first`` is the
    chunks before the chunk boundary nearest half the work (the pairs' runs), ``second`` the pairs after it whose
    tile has none before it, ``late`` the others after it (of the tile or two the boundary cuts: the chunks are
    made from the pairs sorted by tile). ``first`` and ``second`` share no tile, so two threads add them into the
    slab's sums side by side; ``late``, added once both are done, ends its tiles' terms in their order. Every
    tile's terms are so added in the one thread's order: the same sums, bit for bit. None for a slab of one chunk."""
    if order.size <= per_chunk:
        return None
    starts = np.arange(per_chunk, order.size, per_chunk)
    work = np.cumsum(pairs.count[order], dtype=np.int64)
    cut = int(starts[np.argmin(np.abs(2 * work[starts - 1] - work[-1]))])
    first, rest = order[:cut], order[cut:]
    tiles = pairs.tile[rest]
    late = tiles <= pairs.tile[first].max()  # the tiles before the cut are at most this one, those after at least
    return first, rest[~late], rest[late]


def _evaluate_compiled(
    kernel, pairs: _Pairs, order, g: _Glimmers, grid: GridSpec, settings, out: _Contributions, per_chunk=0, threads=1
):
    """``_evaluate`` for all of a slab's pairs at once, by the compiled kernel (core/density_compiled.py).
    ``threads`` 2: the pairs cut in two (``_split_order``, chunks of ``per_chunk``) evaluated by this thread and
    another at once (the kernel releases the GIL) into the same sums, then the few of the tiles the cut shares:
    the same sums, bit for bit, as one thread's. For a frame made while a core is spare (a bake's last)."""
    c = np.ascontiguousarray
    arguments = (
        c(pairs.rows, np.int32),
        c(pairs.tile, np.int32),
        c(pairs.brick, np.uint8),
        c(pairs.first, np.int32),
        c(pairs.count, np.int32),
        c(pairs.coords, np.int64),
        c(_BRICK_ORIGIN, np.int64),
        c(_BRICK_VOXEL_IN_TILE, np.int64),
        c(g.seg_mid, np.float64),
        _segment_slopes(g),
        c(g.seg_len2, np.float32),
        c(g.seg_start, np.float64),
        c(g.seg_dir, np.float64),
        c(g.n_segments, np.int64),
        c(g.amplitude, np.float32),
        c(g.sigma2, np.float32),
        c(g.profile_scale, np.float32),
        c(g.profile_offset, np.float32),
        c(g.peak_kept, np.float32),
        np.float32(g.narrowing),
        c(g.youth, np.float32),
        c(g.youth_loss, np.float32),
        c(g.vel_start, np.float32),
        c(g.vel_delta, np.float32),
        c(grid.domain_min, np.float64),
        float(grid.voxel_size),
        c(grid.inside_shape, np.int64),
        np.float32(settings.cutoff),
        float((settings.voxel_filter * grid.voxel_size) ** 2),
        *_detail_arguments(g),
        *_split_arguments(g, grid.voxel_size),
        *_flame_shell_constants(g),
        out.sums,
    )
    halves = _split_order(pairs, order, per_chunk) if threads > 1 else None
    if halves is None:
        out.total += kernel(c(order, np.int64), *arguments)
        return
    first, second, late = halves
    counted, failed = [0], []

    def first_part():
        try:
            counted[0] = kernel(c(first, np.int64), *arguments)
        except BaseException as exc:  # noqa: BLE001 - raised again on the slab's thread
            failed.append(exc)

    helper = threading.Thread(target=first_part, name="glimmer-fire-kernel", daemon=True)
    helper.start()
    try:
        counted.append(kernel(c(second, np.int64), *arguments))
    finally:
        helper.join()
    if failed:
        raise failed[0]
    if late.size:
        counted.append(kernel(c(late, np.int64), *arguments))
    out.total += sum(counted)


def _finish(grid, coords, sums, s: DensitySettings, stats, velocity: bool = True) -> SparseVolume:
    """Per-voxel sums of a slab's tiles → grids, keeping only tiles some glimmer reached. ``velocity`` False:
    no velocity grid (None), for a frame whose file has none (a quarter of this work, and its memory, saved)."""
    if sums is None:
        return SparseVolume.empty(grid, stats)
    per_tile = sums
    keep = np.flatnonzero(per_tile[0].any(axis=1))
    shape = (keep.size, TILE, TILE, TILE)

    def kept(channel):  # the kept tiles of one channel (copied one channel at a time, to keep the peak low)
        return per_tile[channel, keep].reshape(shape)

    weight, neg_log_flame, weighted_youth = kept(0), kept(1), kept(2)
    reached = weight > 0
    inverse = np.divide(1.0, weight, out=np.zeros_like(weight), where=reached)
    t_old, t_young = s.temperature_range
    temperature = weighted_youth * inverse
    temperature *= np.float32(t_young - t_old)
    np.add(temperature, np.float32(t_old), out=temperature, where=reached)
    velocities = None
    if velocity:
        velocities = np.empty((*shape, 3), np.float32)
        for c in range(3):
            np.multiply(kept(3 + c), inverse, out=velocities[..., c])
    density = -np.expm1(-weight)
    flame = -np.expm1(-neg_log_flame)
    return SparseVolume(
        grid=grid,
        tile_coords=coords[keep],
        density=density,
        flame=flame,
        temperature=temperature,
        velocity=velocities,
        stats=stats,
    )


def _voxelize_slab(
    g: _Glimmers,
    grid: GridSpec,
    settings: DensitySettings,
    slab,
    chunk_voxels: int,
    obstacles=(),
    reach: float = 0.0,
    velocity: bool = True,
    kernel_threads: int = 1,
):
    """One slab's SparseVolume and its counts: (volume, tiles evaluated, evaluations, contributions, voxels
    the obstacles' shadow test covered). ``kernel_threads`` 2: the compiled kernel's pairs shared by two threads
    (``_evaluate_compiled``), the same grids bit for bit."""
    kernels = density_compiled.slab_kernel()
    if kernels is None:
        pairs = _pairs(g, grid, slab)
    else:
        pairs = _pairs_compiled(kernels.plan, g, grid, slab, kernels.tile_numbers)
    if pairs is None:
        return SparseVolume.empty(grid, {}), 0, 0, 0, 0
    shadow = None
    if obstacles:
        shadow = ObstacleShadow(obstacles, grid, pairs.coords, TILE, reach)
        shadow.use_segments(g.seg_mid, g.seg_dir)
    acc = _Contributions(len(pairs.coords), velocity)
    filter2 = (settings.voxel_filter * grid.voxel_size) ** 2
    per_chunk = max(1, chunk_voxels // BRICK_VOXELS)
    if kernels is not None and shadow is None:  # the obstacles' shadow test is numpy's
        order = _compiled_order(pairs, per_chunk, kernels.pair_order)
        _evaluate_compiled(kernels.evaluate, pairs, order, g, grid, settings, acc, per_chunk, kernel_threads)
    else:
        order = np.argsort(pairs.tile, kind="stable")  # by tile: a chunk's contributions land on few tiles
        for c in range(0, order.size, per_chunk):
            _evaluate(pairs, order[c : c + per_chunk], g, grid, settings.cutoff, filter2, acc, shadow)
    return (
        _finish(grid, pairs.coords, acc.sums, settings, {}, velocity),
        len(pairs.coords),
        pairs.evaluations,
        acc.total,
        0 if shadow is None else shadow.near_voxels,
    )


def voxelize_slabs(
    frame: GlimmerFrame,
    grid: GridSpec,
    settings: DensitySettings | None = None,
    *,
    workers: int = 1,
    chunk_voxels: int = 1 << 18,
    obstacles=(),
    stats: dict | None = None,
    velocity: bool = True,
    kernel_threads: int = 1,
):
    """``voxelize``, one slab at a time: an iterator of SparseVolumes holding the tiles of consecutive slabs
    along x, in order (each tile in exactly one), so a frame of any size can be written while only a slab's
    sums and grids are in memory. Their tiles, concatenated, are ``voxelize``'s, bit for bit. ``stats``, a
    dict, is filled in as the slabs are made (see ``SparseVolume.stats``). ``velocity`` False: the volumes'
    velocity is None (not made: for a file without the velocity grid). ``kernel_threads`` 2: each slab's compiled
    kernel run by two threads (``_evaluate_compiled``; the same volumes bit for bit), for a frame that has a core to
    itself (a bake's last). Arguments as for ``voxelize``."""
    settings = settings or DensitySettings()
    if not isinstance(settings, DensitySettings):
        raise FireSettingsError(f"settings must be a DensitySettings, got {type(settings).__name__}")
    if not isinstance(grid, GridSpec):
        raise FireSettingsError(f"grid must be a GridSpec, got {type(grid).__name__}")
    chunk_voxels = check_number("chunk_voxels", chunk_voxels, low=512, high=1 << 30, integer=True)
    workers = check_number("workers", workers, low=1, high=256, integer=True)
    kernel_threads = check_number("kernel_threads", kernel_threads, low=1, high=2, integer=True)
    stats = {} if stats is None else stats
    return _slab_volumes(
        frame, grid, settings, workers, chunk_voxels, list(obstacles), stats, bool(velocity), kernel_threads
    )


def _slab_volumes(frame, grid, settings, workers, chunk_voxels, obstacles, stats, velocity=True, kernel_threads=1):
    clock = time.perf_counter
    t0 = clock()
    stats.update(
        {
            "glimmers": len(frame),
            "evaluated_glimmers": 0,
            "evaluations": 0,
            "contributions": 0,
            "slabs": 0,
            "box_tiles": 0,
            "shadow_voxels": 0,
            "workers": 1,
            "kernel": "numpy",
            "seconds": {"prepare": 0.0, "evaluate": 0.0},
        }
    )
    if len(frame) == 0 or min(grid.inside_shape) == 0:
        return
    if grid.grid_to_world is not None:  # glimmers into the box's frame (rigid: distances, so d, are kept)
        frame = replace(frame, positions=grid.to_grid(frame.positions))
    g = _prepare(frame, grid, settings)
    stats["evaluated_glimmers"] = int(g.index.size)
    if g.index.size == 0:
        return
    reach = 0.0
    if obstacles:
        # How far this frame's glimmers reach (old ones are wide but faint): the shadow must see that far.
        reaches = glimmer_parameters(frame, settings, settings.voxel_filter * grid.voxel_size)[-1]
        reach = float(np.max(reaches[g.index]))
    first_tile = int(g.box_origin[:, 0].min()) >> _TILE_SHIFT
    last_tile = int((g.box_origin[:, 0] + g.box_shape[:, 0] - 1).max()) >> _TILE_SHIFT
    slabs = [s for s in _slabs(grid) if s[1] > first_tile and s[0] <= last_tile]
    workers = max(1, min(workers, len(slabs)))
    stats["workers"] = workers
    if not obstacles:  # chosen (and compiled, once per process) before the threads start
        stats["kernel"] = density_compiled.kernel_name()
    stats["seconds"]["prepare"] = clock() - t0

    def run(slab):
        start = clock()
        volume = _voxelize_slab(g, grid, settings, slab, chunk_voxels, obstacles, reach, velocity, kernel_threads)
        return volume, clock() - start

    pool = ThreadPoolExecutor(workers) if workers > 1 else None
    try:  # slabs are independent: threads give the same grids, bit for bit, as one
        for (volume, evaluated_tiles, evaluations, contributions, shadow_voxels), seconds in (
            pool.map(run, slabs) if pool else map(run, slabs)
        ):
            stats["evaluations"] += evaluations
            stats["contributions"] += contributions
            stats["box_tiles"] += evaluated_tiles
            stats["slabs"] += 1
            stats["shadow_voxels"] += shadow_voxels
            stats["seconds"]["evaluate"] += seconds
            if volume.tile_count:
                yield volume
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)


def voxelize(
    frame: GlimmerFrame,
    grid: GridSpec,
    settings: DensitySettings | None = None,
    *,
    workers: int = 1,
    chunk_voxels: int = 1 << 18,
    obstacles=(),
) -> SparseVolume:
    """The frame's density, flame, temperature and velocity grids on ``grid``, stored sparsely.

    ``obstacles``: Obstacles (obstacles.py) as they are at the frame's time. No glimmer puts density inside
    one, nor behind one as seen from the glimmer (ObstacleShadow).

    The grid is cut into slabs along x (``voxelize_slabs``), each evaluated as (glimmer, 4³ brick) pairs:
    the bricks (of the 8³ tiles) a glimmer's segments can reach, each against the segments that can be
    closest there.
    ``workers``: threads, each evaluating whole slabs (the result does not depend on it). ``chunk_voxels``
    bounds the temporaries of one broadcast evaluation (about 30 bytes per voxel); 2¹⁸ fits the L2 cache.
    """
    stats = {}
    pieces = list(
        voxelize_slabs(
            frame, grid, settings, workers=workers, chunk_voxels=chunk_voxels, obstacles=obstacles, stats=stats
        )
    )
    start = time.perf_counter()
    volume = SparseVolume.concatenate(grid, pieces, stats)
    seconds = stats["seconds"]
    seconds["finish"] = time.perf_counter() - start
    seconds["total"] = seconds["prepare"] + seconds["evaluate"] + seconds["finish"]
    return volume


def reach(settings: DensitySettings, scale: float = 1.0) -> float:
    """Upper bound of the distance, metres, at which a glimmer of mass 1 and ``scale`` (GlimmerFrame.scale)
    reaches the cutoff (a margin for domains fitted around the particles)."""
    s = settings
    amplitude = min(s.amplitude, s.max_amplitude)
    if amplitude <= s.cutoff:
        return 0.0
    widest_sigma = s.sigma * s.thickness * max(1.0, 1.0 + s.sigma_growth) * scale
    return widest_sigma * math.sqrt(2.0 * math.log(amplitude / s.cutoff))


def reach_on(settings: DensitySettings, voxel_size: float, mass: float = 1.0, scale: float = 1.0) -> float:
    """``reach`` on a grid of ``voxel_size``, the voxel prefilter included, for a glimmer of ``mass`` and
    ``scale`` (GlimmerFrame.scale)."""
    s = settings
    amplitude = min(s.amplitude * mass, s.max_amplitude)
    if amplitude <= s.cutoff:
        return 0.0
    widest_sigma = s.sigma * s.thickness * max(1.0, 1.0 + s.sigma_growth) * scale
    spread2 = filtered_spread2(widest_sigma**2, (s.voxel_filter * voxel_size) ** 2)
    return math.sqrt(spread2) * math.sqrt(2.0 * math.log(amplitude / s.cutoff))
