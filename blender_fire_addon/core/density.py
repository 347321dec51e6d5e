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
−ln(1 − dᵢ) per voxel with ``np.bincount`` and take D = 1 − exp(−Σ) at the end. A glimmer is evaluated
only where d ≥ cutoff, inside a box around each of its segments, and the grids are stored in 8³ tiles
that the fire touches, so cost and memory follow the fire, not the domain.

Grids written besides ``density`` (all float32). "Density-weighted" means weighted by each glimmer's share
of the optical depth, wᵢ = −ln(1 − dᵢ) (≈ dᵢ; Σ wᵢ = −ln(1 − D)):

* ``flame``: 1 − Π(1 − dᵢ · youthᵢ), youth = (1 − age_fraction) · (1 − age_along_chain · s): the density of
  young gas, ≤ density. Drive emission strength with it: it fades with age and towards the edges. The
  factor in s (the position along the chain, 0 at the base) makes gas older downstream, as it is: a chain
  is the path gas takes from the burning surface, so its base is fresh gas and its tip gas that has risen
  for the chain's length (a point glimmer counts as s = ½).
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
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace

import numpy as np

from .frame import GlimmerFrame
from .obstacles import ObstacleShadow
from .validation import FireSettingsError, check_number, check_range, check_vector

TILE = 8
"""Edge of a storage tile in voxels (OpenVDB's leaf size, so tiles map one-to-one onto VDB leaves)."""
TILE_VOXELS = TILE ** 3
_TILE_SHIFT = 3
_LOCAL_MASK = TILE - 1

GRID_NAMES = ("density", "flame", "temperature", "velocity")

