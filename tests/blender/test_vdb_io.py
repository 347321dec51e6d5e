"""OpenVDB frames: values, transform, metadata and atomic writes, read back with openvdb and with Blender."""

import os

import numpy as np
import pytest

from blender_fire_addon.bake import vdb_io
from blender_fire_addon.core import FireSettings, Simulation, SurfaceSource, shapes
from blender_fire_addon.core.density import DensitySettings, voxelize
from blender_fire_addon.core.grid import GridSpec
from tests.support.frames import make_frame, vertical_chain


@pytest.fixture(scope="module")
def volume():
    sim = Simulation(FireSettings(seed=5), [SurfaceSource(*shapes.sphere(0.2)[:2], glimmers_per_step=(4, 6))])
    for _ in range(24):
        sim.step()
    return voxelize(sim.frame(), GridSpec(0.02, (-0.4, -0.4, -0.3), (0.4, 0.4, 0.7)), DensitySettings())


def dense_window(dense, grid):
    """The part of a dense array that a read-back grid covers."""
    o, shape = grid.origin, grid.values.shape[:3]
    return dense[o[0] : o[0] + shape[0], o[1] : o[1] + shape[1], o[2] : o[2] + shape[2]]


def temporary_files(folder):
    return [name for name in os.listdir(folder) if name.endswith(".tmp")]


def test_grids_read_back_equal_to_the_arrays_written(openvdb, volume, tmp_path):
    path = vdb_io.write_frame(tmp_path / "fire_0001.vdb", volume, {"frame": 1})
    frame = vdb_io.read_frame(path)
    assert set(frame.grids) == {"flame", "heat", "temperature", "velocity"}
    engine_name = {file: engine for engine, file in vdb_io.FILE_GRID_NAMES.items()}
    for name in ("flame", "heat", "temperature", "velocity"):
        dense = volume.to_dense(engine_name[name])
        got = frame[name]
        assert got.values.dtype == np.float32
        np.testing.assert_array_equal(got.values, dense_window(dense, got))
        # Nothing outside the window: every non-zero value of the volume was written.
        assert np.count_nonzero(got.values) == np.count_nonzero(dense)
    assert frame["heat"].active_voxel_count == volume.active_voxel_count
    assert frame["velocity"].values.shape[-1] == 3


def test_smoke_is_the_density_grid_on_voxels_of_its_own(openvdb, volume, tmp_path):
    from blender_fire_addon.core import SmokeSettings, smoke_grid, voxelize_smoke
    from blender_fire_addon.core.smoke import SmokeFrame

    grid = smoke_grid(volume.grid, SmokeSettings(resolution_divisor=2))
    centre = (np.asarray(grid.domain_min) + np.asarray(grid.domain_max)) / 2
    smoke = voxelize_smoke(SmokeFrame(centre[None], np.array([0.05]), np.array([1.0])), grid)
    frame = vdb_io.read_frame(vdb_io.write_frame(tmp_path / "fire.vdb", volume, smoke=smoke))
    assert set(frame.grids) == {"flame", "heat", "temperature", "velocity", "density"}
    np.testing.assert_allclose(frame["density"].index_to_world, grid.index_to_world(), atol=1e-12)
    assert frame["density"].values.sum() * grid.voxel_volume == pytest.approx(smoke.total(), rel=1e-5)
    assert frame["density"].index_to_world[0, 0] == pytest.approx(2 * frame["flame"].index_to_world[0, 0])


def test_grid_classes_and_types(openvdb, volume, tmp_path):
    path = vdb_io.write_frame(tmp_path / "fire_0001.vdb", volume)
    grids, _ = openvdb.readAll(str(path))
    try:
        kinds = {g.name: (g.valueTypeName, g.gridClass) for g in grids}
    finally:
        del grids
    for name in ("flame", "heat", "temperature"):
        assert kinds[name] == ("float", "fog volume")
    assert kinds["velocity"][0] == "vec3s"


def test_transform_puts_voxels_where_the_fire_burned(openvdb, volume, tmp_path):
    frame = vdb_io.read_frame(vdb_io.write_frame(tmp_path / "fire.vdb", volume))
    m = frame["flame"].index_to_world
    np.testing.assert_allclose(m, volume.grid.index_to_world(), atol=1e-9)
    ijk = np.argwhere(frame["flame"].values > 0)[:10] + frame["flame"].origin
    world = (m @ np.c_[ijk, np.ones(len(ijk))].T).T[:, :3]
    np.testing.assert_allclose(world, volume.grid.voxel_centres(ijk), atol=1e-9)


