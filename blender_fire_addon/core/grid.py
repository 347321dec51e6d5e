"""The fire's grids: a regular grid of cubic voxels over a box (``GridSpec``), and voxel grids stored in the 8³
tiles the fire touches (``SparseVolume``), which the density kernel fills (``density.voxelize``) and the light
table, the metrics and the frame files read.

Voxel (i, j, k) is centred at ``domain_min + (ijk + 0.5) · voxel_size`` in the grid's space: the world, or an
oriented box's own frame (``GridSpec.grid_to_world``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .frame import GlimmerFrame
from .validation import FireSettingsError, check_number, check_vector

TILE = 8
"""Edge of a storage tile in voxels (OpenVDB's leaf size, so tiles map one-to-one onto VDB leaves)."""
TILE_VOXELS = TILE**3

GRID_NAMES = ("density", "flame", "temperature", "velocity")
"""The grids a ``SparseVolume`` holds (see ``density`` for what each is)."""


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
        if voxels > 2.0**45:
            raise FireSettingsError(
                f"the grid has {voxels:.3g} voxels; voxel_size {self.voxel_size} is too small for this domain"
            )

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
            raise FireSettingsError(
                "box_to_world is sheared (its axes are not at right angles, e.g. a rotated "
                "child of a non-uniformly scaled parent): a fire grid needs a box"
            )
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
        return self.voxel_size**3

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
        raise FireSettingsError(
            f"grid_to_world must be a finite affine 4×4 matrix, got {np.asarray(matrix).tolist()!r}"
        )
    r = m[:3, :3]
    if np.abs(r.T @ r - np.eye(3)).max() > 1e-6 or np.linalg.det(r) < 0:
        raise FireSettingsError(
            "grid_to_world must be a rotation and a translation (voxels stay cubic metres); "
            "put a scale into the box's size (see GridSpec.oriented)"
        )
    return tuple(tuple(float(v) for v in row) for row in m)


# ---------------------------------------------------------------------------------------------- tiles
@dataclass
class SparseVolume:
    """Voxel grids stored in 8³ tiles: only tiles the fire touches exist.

    Voxel (i, j, k) of tile n lies at ``tile_coords[n] * 8 + (i, j, k)`` of ``grid``; each grid array is
    indexed ``[n, i, j, k]`` (velocity ``[n, i, j, k, xyz]``). Voxels no glimmer reaches are 0 everywhere.
    """

    grid: GridSpec
    tile_coords: np.ndarray  # (T, 3) int64 tile indices
    density: np.ndarray  # (T, 8, 8, 8) float32, in [0, 1)
    flame: np.ndarray  # (T, 8, 8, 8) float32, in [0, density]
    temperature: np.ndarray  # (T, 8, 8, 8) float32, Kelvin (0 where density is 0)
    velocity: np.ndarray | None  # (T, 8, 8, 8, 3) float32, m/s; None when not made (voxelize_slabs' velocity)
    stats: dict = field(default_factory=dict)
    """How the voxelization went: glimmers, evaluations, contributions, seconds per phase."""

    @classmethod
    def empty(cls, grid: GridSpec, stats=None) -> SparseVolume:
        scalar = np.zeros((0, TILE, TILE, TILE), np.float32)
        return cls(
            grid,
            np.zeros((0, 3), np.int64),
            scalar,
            scalar.copy(),
            scalar.copy(),
            np.zeros((0, TILE, TILE, TILE, 3), np.float32),
            stats or {},
        )

    @classmethod
    def concatenate(cls, grid: GridSpec, pieces, stats=None) -> SparseVolume:
        """One volume from pieces of the same grid holding different tiles (``voxelize_slabs``), in order."""
        pieces = list(pieces)
        if not pieces:
            return cls.empty(grid, stats)
        if len(pieces) == 1:
            return replace(pieces[0], stats=stats if stats is not None else pieces[0].stats)

        def joined(name):
            arrays = [getattr(p, name) for p in pieces]
            return None if any(a is None for a in arrays) else np.concatenate(arrays)

        return cls(grid, *(joined(name) for name in ("tile_coords", *GRID_NAMES)), stats=stats or {})

    @property
    def tile_count(self) -> int:
        return self.tile_coords.shape[0]

    @property
    def active_voxel_count(self) -> int:
        return int(np.count_nonzero(self.density))

    @property
    def nbytes(self) -> int:
        """Bytes held by the grids: what a frame costs in memory."""
        arrays = (self.tile_coords, self.density, self.flame, self.temperature, self.velocity)
        return sum(a.nbytes for a in arrays if a is not None)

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
            out[ti : ti + TILE, tj : tj + TILE, tk : tk + TILE] = values[n]
        return out[: shape[0], : shape[1], : shape[2]]