_CLAMP_BIAS = np.float32(1 + 2e-6)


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
    and a tongue keeps its taper). Its amplitude is scaled by x / spread², which keeps the density summed
    across the chain: a coarse grid shows a softer version of the same fire, with the same light. 0
    switches it off."""

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "thickness", check_number("thickness", self.thickness, low=0, high=1e3, low_open=True))
        set_(self, "narrow_width", check_number("narrow_width", self.narrow_width, low=0, high=1))
        set_(self, "sigma", check_number("sigma", self.sigma, low=0, high=100, low_open=True))
        set_(self, "sigma_growth", check_number("sigma_growth", self.sigma_growth, low=0, high=100))
        set_(self, "amplitude", check_number("amplitude", self.amplitude, low=0, high=1e3))
        set_(self, "amplitude_fade", check_number("amplitude_fade", self.amplitude_fade, low=0, high=1))
        set_(self, "max_amplitude", check_number("max_amplitude", self.max_amplitude, low=0, high=0.999999,
                                                 low_open=True))
        set_(self, "cutoff", check_number("cutoff", self.cutoff, low=1e-9, high=0.5))
        set_(self, "temperature_range", check_range("temperature_range", self.temperature_range,
                                                    low=0, high=1e5))
        set_(self, "voxel_filter", check_number("voxel_filter", self.voxel_filter, low=0, high=10))
        set_(self, "age_along_chain", check_number("age_along_chain", self.age_along_chain, low=0, high=1))


@dataclass(frozen=True)
class GridSpec:
    """A regular grid: cubic voxels of ``voxel_size`` metres filling the box domain_min … domain_max.

    The box is given in the grid's own space, which ``grid_to_world`` (4×4, column vectors: a rotation and a
    translation, so voxels stay cubic metres) places in the world; None: the grid's space is the world.
    ``GridSpec.oriented`` builds one from a domain object's matrix (rotated, non-uniformly scaled).

    The voxel count per axis is the box size over the voxel size, rounded up (a box that is not a whole
    number of voxels gets a last voxel that reaches a little past domain_max); only voxels whose centre is
    inside the box get density (``inside_shape``).
    """

    voxel_size: float
    domain_min: tuple
    domain_max: tuple
    grid_to_world: tuple | None = None

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "voxel_size", check_number("voxel_size", self.voxel_size, low=0, high=1e4, low_open=True))
        lo = check_vector("domain_min", self.domain_min)
        hi = check_vector("domain_max", self.domain_max)
        if not all(a < b for a, b in zip(lo, hi)):
            raise FireSettingsError(f"domain_max must exceed domain_min on every axis, got {lo} … {hi}")
        set_(self, "domain_min", lo)
        set_(self, "domain_max", hi)
        if self.grid_to_world is not None:
            set_(self, "grid_to_world", _check_rigid(self.grid_to_world))
        voxels = np.prod([float(n) for n in self.shape])
        if voxels > 2.0 ** 45:
            raise FireSettingsError(f"the grid has {voxels:.3g} voxels; voxel_size {self.voxel_size} is too small "
                                    f"for this domain")

    @classmethod
    def oriented(cls, box_to_world, resolution: int, box_min=(-1.0, -1.0, -1.0), box_max=(1.0, 1.0, 1.0)) -> GridSpec:
        """The grid of an oriented box: ``box_to_world`` (4×4, e.g. a Blender domain's matrix_world, rotated
        and scaled, non-uniformly too) maps the box ``box_min`` … ``box_max`` (default the local cube
        [-1, 1]³) to the world; ``resolution`` voxels along its longest side. The scale goes into the box's
        size in metres, the rotation and translation into ``grid_to_world``. A sheared matrix (a rotated
        child of a non-uniformly scaled parent) maps the box to no box, and is refused."""
        resolution = check_number("resolution", resolution, low=1, high=1_000_000, integer=True)
        m = np.asarray(box_to_world, dtype=float)
        if m.shape != (4, 4) or not np.all(np.isfinite(m)) or not np.allclose(m[3], (0, 0, 0, 1)):
            raise FireSettingsError(f"box_to_world must be a finite affine 4×4 matrix, got {m.tolist()!r}")
        columns = m[:3, :3]
        scale = np.linalg.norm(columns, axis=0)
        if np.any(scale <= 1e-12):
            raise FireSettingsError(f"box_to_world has a zero scale (axis lengths {scale.tolist()})")
        rotation = columns / scale
        gram = rotation.T @ rotation
        if np.abs(gram - np.eye(3)).max() > 1e-6:
            raise FireSettingsError("box_to_world is sheared (its axes are not at right angles, e.g. a rotated "
                                    "child of a non-uniformly scaled parent): a fire grid needs a box")
        lo, hi = (np.asarray(check_vector(n, v)) * scale for n, v in (("box_min", box_min), ("box_max", box_max)))
        if np.linalg.det(rotation) < 0:  # a mirrored box: flip its z axis to keep a rotation
            rotation[:, 2] *= -1.0
            lo[2], hi[2] = -hi[2], -lo[2]
        rigid = np.eye(4)
        rigid[:3, :3] = rotation
        rigid[:3, 3] = m[:3, 3]
        return cls(float((hi - lo).max() / resolution), tuple(lo), tuple(hi), rigid)

    @classmethod
    def from_resolution(cls, domain_min, domain_max, resolution: int) -> GridSpec:
        """``resolution`` voxels along the domain's longest side (like Mantaflow's resolution_max)."""
        resolution = check_number("resolution", resolution, low=1, high=1_000_000, integer=True)
        lo, hi = np.asarray(check_vector("domain_min", domain_min)), np.asarray(check_vector("domain_max", domain_max))
        return cls(float((hi - lo).max() / resolution), tuple(lo), tuple(hi))

    @classmethod
    def around(cls, frame: GlimmerFrame, voxel_size: float, margin: float) -> GridSpec:
        """A domain fitted to the frame's particles plus ``margin`` metres (e.g. a glimmer's reach)."""
        bounds = frame.bounds()
        if bounds is None:
            raise FireSettingsError("GridSpec.around needs a frame with at least one glimmer")
        margin = check_number("margin", margin, low=0, high=1e4)
        return cls(voxel_size, tuple(bounds[0] - margin), tuple(bounds[1] + margin))

    @property
    def shape(self) -> tuple:
        extent = (np.asarray(self.domain_max) - np.asarray(self.domain_min)) / self.voxel_size
        return tuple(int(n) for n in np.maximum(np.ceil(extent - 1e-6), 1))

    @property
    def inside_shape(self) -> tuple:
        """Voxels per axis whose centres lie inside the box (closed): the ones that may hold density."""
        extent = (np.asarray(self.domain_max) - np.asarray(self.domain_min)) / self.voxel_size
        return tuple(int(n) for n in np.minimum(np.floor(extent - 0.5 + 1e-6) + 1, self.shape))

    @property
    def voxel_volume(self) -> float:
        return self.voxel_size ** 3

    @property
    def matrix(self) -> np.ndarray:
        """``grid_to_world`` as a 4×4 array (the identity for a world-aligned grid)."""
        return np.eye(4) if self.grid_to_world is None else np.array(self.grid_to_world)

    def to_world(self, points) -> np.ndarray:
        """Grid-space points (…, 3) in the world."""
        points = np.asarray(points, dtype=np.float64)
        if self.grid_to_world is None:
            return points
        m = self.matrix
        return points @ m[:3, :3].T + m[:3, 3]

    def to_grid(self, points) -> np.ndarray:
        """World points (…, 3) in the grid's space (the inverse of ``to_world``: a rotation's inverse is its
        transpose)."""
        points = np.asarray(points, dtype=np.float64)
        if self.grid_to_world is None:
            return points
        m = self.matrix
        return (points - m[:3, 3]) @ m[:3, :3]

    def voxel_centres(self, ijk) -> np.ndarray:
        """World positions (…, 3) of the centres of voxels ``ijk`` (…, 3)."""
        return self.to_world(np.asarray(self.domain_min) + (np.asarray(ijk, dtype=np.float64) + 0.5) * self.voxel_size)

    def index_to_world(self) -> np.ndarray:
        """4×4 matrix (column vectors) taking voxel index (i, j, k, 1) to the voxel centre in world space."""
        m = np.eye(4)
        m[:3, :3] *= self.voxel_size
        m[:3, 3] = np.asarray(self.domain_min) + 0.5 * self.voxel_size
        return self.matrix @ m


def _check_rigid(matrix) -> tuple:
    """A rotation and a translation as a 4×4 nested tuple (hashable, like the rest of GridSpec)."""
    m = np.asarray(matrix, dtype=float)
    if m.shape != (4, 4) or not np.all(np.isfinite(m)) or not np.allclose(m[3], (0, 0, 0, 1)):
        raise FireSettingsError(f"grid_to_world must be a finite affine 4×4 matrix, "
                                f"got {np.asarray(matrix).tolist()!r}")
    r = m[:3, :3]
    if np.abs(r.T @ r - np.eye(3)).max() > 1e-6 or np.linalg.det(r) < 0:
        raise FireSettingsError("grid_to_world must be a rotation and a translation (voxels stay cubic metres); "
                                "put a scale into the box's size (see GridSpec.oriented)")
    return tuple(tuple(float(v) for v in row) for row in m)


# ---------------------------------------------------------------------------------------------- output
@dataclass
class SparseVolume:
    """Voxel grids stored in 8³ tiles: only tiles the fire touches exist.

    Voxel (i, j, k) of tile n lies at ``tile_coords[n] * 8 + (i, j, k)`` of ``grid``; each grid array is
    indexed ``[n, i, j, k]`` (velocity ``[n, i, j, k, xyz]``). Voxels no glimmer reaches are 0 everywhere.
    """

    grid: GridSpec
    tile_coords: np.ndarray   # (T, 3) int64 tile indices
    density: np.ndarray       # (T, 8, 8, 8) float32, in [0, 1)
    flame: np.ndarray         # (T, 8, 8, 8) float32, in [0, density]
    temperature: np.ndarray   # (T, 8, 8, 8) float32, Kelvin (0 where density is 0)
    velocity: np.ndarray      # (T, 8, 8, 8, 3) float32, m/s
    stats: dict = field(default_factory=dict)
    """How the voxelization went: glimmers, evaluations, contributions, seconds per phase."""

    @classmethod
    def empty(cls, grid: GridSpec, stats=None) -> SparseVolume:
        scalar = np.zeros((0, TILE, TILE, TILE), np.float32)
        return cls(grid, np.zeros((0, 3), np.int64), scalar, scalar.copy(), scalar.copy(),
                   np.zeros((0, TILE, TILE, TILE, 3), np.float32), stats or {})

    @property
    def tile_count(self) -> int:
        return self.tile_coords.shape[0]

    @property
    def active_voxel_count(self) -> int:
        return int(np.count_nonzero(self.density))

    @property
    def nbytes(self) -> int:
        """Bytes held by the grids: what a frame costs in memory."""
        return sum(a.nbytes for a in (self.tile_coords, self.density, self.flame, self.temperature, self.velocity))

    def grids(self) -> dict:
        return {name: getattr(self, name) for name in GRID_NAMES}

    def total_density(self) -> float:
        """∫ D dV in m³ (sum of density × voxel volume): independent of the resolution."""
        return float(self.density.sum(dtype=np.float64)) * self.grid.voxel_volume

    def total_flame(self) -> float:
        """∫ flame dV in m³: the young, glowing share of ``total_density``."""
        return float(self.flame.sum(dtype=np.float64)) * self.grid.voxel_volume

    def index_bounds(self):
        """Inclusive (min ijk, max ijk) of the active voxels, or None when nothing is active."""
        occupied = self.density > 0
        lo, hi = [], []
        for axis in range(3):  # per tile, which slices along this axis hold an active voxel
            others = tuple(a + 1 for a in range(3) if a != axis)
            slices = occupied.any(axis=others)  # (T, 8)
            used = slices.any(axis=1)
            if not used.any():
                return None
            base = self.tile_coords[used, axis] * TILE
            lo.append(int((base + slices[used].argmax(axis=1)).min()))
            hi.append(int((base + TILE - 1 - slices[used, ::-1].argmax(axis=1)).max()))
        return np.array(lo), np.array(hi)

    def grid_bounds(self):
        """(min, max) corners, in the grid's space, of the box holding every active voxel, or None when empty."""
        bounds = self.index_bounds()
        if bounds is None:
            return None
        lo = np.asarray(self.grid.domain_min) + bounds[0] * self.grid.voxel_size
        return lo, np.asarray(self.grid.domain_min) + (bounds[1] + 1) * self.grid.voxel_size

    def world_bounds(self):
        """(min, max) world corners of the world-axis-aligned box holding every active voxel, or None."""
        bounds = self.grid_bounds()
        if bounds is None or self.grid.grid_to_world is None:
            return bounds
        corners = np.array([[bounds[c][a] for a, c in enumerate(pick)] for pick in np.ndindex(2, 2, 2)])
        world = self.grid.to_world(corners)
        return world.min(axis=0), world.max(axis=0)

    def to_dense(self, name: str = "density") -> np.ndarray:
        """The whole grid as one dense array (shape ``grid.shape``, + (3,) for velocity). For tests and
        small grids only: this is exactly the allocation voxelize avoids."""
        values = getattr(self, name)
        shape = self.grid.shape
        padded = tuple(-(-n // TILE) * TILE for n in shape)
        out = np.zeros(padded + values.shape[4:], np.float32)
        for n, (ti, tj, tk) in enumerate(self.tile_coords * TILE):  # test helper: a loop over tiles is fine
            out[ti:ti + TILE, tj:tj + TILE, tk:tk + TILE] = values[n]
        return out[: shape[0], : shape[1], : shape[2]]


def filtered_spread2(spread2, filter2):
    """A glimmer's squared spread on the grid, x + f⁴/(x + f²) for x = (σ·w)², f² = ``filter2`` (see
    DensitySettings.voxel_filter); x itself when the filter is off."""
    if filter2 <= 0:
        return spread2
    return spread2 + filter2 * filter2 / (spread2 + filter2)


# ---------------------------------------------------------------------------------------------- glimmers
@dataclass
class _Glimmers:
    """Per-glimmer quantities of one frame, for the glimmers that reach the domain: float32 for the
    broadcast work, float64 where small arrays feed it (see _evaluate)."""

    index: np.ndarray        # (G,) rows of the frame
    seg_mid: np.ndarray      # (G, S, 3) float64 segment midpoints (distances are taken from them: see _evaluate)
    seg_dir: np.ndarray      # (G, S, 3) float64 segment vectors (end − start)
    seg_len2: np.ndarray     # (G, S) float32 squared lengths
    n_segments: np.ndarray   # (G,) int, ≥ 1 (a point glimmer has one zero-length segment)
    amplitude: np.ndarray    # (G,)
    sigma2: np.ndarray       # (G,) (σ · thickness)² in m², before the width profile
    profile_scale: np.ndarray    # (G,) α/n_segments: |α s − β| = |kt · α/n − β| with kt = k + t
    profile_offset: np.ndarray   # (G,) β
    narrowing: np.float32        # q = 1 − narrow_width: w = 1 − q |α s − β|
    youth: np.ndarray        # (G,) 1 − age_fraction
    youth_loss: np.ndarray   # (G,) age_along_chain / n_segments: youth × (1 − youth_loss · kt) along the chain
    vel_start: np.ndarray    # (G, S, 3) gas velocity at each segment's start
    vel_delta: np.ndarray    # (G, S, 3) velocity change along each segment
    box_origin: np.ndarray   # (G, 3) int64 first voxel of the glimmer's evaluation box
    box_shape: np.ndarray    # (G, 3) int64 voxels per axis of that box


def _glimmer_parameters(frame: GlimmerFrame, s: DensitySettings, filter_m: float = 0.0):
    """Amplitude, σ (metres, before the width profile), profile and reach (at the widest point, prefilter
    included) of every glimmer of the frame."""
    age = np.clip(np.asarray(frame.age_fraction, np.float64), 0.0, 1.0)
    amplitude = np.clip(s.amplitude * np.asarray(frame.mass, np.float64) * (1.0 - s.amplitude_fade * age),
                        0.0, s.max_amplitude)
    sigma_m = s.sigma * s.thickness * (1.0 + s.sigma_growth * age) * np.asarray(frame.scale, np.float64)
    lengths = np.asarray(frame.lengths, np.int64)
    n_segments = np.maximum(lengths - 1, 1)
    point = lengths <= 1
    detached = np.asarray(frame.detached, bool)
    alpha = np.where(point, 0.0, np.where(detached, 2.0, 1.0))
    beta = np.where(point, 0.0, np.where(detached, 1.0, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        reach = (np.sqrt(filtered_spread2(sigma_m ** 2, filter_m ** 2))
                 * np.sqrt(2.0 * np.log(np.maximum(amplitude, s.cutoff) / s.cutoff)))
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
    amplitude, sigma_m, n_segments, point, alpha, beta, reach = _glimmer_parameters(frame, s, filter_m)
    start, end = _segments(frame)
    count = start.shape[1]
    valid = np.arange(count)[None, :] < n_segments[:, None]
    live = (amplitude >= s.cutoff) & (np.asarray(frame.lengths) >= 1)

    # Evaluation box: the union over segments of each segment's bounding box grown by that segment's reach
    # (σ at its widest point on the segment, prefilter included) — where d can still reach the cutoff. The
    # filtered spread grows with σ·w and the filter's amplitude share is at most 1, so this bounds it.
    width_max = _segment_width_max(n_segments, alpha, beta, 1.0 - s.narrow_width, count)
    with np.errstate(divide="ignore", invalid="ignore"):
        widest = (np.sqrt(filtered_spread2((sigma_m[:, None] * width_max) ** 2, filter_m ** 2))
                  / np.sqrt(filtered_spread2(sigma_m ** 2, filter_m ** 2))[:, None])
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
    v_end = vel[:, 1:count + 1] if vel.shape[1] > count else v_start
    v_end = np.where(point[:, None, None], v_start, v_end)
    return _Glimmers(
        index=idx,
        seg_mid=a + 0.5 * u,
        seg_dir=u,
        seg_len2=np.einsum("gki,gki->gk", u, u).astype(f32),
        n_segments=n_segments[sel],
        amplitude=amplitude[sel].astype(f32),
        sigma2=(sigma_m[sel] ** 2).astype(f32),
        profile_scale=(alpha[sel] / n_segments[sel]).astype(f32),
        profile_offset=beta[sel].astype(f32),
        narrowing=np.float32(1.0 - s.narrow_width),
        youth=(1.0 - np.clip(np.asarray(frame.age_fraction, np.float64)[sel], 0, 1)).astype(f32),
        youth_loss=(s.age_along_chain / n_segments[sel]).astype(f32),
        vel_start=v_start[sel].astype(f32),
        vel_delta=(v_end[sel] - v_start[sel]).astype(f32),
        box_origin=first,
        box_shape=shape,
    )


# ---------------------------------------------------------------------------------------------- buckets
def _round_up_shape(n, steps_per_octave):
    """Round box edges up to a ladder with ``steps_per_octave`` sizes per doubling (2: …, 4, 6, 8, 12, 16, …),
    so boxes share shapes. Wasted voxels fall below the cutoff and are dropped."""
    n = np.asarray(n, np.int64)
    octave = np.floor(np.log2(np.maximum(n, 1))).astype(np.int64)
    step = np.maximum(1, (2 ** octave) // steps_per_octave)
    return -(-n // step) * step


# Cost model of the broadcast evaluations (fitted to timings on the benchmark machine; only the ratios
# matter): seconds per voxel and segment level, per chunk (the fixed numpy calls around the segment loop),
# and per segment level of a chunk (the calls inside it).
_SECONDS_PER_VOXEL_LEVEL = 10e-9
_SECONDS_PER_CHUNK = 150e-6
_SECONDS_PER_LEVEL = 60e-6


def _bucket_shapes(box_shape, n_segments, grid_shape, chunk_voxels):
    """Rounded box shapes for every glimmer, from the candidate ladder with the lowest estimated cost.

    Fine ladders waste few voxels but make many small buckets, each costing a fixed numpy-call overhead per
    segment level; coarse ladders (down to a single shape for all) the reverse. Small frames favour coarse,
    big ones fine.
    """
    n = np.asarray(grid_shape, np.int64)
    candidates = [np.minimum(_round_up_shape(box_shape, steps), n) for steps in (1, 2, 4, 8)]
    candidates.append(np.broadcast_to(np.minimum(_round_up_shape(box_shape.max(axis=0), 8), n), box_shape.shape))
    best, best_cost = None, np.inf
    for shape in candidates:
        volume = shape.prod(axis=1)
        key = (shape[:, 0] * (n[1] + 1) + shape[:, 1]) * (n[2] + 1) + shape[:, 2]
        _, inverse = np.unique(key, return_inverse=True)
        chunks = np.ceil(np.bincount(inverse, weights=volume) / chunk_voxels)
        most_segments = np.zeros(chunks.size)
        np.maximum.at(most_segments, inverse, n_segments)
        cost = (_SECONDS_PER_VOXEL_LEVEL * float((volume * (n_segments + 1)).sum())
                + _SECONDS_PER_CHUNK * chunks.sum() + _SECONDS_PER_LEVEL * (chunks * most_segments).sum())
        if cost < best_cost:
            best, best_cost = shape, cost
    return np.ascontiguousarray(best)


@dataclass
class _Work:
    shape: tuple          # box shape (bx, by, bz)
    rows: np.ndarray      # rows into _Glimmers, most segments first
    origin: np.ndarray    # (len(rows), 3) box origins (shifted so the rounded box stays in the domain)
    level_rows: np.ndarray  # level_rows[k]: how many leading rows have a segment k

    @property
    def evaluations(self) -> int:
        return len(self.rows) * int(np.prod(self.shape))


def _plan(g: _Glimmers, grid_shape, chunk_voxels: int):
    """Group glimmers by rounded box shape and cut each group into chunks of about chunk_voxels."""
    n = np.asarray(grid_shape, np.int64)
    shape = _bucket_shapes(g.box_shape, g.n_segments, grid_shape, chunk_voxels)
    origin = np.minimum(g.box_origin, n - shape)
    key = (shape[:, 0] * (n[1] + 1) + shape[:, 1]) * (n[2] + 1) + shape[:, 2]
    # Within a bucket, most segments first: segment level k then works on a leading slice of the rows.
    order = np.lexsort((-g.n_segments, key))
    bounds = np.flatnonzero(np.diff(key[order])) + 1
    work = []
    for rows in np.split(order, bounds):  # one iteration per bucket
        sh = tuple(int(v) for v in shape[rows[0]])
        per_chunk = max(1, chunk_voxels // int(np.prod(sh)))
        for c in range(0, len(rows), per_chunk):
            part = rows[c:c + per_chunk]
            levels = np.searchsorted(-g.n_segments[part], -np.arange(1, int(g.n_segments[part[0]]) + 1), side="right")
            work.append(_Work(sh, part, origin[part], levels))
    return work, origin, shape


@dataclass
class _TileIndex:
    """Tiles covered by any evaluation box, numbered compactly; keys are tile-window-relative."""

    window_min: np.ndarray  # (3,) first tile of the window
    window_shape: np.ndarray
    lookup: np.ndarray      # (window tiles,) int32 compact tile number, −1 where no box reaches
    coords: np.ndarray      # (T, 3) tile coordinates

    @property
    def count(self) -> int:
        return self.coords.shape[0]


def _tile_index(origin, shape) -> _TileIndex:
    first = origin >> _TILE_SHIFT
    last = (origin + shape - 1) >> _TILE_SHIFT
    wmin = first.min(axis=0)
    wshape = last.max(axis=0) - wmin + 1
    span = (last - first + 1).max(axis=0)
    # Every tile of every box: offsets 0..span−1 from each box's first tile, clipped to its last (duplicates
    # are harmless). G · span³ entries: a few per glimmer.
    axes = [np.minimum(first[:, a, None] + np.arange(span[a]), last[:, a, None]) - wmin[a] for a in range(3)]
    flat = ((axes[0][:, :, None, None] * wshape[1] + axes[1][:, None, :, None]) * wshape[2]
            + axes[2][:, None, None, :])
    used = np.zeros(int(np.prod(wshape)), bool)
    used[flat.ravel()] = True
    tiles = np.flatnonzero(used)
    if tiles.size * TILE_VOXELS >= 2 ** 31:
        raise FireSettingsError(f"the fire touches {tiles.size} tiles of 8³ voxels, more than one frame can hold; "
                                f"use a larger voxel_size")
    lookup = np.full(used.shape, -1, np.int32)
    lookup[tiles] = np.arange(tiles.size, dtype=np.int32)
    coords = np.stack(np.unravel_index(tiles, tuple(wshape)), axis=-1) + wmin
    return _TileIndex(wmin, wshape, lookup, coords.astype(np.int64))


# ---------------------------------------------------------------------------------------------- evaluation
class _Contributions:
    """One worker's contributions: buffered (bin, weights) pairs, folded into per-voxel sums by np.bincount
    whenever the buffer holds half as many as there are bins (each fold costs about three times its input,
    and the buffer stays smaller than the sums).

    Channels, summed over the glimmers reaching a voxel, with wᵢ = −ln(1 − dᵢ) (≈ dᵢ, the glimmer's share
    of the optical depth, used as its density weight): Σ wᵢ (→ density), Σ −ln(1 − dᵢ·youthᵢ) (→ flame),
    Σ wᵢ·youthᵢ (→ temperature) and Σ wᵢ·vᵢ (→ velocity).
    """

    CHANNELS = ("neg_log_density", "neg_log_flame", "weighted_youth", "vx", "vy", "vz")

    def __init__(self, tiles: _TileIndex):
        self.tiles = tiles
        self.bins = tiles.count * TILE_VOXELS
        self.sums = None
        self.buffer = []
        self.buffered = 0
        self.total = 0
        self.flush_at = max(self.bins // 2, 1 << 18)

    def add(self, bins, weights):
        self.buffer.append((bins, weights))
        self.buffered += bins.size
        self.total += bins.size
        if self.buffered >= self.flush_at:
            self.flush()

    def flush(self):
        if not self.buffer:
            return
        bins = np.concatenate([b for b, _ in self.buffer])
        weights = np.concatenate([w for _, w in self.buffer], axis=1)
        self.buffer, self.buffered = [], 0
        if self.sums is None:  # float32 sums: a voxel gathers a handful of terms, each known to ~1e-7
            self.sums = np.zeros((len(self.CHANNELS), self.bins), np.float32)
        for channel, w in zip(self.sums, weights):
            channel += np.bincount(bins, weights=w, minlength=self.bins)


def _evaluate(work: _Work, g: _Glimmers, grid: GridSpec, tiles: _TileIndex, cutoff: float, filter2: float,
              out: _Contributions, shadow=None):
    """Density of the glimmers of one bucket chunk over their boxes, as broadcast arrays (G, bx, by, bz).

    Distances are separable per axis: with dx[g, i] = x_i − m_x for the segment's midpoint m, |x − m|² and
    the projection τ = (x − m)·u / |u|² are sums of three small (G, b) arrays broadcast together, and
    r² = |x − m − τ u|² = |x − m|² − 2 τ (x − m)·u + τ² |u|² with τ clamped to [−½, ½]. The small arrays
    are formed in float64 and measuring from the midpoint keeps the cancellation in r² to float32 rounding
    of |u|²/4 near the chain, so the float32 work matches a float64 reference to ~1e-6.
    """
    rows = work.rows
    f32 = np.float32
    h = grid.voxel_size
    dmin = np.asarray(grid.domain_min)
    count = len(rows)
    box = (count, *work.shape)
    centres = [dmin[a] + (work.origin[:, a, None] + np.arange(work.shape[a]) + 0.5) * h for a in range(3)]

    best = np.full(box, np.inf, f32)
    best_kt = np.zeros(box, f32)
    dd = np.empty(box, f32)
    t_raw = np.empty(box, f32)
    t = np.empty(box, f32)
    tmp = np.empty(box, f32)
    closer = np.empty(box, bool)
    mid, direction = g.seg_mid[rows], g.seg_dir[rows]
    len2 = g.seg_len2[rows]
    len2_64 = np.einsum("gki,gki->gk", direction, direction)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_len2 = np.where(len2_64 > 0, 1.0 / len2_64, 0.0)
    # The small per-axis terms of every segment level at once, (G, S, b) each: x − m squared, and the
    # projection (x − m)·u/|u|² per axis.
    offsets = [centres[a][:, None, :] - mid[:, :, a, None] for a in range(3)]
    squares = [(o * o).astype(f32) for o in offsets]
    projections = [(o * (direction[:, :, a] * inv_len2)[:, :, None]).astype(f32) for a, o in enumerate(offsets)]
    for k, m in enumerate(work.level_rows):  # loop over segment index k ≤ max chain length
        # Views of the leading m rows: the glimmers that have a segment k (rows are sorted by segments).
        dd_, t_raw_, t_, tmp_, closer_, best_, kt_ = (a[:m] for a in (dd, t_raw, t, tmp, closer, best, best_kt))
        # x + y terms as a small (m, bx, by) array first, so only one add runs over the whole box.
        np.add((squares[0][:m, k, :, None] + squares[1][:m, k, None, :])[..., None],
               squares[2][:m, k, None, None, :], out=dd_)
        np.add((projections[0][:m, k, :, None] + projections[1][:m, k, None, :])[..., None],
               projections[2][:m, k, None, None, :], out=t_raw_)
        np.minimum(t_raw_, f32(0.5), out=t_)
        np.maximum(t_, f32(-0.5), out=t_)
        # r² = |x − m|² + |u|² τ (τ − 2 τ_raw), since (x − m)·u = τ_raw |u|².
        np.multiply(t_raw_, f32(-2.0), out=tmp_)
        np.add(tmp_, t_, out=tmp_)
        np.multiply(tmp_, t_, out=tmp_)
        np.multiply(tmp_, len2[:m, k, None, None, None], out=tmp_)
        np.add(tmp_, dd_, out=tmp_)
        # Near a joint a clamped projection (onto the shared particle) and an interior one on the next
        # segment differ by less than float32 resolves, but the interior one is never farther and carries
        # the right s: clamped candidates compete with r² · (1 + ε), undone below.
        np.not_equal(t_, t_raw_, out=closer_)
        np.multiply(tmp_, _CLAMP_BIAS, out=tmp_, where=closer_)
        np.less(tmp_, best_, out=closer_)
        np.minimum(best_, tmp_, out=best_)
        np.add(t_, f32(k + 0.5), out=t_)  # k + t with t = τ + ½ along the segment
        np.putmask(kt_, closer_, t_)
    np.floor(best_kt, out=tmp)
    np.equal(tmp, best_kt, out=closer)  # winner clamped to a segment end (kt whole)
    np.divide(best, _CLAMP_BIAS, out=best, where=closer)
    np.maximum(best, 0.0, out=best)  # rounding can leave −ε on the chain itself

    # Width profile w = 1 − q |α s − β|, s = kt / n; with the prefilter f (DensitySettings.voxel_filter),
    # x = σ²w² and S = x + f⁴/(x + f²):  d = A · x / S · exp(−r² / (2 S)).
    q = g.narrowing
    np.multiply(best_kt, g.profile_scale[rows, None, None, None], out=tmp)
    tmp -= g.profile_offset[rows, None, None, None]
    np.abs(tmp, out=tmp)
    tmp *= -q
    tmp += 1.0
    np.square(tmp, out=tmp)
    tmp *= g.sigma2[rows, None, None, None]          # x = σ²w²
    if filter2 > 0:
        np.add(tmp, f32(filter2), out=t)             # x + f²
        np.divide(f32(filter2 * filter2), t, out=t)  # f⁴ / (x + f²)
        t += tmp                                     # S
        np.divide(tmp, t, out=tmp)                   # the amplitude's share left after filtering
        np.divide(best, t, out=t)
        t *= f32(-0.5)
        np.exp(t, out=t)
        np.multiply(t, tmp, out=tmp)
    else:
        np.divide(best, tmp, out=tmp)
        tmp *= f32(-0.5)
        np.exp(tmp, out=tmp)
    tmp *= g.amplitude[rows, None, None, None]
    np.greater_equal(tmp, f32(cutoff), out=closer)
    hit = np.flatnonzero(closer)
    if hit.size == 0:
        return

    # Tile-window key of each voxel, also separable: key = tile number · 512 + offset in the tile.
    w = tiles.window_shape
    mult = (w[1] * w[2] * TILE_VOXELS, w[2] * TILE_VOXELS, TILE_VOXELS)
    local = (TILE * TILE, TILE, 1)
    key_type = np.int32 if tiles.lookup.size * TILE_VOXELS < 2 ** 31 else np.int64
    key_axis = []
    for a in range(3):
        voxel = work.origin[:, a, None] + np.arange(work.shape[a])
        key_axis.append((((voxel >> _TILE_SHIFT) - tiles.window_min[a]) * mult[a]
                         + (voxel & _LOCAL_MASK) * local[a]).astype(key_type))
    keys = np.empty(box, key_type)
    np.add((key_axis[0][:, :, None] + key_axis[1][:, None, :])[..., None], key_axis[2][:, None, None, :], out=keys)
    keys = keys.reshape(-1)[hit]
    bins = tiles.lookup[keys >> 9] * TILE_VOXELS + (keys & (TILE_VOXELS - 1))

    # Per-hit glimmer quantities, gathered from this chunk's small per-glimmer tables.
    row = hit // int(np.prod(work.shape))
    d = tmp.reshape(-1)[hit]
    kt = best_kt.reshape(-1)[hit]
    youth = g.youth[rows][row]
    if g.youth_loss.any():
        youth = youth * (1.0 - g.youth_loss[rows][row] * kt)
    segments = g.vel_start.shape[1]
    seg = np.minimum(kt.astype(np.int32), g.n_segments[rows][row].astype(np.int32) - 1)
    along = kt - seg
    at = row * segments + seg
    weights = np.empty((len(_Contributions.CHANNELS), hit.size), f32)
    np.negative(np.log1p(-d), out=weights[0])
    np.negative(np.log1p(-d * youth), out=weights[1])
    np.multiply(weights[0], youth, out=weights[2])
    for c in range(3):
        v = np.take(g.vel_start[rows, :, c].reshape(-1), at)
        v += along * np.take(g.vel_delta[rows, :, c].reshape(-1), at)
        np.multiply(weights[0], v, out=weights[3 + c])
    if shadow is not None:  # obstacles: no density inside them, nor behind them as seen from the glimmer
        def closest(hits):  # the glimmers' closest chain points to the voxels of these hits
            return shadow.points_on_segments(rows[row[hits]] * segments + seg[hits], along[hits])

        seen = shadow.visible(bins, closest)
        bins, weights = bins[seen], weights[:, seen]
    out.add(bins, weights)


def _finish(grid, tiles: _TileIndex, sums, s: DensitySettings, stats) -> SparseVolume:
    """Per-voxel sums → grids, keeping only tiles some glimmer reached (boxes also touch empty ones)."""
    if sums is None:
        return SparseVolume.empty(grid, stats)
    per_tile = sums.reshape(len(_Contributions.CHANNELS), tiles.count, TILE_VOXELS)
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
    velocity = np.empty((*shape, 3), np.float32)
    for c in range(3):
        np.multiply(kept(3 + c), inverse, out=velocity[..., c])
    density = -np.expm1(-weight)
    flame = -np.expm1(-neg_log_flame)
    return SparseVolume(grid=grid, tile_coords=tiles.coords[keep], density=density, flame=flame,
                        temperature=temperature, velocity=velocity, stats=stats)


def voxelize(frame: GlimmerFrame, grid: GridSpec, settings: DensitySettings | None = None, *,
             workers: int = 1, chunk_voxels: int = 1 << 18, obstacles=()) -> SparseVolume:
    """The frame's density, flame, temperature and velocity grids on ``grid``, stored sparsely.

    ``obstacles``: Obstacles (obstacles.py) as they are at the frame's time. No glimmer puts density inside
    one, nor behind one as seen from the glimmer (ObstacleShadow).

    ``workers``: threads, each evaluating its share of the glimmer chunks into its own sums (numpy releases
    the GIL inside array operations). One by default: on the 2-vCPU benchmark machine two threads were
    slower (25 → 40 ms at resolution 128, 640 → 820 ms at 512) — numpy calls here are many and short, so
    the threads queue for the GIL, and two numpy processes side by side each ran 1.5–1.75× slower than
    alone. Try 2+ on real cores. ``chunk_voxels`` bounds the temporaries of one broadcast evaluation (about
    30 bytes per voxel); 2¹⁸ fits the 2 MB L2 cache per core.
    """
    settings = settings or DensitySettings()
    if not isinstance(settings, DensitySettings):
        raise FireSettingsError(f"settings must be a DensitySettings, got {type(settings).__name__}")
    if not isinstance(grid, GridSpec):
        raise FireSettingsError(f"grid must be a GridSpec, got {type(grid).__name__}")
    chunk_voxels = check_number("chunk_voxels", chunk_voxels, low=512, high=1 << 30, integer=True)
    clock = time.perf_counter
    t0 = clock()
    stats = {"glimmers": len(frame), "evaluated_glimmers": 0, "evaluations": 0, "contributions": 0,
             "buckets": 0, "workers": 1, "seconds": {}}
    if len(frame) == 0 or min(grid.inside_shape) == 0:
        return SparseVolume.empty(grid, stats)
    if grid.grid_to_world is not None:  # glimmers into the box's frame (rigid: distances, so d, are kept)
        frame = replace(frame, positions=grid.to_grid(frame.positions))
    g = _prepare(frame, grid, settings)
    if g.index.size == 0:
        return SparseVolume.empty(grid, stats)
    work, origin, shape = _plan(g, grid.inside_shape, chunk_voxels)
    tiles = _tile_index(origin, shape)
    shadow = None
    if obstacles:
        # How far this frame's glimmers reach (old ones are wide but faint): the shadow must see that far.
        reach = _glimmer_parameters(frame, settings, settings.voxel_filter * grid.voxel_size)[-1][g.index]
        shadow = ObstacleShadow(obstacles, grid, tiles, TILE, float(np.max(reach)))
        shadow.use_segments(g.seg_mid, g.seg_dir)
        stats["shadow_voxels"] = shadow.near_voxels
    t1 = clock()

    evaluations = sum(w.evaluations for w in work)
    workers = max(1, min(check_number("workers", workers, low=1, high=256, integer=True), len(work)))
    lanes = [[] for _ in range(workers)]
    load = np.zeros(workers)
    for w in sorted(work, key=lambda w: -w.evaluations):  # greedy balance: biggest chunk to the idlest lane
        lane = int(np.argmin(load))
        lanes[lane].append(w)
        load[lane] += w.evaluations

    def run(lane):
        acc = _Contributions(tiles)
        for w in lane:
            _evaluate(w, g, grid, tiles, settings.cutoff, (settings.voxel_filter * grid.voxel_size) ** 2, acc,
                      shadow)
        acc.flush()
        return acc

    if workers == 1:
        results = [run(lanes[0])]
    else:
        with ThreadPoolExecutor(workers) as pool:
            results = list(pool.map(run, lanes))
    sums = None
    for acc in results:
        if acc.sums is not None:
            if sums is None:
                sums = acc.sums
            else:
                sums += acc.sums
    t2 = clock()
    stats.update(evaluated_glimmers=int(g.index.size), evaluations=int(evaluations),
                 contributions=int(sum(acc.total for acc in results)), buckets=len({w.shape for w in work}),
                 workers=workers, box_tiles=tiles.count)
    volume = _finish(grid, tiles, sums, settings, stats)
    t3 = clock()
    stats["seconds"] = {"prepare": t1 - t0, "evaluate": t2 - t1, "finish": t3 - t2, "total": t3 - t0}
    return volume


# ---------------------------------------------------------------------------------------------- reference
def brute_force_fields(frame: GlimmerFrame, grid: GridSpec, settings: DensitySettings | None = None, *,
                       apply_cutoff: bool = True) -> dict:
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
        amplitude = min(max(s.amplitude * float(frame.mass[gi]) * (1 - s.amplitude_fade * age), 0.0),
                        s.max_amplitude)
        sigma = s.sigma * s.thickness * (1 + s.sigma_growth * age) * float(frame.scale[gi])
        n_seg = max(length - 1, 1)
        best_r2 = np.full(len(x), np.inf)
        best_s = np.zeros(len(x))
        best_v = np.zeros((len(x), 3))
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
        if length == 1:
            width = np.ones(len(x))
        elif frame.detached[gi]:
            width = 1 - q * np.abs(2 * best_s - 1)
        else:
            width = 1 - q * best_s
        spread2 = (sigma * width) ** 2                       # the glimmer's own σ²w²
        f2 = (s.voxel_filter * grid.voxel_size) ** 2
        filtered2 = spread2 + f2 * f2 / (spread2 + f2) if f2 > 0 else spread2
        with np.errstate(divide="ignore", invalid="ignore"):  # a zero-width tip (narrow_width 0) adds nothing
            d = np.where(spread2 > 0, amplitude * spread2 / filtered2 * np.exp(-best_r2 / (2 * filtered2)), 0.0)
        if apply_cutoff:
            d[d < s.cutoff] = 0.0
        d[~in_box] = 0.0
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


def brute_force_density(frame: GlimmerFrame, grid: GridSpec, settings: DensitySettings | None = None, *,
                        apply_cutoff: bool = True) -> np.ndarray:
    """Dense reference density D = 1 − Π(1 − dᵢ) on ``grid`` (see brute_force_fields)."""
    return brute_force_fields(frame, grid, settings, apply_cutoff=apply_cutoff)["density"]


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
    spread2 = filtered_spread2(widest_sigma ** 2, (s.voxel_filter * voxel_size) ** 2)
    return math.sqrt(spread2) * math.sqrt(2.0 * math.log(amplitude / s.cutoff))