def test_object_matrix_maps_into_the_objects_local_space(openvdb, volume, tmp_path):
    angle = np.radians(30)
    rotate = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]])
    obj = np.eye(4)
    obj[:3, :3] = rotate * 2.0  # rotated and scaled ×2
    obj[:3, 3] = (1.0, -2.0, 0.5)  # and moved
    frame = vdb_io.read_frame(vdb_io.write_frame(tmp_path / "fire.vdb", volume, object_matrix=obj))
    # Blender shows local coordinates through the object's matrix: that must land back on the world grid.
    np.testing.assert_allclose(obj @ frame["flame"].index_to_world, volume.grid.index_to_world(), atol=1e-9)
    # Velocities are turned into the object's axes: the object's matrix turns them back.
    local = frame["velocity"].values[frame["flame"].values > 0]
    world = volume.to_dense("velocity")
    world = dense_window(world, frame["velocity"])[frame["flame"].values > 0]
    np.testing.assert_allclose(local @ (rotate * 2.0).T, world, rtol=1e-5, atol=1e-6)


def test_metadata_round_trips(openvdb, volume, tmp_path):
    settings_hash = vdb_io.settings_hash(FireSettings(seed=5), DensitySettings())
    meta = {
        "seed": np.int64(5),
        "frame": 12,
        "settings_hash": settings_hash,
        "voxel_size": np.float32(0.02),
        "preview": True,
    }
    frame = vdb_io.read_frame(vdb_io.write_frame(tmp_path / "fire.vdb", volume, meta))
    assert frame.metadata["seed"] == 5 and frame.metadata["frame"] == 12
    assert frame.metadata["settings_hash"] == settings_hash
    assert frame.metadata["voxel_size"] == pytest.approx(0.02)
    assert frame.metadata["preview"] is True
    assert vdb_io.settings_hash(FireSettings(seed=5), DensitySettings()) == settings_hash
    assert vdb_io.settings_hash(FireSettings(seed=6), DensitySettings()) != settings_hash


def test_bad_metadata_fails_before_anything_is_written(openvdb, volume, tmp_path):
    with pytest.raises(TypeError, match="'settings'"):
        vdb_io.write_frame(tmp_path / "fire.vdb", volume, {"settings": [1, 2]})
    assert os.listdir(tmp_path) == []


def test_writes_are_atomic(openvdb, volume, tmp_path, monkeypatch):
    path = tmp_path / "fire_0007.vdb"
    first = make_frame([vertical_chain(0, 0, 0)])
    old = voxelize(first, volume.grid)
    vdb_io.write_frame(path, old, {"frame": 7, "version": 1})
    assert temporary_files(tmp_path) == []

    def interrupted(vdb, temporary, grids, metadata):
        with open(temporary, "wb") as f:
            f.write(b"half a file")
        raise KeyboardInterrupt  # the artist pressed Esc, or Blender was closed, mid-write

    monkeypatch.setattr(vdb_io, "_write_file", interrupted)
    with pytest.raises(KeyboardInterrupt):
        vdb_io.write_frame(path, volume, {"frame": 7, "version": 2})
    monkeypatch.undo()
    assert temporary_files(tmp_path) == [] and os.listdir(tmp_path) == ["fire_0007.vdb"]
    kept = vdb_io.read_frame(path)
    assert kept.metadata["version"] == 1
    np.testing.assert_array_equal(kept["heat"].values, dense_window(old.to_dense(), kept["heat"]))

    vdb_io.write_frame(path, volume, {"frame": 7, "version": 3})  # a later write replaces it whole
    assert vdb_io.read_frame(path).metadata["version"] == 3
    assert temporary_files(tmp_path) == []
    assert os.stat(path).st_mode & 0o044  # readable by others like any new file (mkstemp's would not be)


def test_empty_volume_writes_a_readable_empty_frame(openvdb, tmp_path):
    empty = voxelize(make_frame([vertical_chain(9, 9, 9)]), GridSpec(0.05, (0, 0, 0), (1, 1, 1)))
    frame = vdb_io.read_frame(vdb_io.write_frame(tmp_path / "fire.vdb", empty, {"frame": 0}))
    assert all(g.active_voxel_count == 0 for g in frame.grids.values())
    assert set(frame.grids) == {"flame", "heat", "temperature", "velocity"}


def test_half_float_halves_the_file(openvdb, volume, tmp_path):
    full = vdb_io.write_frame(tmp_path / "full.vdb", volume)
    half = vdb_io.write_frame(tmp_path / "half.vdb", volume, half_float=True)
    assert os.path.getsize(half) < 0.8 * os.path.getsize(full)
    got = vdb_io.read_frame(half)["flame"]
    np.testing.assert_allclose(got.values, dense_window(volume.to_dense("flame"), got), atol=1e-3)


