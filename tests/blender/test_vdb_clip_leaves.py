"""The clip's emptied flame tiles are not copied into OpenVDB (issue 29's frame write): the file is the one the
same grids make when every kept tile is copied in, byte for byte but the file's UUID."""

from dataclasses import replace

import numpy as np

from blender_fire_addon.bake import vdb_io
from blender_fire_addon.core import FireSettings, Simulation, SurfaceSource, shapes
from blender_fire_addon.core.density import DensitySettings, voxelize
from blender_fire_addon.core.grid import GridSpec

UUID = slice(21, 57)  # magic, version, library version, "has offsets": then the 36-character UUID


def _volume():
    sim = Simulation(FireSettings(seed=9), [SurfaceSource(*shapes.sphere(0.2)[:2], glimmers_per_step=(4, 6))])
    for _ in range(30):
        sim.step()
    return voxelize(sim.frame(), GridSpec(0.015, (-0.4, -0.4, -0.3), (0.4, 0.4, 0.8)), DensitySettings())


def _clipped_by_hand(volume, clip):
    """``volume`` as the clip leaves it: tiles with no density at the clip gone, the rest cleared below it."""
    empty = volume.density < clip
    kept = ~np.all(empty, axis=(1, 2, 3))
    grids = {name: getattr(volume, name)[kept].copy() for name in ("density", "flame", "temperature", "velocity")}
    for values in grids.values():
        values[empty[kept]] = 0
    grids["flame"][grids["flame"] < clip] = 0
    return replace(volume, tile_coords=volume.tile_coords[kept], **grids)


def _without_uuid(path):
    data = bytearray(open(path, "rb").read())
    data[UUID] = bytes(UUID.stop - UUID.start)
    return bytes(data)


def test_skipping_the_emptied_flame_tiles_writes_the_same_file(openvdb, tmp_path):
    volume = _volume()
    clip = 0.05
    by_hand = _clipped_by_hand(volume, clip)
    emptied = ~by_hand.flame.reshape(by_hand.tile_count, -1).any(axis=1)
    assert 0 < np.count_nonzero(emptied) < by_hand.tile_count  # some kept tiles have no flame left
    # In pieces, one of them holding only tiles the clip removes whole: nothing of it is written.
    faint = np.all(volume.density < clip, axis=(1, 2, 3))
    assert faint.any()
    rows = np.arange(volume.tile_count)
    pieces = [rows[faint], rows[~faint][::2], rows[~faint][1::2]]
    names = ("tile_coords", "density", "flame", "temperature", "velocity")

    def piece(select):
        return replace(volume, **{name: getattr(volume, name)[np.sort(select)] for name in names})

    for grids in (("flame",), ("flame", "temperature", "velocity")):
        skipped = vdb_io.write_frame(
            tmp_path / "skipped.vdb", [piece(p) for p in pieces], clip=clip, grids=grids, half_float=True
        )
        copied = vdb_io.write_frame(tmp_path / "copied.vdb", by_hand, clip=0.0, grids=grids, half_float=True)
        assert _without_uuid(skipped) == _without_uuid(copied), grids
        flame = openvdb.read(str(skipped), "flame")
        assert flame.leafCount() == by_hand.tile_count - np.count_nonzero(emptied)
