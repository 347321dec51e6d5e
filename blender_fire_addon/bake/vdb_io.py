"""One OpenVDB file per frame: the fire's grids, where Blender's Volume object expects them.

    vdb_io.write_frame("bake/fire_0001.vdb", volume, {"seed": 3, "frame": 1, "settings_hash": h})
    frame = vdb_io.read_frame("bake/fire_0001.vdb")      # arrays + transform + metadata, for tests and tools

Grids, named by Blender's conventions (those of its own fluid caches): ``flame`` the density of young, glowing
gas (0…1: what the fire material makes emit), ``density`` smoke (written when the fire smokes; its own coarser
voxels), ``temperature`` in Kelvin, ``velocity`` in m/s (set the Volume's ``velocity_unit`` to 'SECOND'), and
``heat``, the density of all of the fire's gas, young and old (0…1, ≥ flame). Float grids are class FOG_VOLUME,
velocity a Vec3SGrid. The engine calls all of the fire's gas ``density`` and the young gas ``flame``
(core/density.py); ``FILE_GRID_NAMES`` maps its grids to the file's.
The fire's grids written are the ones asked for (``grids=``, in engine names; a bake's cache options choose them),
in 32 or 16 bits (``half_float``), and without the voxels whose fire density is below ``clip``. OpenVDB compresses
them (Blosc, active values only: the bundled module's ``write`` has no compression setting). A voxel no glimmer
reaches is inactive (background 0).

The transform maps voxel index (i, j, k) to the voxel's centre. Without ``object_matrix`` that is world space;
with the 4×4 world matrix of the Volume object that shows the file, it is that object's local space (Blender
applies the VDB transform in object space, then the object's matrix), so the fire lands where it burned
wherever the object is; velocities are turned into the same local axes.

Not under core/: ``load_openvdb`` may import bpy, to expose the openvdb module Blender bundles (the module itself
imports without bpy).
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass

import numpy as np

from ..core.grid import GRID_NAMES, TILE, SparseVolume
from ..core.smoke import SmokeVolume
from ..scene.problems import FireProblem
from . import folder as bake_folder
from . import vdb_header

FILE_GRID_NAMES = {"flame": "flame", "density": "heat", "temperature": "temperature", "velocity": "velocity"}
"""The engine's grids (``core.grid.GRID_NAMES``) by their names in the file."""
SMOKE_GRID = "density"
VECTOR_GRIDS = ("velocity",)


class OpenVDBUnavailableError(FireProblem, ImportError):
    """No OpenVDB Python module could be loaded."""


_openvdb = None


def load_openvdb():
    """The OpenVDB Python module: ``openvdb`` (Blender ≥ 4.4, or installed), then Blender's bundled one after
    ``bpy.utils.expose_bundled_modules()`` (the bpy module from PyPI), then ``pyopenvdb`` (Blender < 4.4).

    Call it first on Blender's main thread: ``expose_bundled_modules`` from a worker thread once hung a
    bake. After that first call the cached module is safe to use from any thread."""
    global _openvdb
    if _openvdb is not None:
        return _openvdb
    tried = []
    try:
        import openvdb

        _openvdb = openvdb
        return openvdb
    except ImportError as exc:
        tried.append(f"import openvdb: {exc}")
    try:
        import bpy

        expose = getattr(bpy.utils, "expose_bundled_modules", None)
        if expose is None:
            tried.append("bpy.utils.expose_bundled_modules: not in this Blender (added in 4.4)")
        else:
            expose()
            import openvdb

            _openvdb = openvdb
            return openvdb
    except ImportError as exc:
        tried.append(f"bpy + expose_bundled_modules + import openvdb: {exc}")
    try:
        import pyopenvdb

        _openvdb = pyopenvdb
        return pyopenvdb
    except ImportError as exc:
        tried.append(f"import pyopenvdb: {exc}")
    raise OpenVDBUnavailableError(
        "Writing fire frames needs OpenVDB's Python module, and none could be loaded. Run inside Blender 4.2 "
        "or newer (which bundles it), or with the bpy module from PyPI, or install an openvdb build for this "
        "Python. Tried: " + "; ".join(tried)
    )