def test_blender_shows_the_frame_where_the_fire_is(openvdb, volume, tmp_path):
    import bpy
    import mathutils

    bpy.ops.wm.read_factory_settings(use_empty=True)
    obj_matrix = np.eye(4)
    obj_matrix[:3, 3] = (0.5, 0.25, -1.0)
    path = vdb_io.write_frame(tmp_path / "shown" / "fire_0001.vdb", volume, object_matrix=obj_matrix)
    data = bpy.data.volumes.new("Fire")
    data.filepath = str(path)
    ob = bpy.data.objects.new("Fire", data)
    bpy.context.scene.collection.objects.link(ob)
    ob.location = (0.5, 0.25, -1.0)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = ob.evaluated_get(depsgraph)
    grids = evaluated.data.grids
    grids.load()
    assert grids.error_message == ""
    assert {g.name for g in grids} == {"flame", "heat", "temperature", "velocity"}
    corners = np.array([evaluated.matrix_world @ mathutils.Vector(c) for c in evaluated.bound_box])
    lo, hi = volume.world_bounds()
    # bound_box has leaf (8³) granularity; 4.5 spans voxel centres, 5.2 pads by half a voxel.
    half, slack = volume.grid.voxel_size / 2, 8 * volume.grid.voxel_size
    assert np.all(corners.min(axis=0) <= lo + half + 1e-6) and np.all(corners.min(axis=0) >= lo - slack)
    assert np.all(corners.max(axis=0) >= hi - half - 1e-6) and np.all(corners.max(axis=0) <= hi + slack)


def test_missing_openvdb_gives_a_clear_error(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_openvdb(name, *args, **kwargs):
        if name in ("openvdb", "pyopenvdb", "bpy"):
            raise ImportError(f"No module named '{name}'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(vdb_io, "_openvdb", None)
    monkeypatch.setattr(builtins, "__import__", no_openvdb)
    with pytest.raises(vdb_io.OpenVDBUnavailableError) as error:
        vdb_io.load_openvdb()
    message = str(error.value)
    assert "OpenVDB" in message and "openvdb" in message and "pyopenvdb" in message and "Blender" in message


def test_only_the_grids_asked_for_are_written(openvdb, volume, tmp_path):
    frame = vdb_io.read_frame(vdb_io.write_frame(tmp_path / "fire.vdb", volume, grids=("velocity", "density")))
    assert list(frame.grids) == ["heat", "velocity"]  # the engine's density is the file's heat
    with pytest.raises(ValueError, match="grids must name some of"):
        vdb_io.write_frame(tmp_path / "bad.vdb", volume, grids=("smoke",))


def test_clip_leaves_out_the_voxels_below_it_in_every_grid(openvdb, volume, tmp_path):
    """Below the clip's density nothing is written; the flame grid also leaves out the voxels whose flame is
    below it (the flame is at most the density: a voxel of old gas holds little flame)."""
    clip = 0.05
    frame = vdb_io.read_frame(vdb_io.write_frame(tmp_path / "fire.vdb", volume, clip=clip))
    dense = volume.to_dense()
    assert frame["heat"].active_voxel_count == np.count_nonzero(dense >= clip) < np.count_nonzero(dense)
    for name in ("density", "temperature"):
        got = frame[vdb_io.FILE_GRID_NAMES[name]]
        kept = dense_window(dense, got) >= clip
        np.testing.assert_array_equal(got.values[kept], dense_window(volume.to_dense(name), got)[kept])
        assert not got.values[~kept].any()
    velocity = frame["velocity"]
    assert not velocity.values[~(dense_window(dense, velocity) >= clip)].any()
    flame = volume.to_dense("flame")
    assert frame["flame"].active_voxel_count == np.count_nonzero(flame >= clip) < np.count_nonzero(dense >= clip)
    kept = dense_window(flame, frame["flame"]) >= clip
    np.testing.assert_array_equal(frame["flame"].values[kept], dense_window(flame, frame["flame"])[kept])
    assert not frame["flame"].values[~kept].any()


def test_flame_rounded_to_three_bits_takes_far_fewer_bytes_as_half_floats(openvdb, volume, tmp_path):
    """The Compact precision: the flame's values rounded (vdb_io.round_to_bits) read back exactly as rounded,
    and the grid's file shrinks (Blosc drops the half floats' zero low bytes)."""
    half = vdb_io.write_frame(tmp_path / "half.vdb", volume, grids=("flame",), half_float=True, clip=0.01)
    compact = vdb_io.write_frame(
        tmp_path / "compact.vdb", volume, grids=("flame",), half_float=True, clip=0.01, flame_bits=3
    )
    flame = volume.to_dense("flame")
    expected = vdb_io.round_to_bits(np.where(flame >= 0.01, flame, 0), 3)
    got = vdb_io.read_frame(compact)["flame"]
    np.testing.assert_array_equal(got.values, dense_window(expected, got))
    voxels = got.active_voxel_count
    assert voxels == vdb_io.read_frame(half)["flame"].active_voxel_count
    saved = os.path.getsize(half) - os.path.getsize(compact)
    print(
        f"flame grid of {voxels} voxels: {os.path.getsize(half)} B as half floats, {os.path.getsize(compact)} B "
        f"rounded to 3 bits"
    )
    assert saved >= 0.7 * voxels  # of the 2 bytes a voxel, most of the low byte goes (the leaves' masks stay)