# ---------------------------------------------------------------------------------------------- metadata
def settings_hash(*settings) -> str:
    """A short stable hash of settings (dataclasses with ``as_dict``/fields, dicts, or plain values): two
    bakes with the same hash were made with the same parameters."""

    def plain(value):
        if hasattr(value, "as_dict"):
            return plain(value.as_dict())
        if hasattr(value, "__dataclass_fields__"):
            return {name: plain(getattr(value, name)) for name in value.__dataclass_fields__}
        if isinstance(value, dict):
            return {str(k): plain(v) for k, v in sorted(value.items(), key=lambda kv: str(kv[0]))}
        if isinstance(value, (list, tuple)):
            return [plain(v) for v in value]
        if isinstance(value, np.ndarray):
            return value.tolist()
        if isinstance(value, np.generic):
            return value.item()
        return value

    text = json.dumps([plain(s) for s in settings], sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _checked_metadata(metadata) -> dict:
    """str → int / float / str / bool only (what OpenVDB files store faithfully); numpy scalars become
    Python ones (OpenVDB would store np.float32(1.5) as the int 1)."""
    out = {}
    for key, value in (metadata or {}).items():
        if not isinstance(key, str) or not key:
            raise TypeError(f"metadata keys must be non-empty strings, got {key!r}")
        if isinstance(value, np.generic):
            value = value.item()
        if not isinstance(value, (bool, int, float, str)):
            raise TypeError(f"metadata {key!r} must be an int, float, str or bool, got {type(value).__name__}")
        out[key] = value
    return out


# ---------------------------------------------------------------------------------------------- transform
def index_to_local(volume, object_matrix=None) -> np.ndarray:
    """4×4 matrix (column vectors) from voxel index of ``volume`` (a SparseVolume or SmokeVolume) to the space the
    file's coordinates live in: world, or the local space of the object whose world matrix is ``object_matrix``."""
    index_to_world = volume.grid.index_to_world()
    if object_matrix is None:
        return index_to_world
    m = np.asarray(object_matrix, np.float64)
    if m.shape != (4, 4) or not np.all(np.isfinite(m)):
        raise ValueError(f"object_matrix must be a finite 4×4 matrix, got shape {m.shape}")
    if not np.allclose(m[3], (0, 0, 0, 1)):
        raise ValueError("object_matrix must be affine (last row 0, 0, 0, 1)")
    if abs(np.linalg.det(m[:3, :3])) < 1e-12:
        raise ValueError("object_matrix is singular (zero scale?): the fire cannot be placed in its space")
    return np.linalg.inv(m) @ index_to_world


# ---------------------------------------------------------------------------------------------- writing
def _runs(tile_coords):
    """Tiles grouped into runs along k: (first tile row, tile count) for tiles that follow each other in
    (i, j, k) order with k + 1, so one copyFromArray writes a whole run."""
    if len(tile_coords) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    c = tile_coords
    follows = np.all(c[1:, :2] == c[:-1, :2], axis=1) & (c[1:, 2] == c[:-1, 2] + 1)
    starts = np.flatnonzero(np.concatenate([[True], ~follows]))
    return starts, np.diff(np.append(starts, len(c)))


def _fill(grid, values, tile_coords, order, starts, lengths):
    """Copy tile arrays into an OpenVDB grid, one contiguous (8, 8, 8·n) block per run of tiles, each voxel
    copied once on the way (tiles already in order, as voxelize makes them, are read in place)."""
    in_order = bool(np.all(order[1:] > order[:-1]))
    vector = values.shape[4:]
    axes = (1, 2, 0, 3, 4)[: values.ndim]
    for first, n in zip(starts.tolist(), lengths.tolist()):  # one call per run of tiles, not per voxel
        tiles = values[order[first] : order[first] + n] if in_order else values[order[first : first + n]]
        # (n, 8, 8, 8[, 3]) → (8, 8, 8·n[, 3]): tile n's k-slab follows tile n − 1's
        block = np.empty((TILE, TILE, TILE * n, *vector), values.dtype)
        block.reshape(TILE, TILE, n, TILE, *vector)[...] = tiles.transpose(axes)
        i, j, k = (int(v) for v in tile_coords[order[first]] * TILE)
        grid.copyFromArray(block, ijk=(i, j, k))


def round_to_bits(values: np.ndarray, bits: int) -> np.ndarray:
    """``values`` (float32) rounded to ``bits`` significant bits (to nearest; 0 stays 0): relative steps of
    2^(1 − bits), an error of at most 2^−bits of the value. A half float so rounded to 3 bits has a zero low byte
    (1 implicit + 2 of its 10 stored mantissa bits), which the file's Blosc compression all but removes."""
    if not 1 <= bits <= 23:
        raise ValueError(f"bits must be between 1 and 23, got {bits}")
    mantissa, exponent = np.frexp(values)
    scale = np.float32(2.0**bits)
    return np.ldexp(np.round(mantissa * scale) / scale, exponent).astype(np.float32)


def _make_grids(vdb, volume, object_matrix, names, clip, flame_bits=None):
    """The file's fire grids ``names``, filled from ``volume``: a SparseVolume, or an iterable of SparseVolumes
    of one grid holding different tiles (``voxelize_slabs``; each is dropped once copied, so only one is in
    memory). ``clip``: voxels whose density is below it become background (inactive) in every grid, and voxels
    whose flame is below it in the flame grid; tiles left empty are not written. ``flame_bits``: the flame's
    significant bits (``round_to_bits``; None: all)."""
    pieces = iter([volume] if isinstance(volume, SparseVolume) else volume)
    first = next(pieces, None)
    if first is None:
        raise ValueError("write_frame needs a SparseVolume or at least one piece of one")
    matrix = index_to_local(first, object_matrix)
    # Velocities into the object's local axes: p_local = M⁻¹ p_world, so v_local = L⁻¹ v_world.
    linear_inverse = None if object_matrix is None else np.linalg.inv(np.asarray(object_matrix, np.float64)[:3, :3])
    grids = []
    for name in names:
        grid = vdb.Vec3SGrid() if name in VECTOR_GRIDS else vdb.FloatGrid()
        grid.name = FILE_GRID_NAMES[name]
        if name not in VECTOR_GRIDS:
            grid.gridClass = vdb.GridClass.FOG_VOLUME
        grid.transform = vdb.createLinearTransform(matrix.T.tolist())  # OpenVDB: row vectors, translation last row
        grids.append(grid)
    piece = first
    while piece is not None:
        if piece.grid != first.grid:
            raise ValueError("the pieces of a frame must share one grid")
        tile_coords = piece.tile_coords
        values = {name: getattr(piece, name) for name in names}
        if clip > 0:  # the kept tiles copied once, then cleared in place
            empty = piece.density < clip
            kept = ~np.all(empty, axis=(1, 2, 3))
            tile_coords = tile_coords[kept]
            empty = empty[kept]
            values = {name: v[kept] for name, v in values.items()}
            for v in values.values():
                v[empty] = 0
            if "flame" in values:  # the flame is at most the density: only more voxels go
                flame = values["flame"]
                flame[flame < clip] = 0
        if flame_bits is not None and "flame" in values:
            values["flame"] = round_to_bits(values["flame"], flame_bits)
        order = np.lexsort((tile_coords[:, 2], tile_coords[:, 1], tile_coords[:, 0]))
        starts, lengths = _runs(tile_coords[order])
        for name, grid in zip(names, grids):
            if name == "velocity" and linear_inverse is not None:
                values[name] = (values[name] @ linear_inverse.T).astype(np.float32)
            grid_order, grid_starts, grid_lengths = order, starts, lengths
            if name == "flame" and clip > 0 and len(tile_coords):
                # Tiles whose flame the clip cleared (a third of a 1024 Tempest's) hold no voxel of the grid:
                # OpenVDB makes no leaf of them, so they are not copied in at all (the same grid).
                live = values[name].reshape(len(tile_coords), -1).any(axis=1)
                if not live.all():
                    grid_order = order[live[order]]
                    grid_starts, grid_lengths = _runs(tile_coords[grid_order])
            _fill(grid, values[name], tile_coords, grid_order, grid_starts, grid_lengths)
        piece = next(pieces, None)
    return grids


def _make_smoke_grid(vdb, smoke: SmokeVolume, object_matrix):
    """The smoke grid, with its own (coarser) voxels: Blender places each grid of a file by its own transform."""
    grid = vdb.FloatGrid()
    grid.name = SMOKE_GRID
    grid.gridClass = vdb.GridClass.FOG_VOLUME
    grid.transform = vdb.createLinearTransform(index_to_local(smoke, object_matrix).T.tolist())
    order = np.lexsort((smoke.tile_coords[:, 2], smoke.tile_coords[:, 1], smoke.tile_coords[:, 0]))
    starts, lengths = _runs(smoke.tile_coords[order])
    _fill(grid, smoke.density, smoke.tile_coords, order, starts, lengths)
    return grid


def _write_file(vdb, path, grids, metadata):
    """The one call that writes bytes (a seam for tests that interrupt a write)."""
    vdb.write(path, grids, metadata=metadata)


def write_frame(
    path,
    volume: SparseVolume,
    metadata=None,
    object_matrix=None,
    *,
    half_float=False,
    grids=GRID_NAMES,
    clip: float = 0.0,
    smoke: SmokeVolume | None = None,
    flame_bits: int | None = None,
) -> str:
    """Write ``volume`` to ``path`` (.vdb) atomically: to a temporary file in the same folder, then renamed over
    ``path``, so a bake interrupted at any point leaves either the old file or the new one, never half a file.

    ``volume``: a SparseVolume, or an iterable of the SparseVolumes of one frame (``voxelize_slabs``: the
    same file, made while only one slab of the frame is in memory besides the grids themselves).

    ``metadata``: str → int / float / str / bool, e.g. seed, frame, settings hash (see ``settings_hash``).
    ``object_matrix``: world matrix (4×4, column vectors, e.g. ``np.array(obj.matrix_world)``) of the Volume
    object that will show the file. ``half_float``: store float grids as 16-bit (half the size). ``grids``:
    the engine's names of the fire grids to write (any of ``GRID_NAMES``, in that order). ``clip``: voxels whose
    fire density is below it are left out of every fire grid, and those whose flame is below it out of the
    flame grid (0: every voxel a glimmer reaches is kept). ``smoke``: the frame's smoke, written as the
    ``density`` grid. ``flame_bits``: significant bits the flame's values keep (``round_to_bits``; None: all
    that ``half_float`` or 32 bits hold).
    """
    vdb = load_openvdb()
    meta = _checked_metadata(metadata)
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    unknown = [name for name in grids if name not in GRID_NAMES]
    if unknown or not grids:
        raise ValueError(f"grids must name some of {GRID_NAMES}, got {tuple(grids)}")
    names = [name for name in GRID_NAMES if name in grids]
    grids = _make_grids(vdb, volume, object_matrix, names, float(clip), flame_bits)
    if smoke is not None:
        grids.append(_make_smoke_grid(vdb, smoke, object_matrix))
    for grid in grids:
        grid.saveFloatAsHalf = bool(half_float)
    temporary = bake_folder.temporary_path(path)
    try:
        _write_file(vdb, temporary, grids, meta)
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.remove(temporary)
        raise
    finally:
        del grids  # free the grids now (nanobind warns about openvdb objects alive at exit)
    return path


# ---------------------------------------------------------------------------------------------- reading
@dataclass
class VdbGrid:
    name: str
    grid_class: str
    origin: np.ndarray  # (3,) int64 index of values[0, 0, 0]
    values: np.ndarray  # dense float32 array over the active voxels' bounding box ((…, 3) for vectors)
    active_voxel_count: int
    index_to_world: np.ndarray  # 4×4, column vectors (world = M @ (i, j, k, 1))
    metadata: dict


@dataclass
class VdbFrame:
    grids: dict  # name → VdbGrid
    metadata: dict  # file metadata

    def __getitem__(self, name) -> VdbGrid:
        return self.grids[name]


def _transform_matrix(transform) -> np.ndarray:
    """The 4×4 index→world matrix of an OpenVDB linear transform, rebuilt from where it sends the basis."""
    origin = np.asarray(transform.indexToWorld((0, 0, 0)), np.float64)
    m = np.eye(4)
    for axis in range(3):
        unit = [0, 0, 0]
        unit[axis] = 1
        m[:3, axis] = np.asarray(transform.indexToWorld(tuple(unit)), np.float64) - origin
    m[:3, 3] = origin
    return m


def read_frame(path) -> VdbFrame:
    """Every grid of a .vdb file as a dense array over its active voxels' bounding box, with its transform
    and metadata (for tests and tools; a renderer reads the file itself). Raises ValueError, before OpenVDB
    reads it, when its structure reaches past its end (``vdb_header``)."""
    broken = vdb_header.structure_problem(os.fspath(path))
    if broken:
        raise ValueError(f'"{os.fspath(path)}" is damaged: {broken}')
    vdb = load_openvdb()
    grids, file_metadata = vdb.readAll(os.fspath(path))
    out = {}
    try:
        for grid in grids:
            if grid.activeVoxelCount() == 0:
                origin = np.zeros(3, np.int64)
                shape = (0, 0, 0)
            else:
                lo, hi = grid.evalActiveVoxelBoundingBox()
                origin = np.asarray(lo, np.int64)
                shape = tuple(int(h - low + 1) for low, h in zip(lo, hi))
            vector = "vec3" in grid.valueTypeName.lower()
            values = np.zeros(shape + ((3,) if vector else ()), np.float32)
            if values.size:
                grid.copyToArray(values, ijk=tuple(int(v) for v in origin))
            metadata = dict(grid.metadata)
            out[grid.name] = VdbGrid(
                name=grid.name,
                grid_class=str(grid.gridClass),
                origin=origin,
                values=values,
                active_voxel_count=int(grid.activeVoxelCount()),
                index_to_world=_transform_matrix(grid.transform),
                metadata=metadata,
            )
    finally:
        del grids
    return VdbFrame(out, dict(file_metadata))
