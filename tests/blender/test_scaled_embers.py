"""Embers follow the fire's size, as the rest of the fire does (Froude similarity, core/embers.py): the Campfire
scaled ×2 (its collection) or made smaller by its Fire Size (Flame Height) sheds embers k times as large,
√k times as fast, as many at a time, compared at the same time in the fire's own terms (its frames × √k); in
a scene at a unit scale of 0.01 (one unit a centimetre) it sheds the embers of the same size in metres. At the
size Add › Fire makes it the Campfire sheds the embers judged on it (radius 2–5 mm)."""

import math

import bpy
import numpy as np
import pytest
from mathutils import Matrix

from blender_fire_addon.bake import folder as bake_folder
from blender_fire_addon.bake.ember_points import read_embers
from blender_fire_addon.scene import domains, paths
from blender_fire_addon.scene.units import SceneUnits
from tools import make_presets

pytestmark = pytest.mark.slow  # four bakes of the campfire

FRAMES_AT_SIZE = 36  # 1.5 s: the flares are shedding
LAST = 12  # frames pooled for the statistics
RATE = 10  # times the preset's embers a second: enough embers to compare


def _campfire(cache_dir, *, factor=1.0, metres_per_unit=1.0, flame_height_scale=None):
    """The Campfire as Add › Fire makes it, its collection scaled by ``factor`` or its Fire Size set to a
    Flame Height ``flame_height_scale`` times its own, baked for the same time in its own terms. Returns what
    its embers were over the last frames, in metres."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    if metres_per_unit != 1.0:
        scene.unit_settings.system = "METRIC"
        scene.unit_settings.scale_length = metres_per_unit
    assert bpy.ops.fire.add_preset_fire(preset="CAMPFIRE") == {"FINISHED"}
    domain = bpy.context.active_object
    settings = domain.fire.domain
    if factor != 1.0:
        scale = Matrix.Diagonal((factor, factor, factor, 1.0))
        for ob in domain.users_collection[0].objects:
            if ob.parent is None:
                ob.matrix_world = scale @ ob.matrix_world
        bpy.context.view_layer.update()
    if flame_height_scale is not None:
        settings.size.mode = "FLAME_HEIGHT"
        settings.size.flame_height = (
            settings.size.reference_flame_height * make_presets.CAMPFIRE_SIZE * flame_height_scale
        )
    for emitter in domains.emitters_of(scene, domain):  # its glimmers' rate for its new size, as the embers'
        bpy.context.view_layer.objects.active = emitter
        assert bpy.ops.fire.rate_for_size() == {"FINISHED"}  # the Campfire's rate is the default's
    bpy.context.view_layer.objects.active = domain
    k = make_presets.CAMPFIRE_SIZE * factor * (flame_height_scale or 1.0)
    frames = round(FRAMES_AT_SIZE * math.sqrt(k / make_presets.CAMPFIRE_SIZE))
    settings.embers.rate *= RATE
    settings.cache_directory = str(cache_dir)
    settings.cache_grids = set()
    settings.resolution = 16
    settings.use_scene_frame_range = False
    settings.frame_start, settings.frame_end = 1, frames
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
    units = SceneUnits.of(scene)
    reference = units.in_metres(settings.embers)  # the reference fire's embers, metres
    to_metres = units.matrix_to_metres(np.array(domain.matrix_world))[:3, :3]  # the files' space → metres
    length = abs(np.linalg.det(to_metres)) ** (1 / 3)
    folder = paths.absolute_path(settings.bake_directory)
    sizes, speeds, counts, ages = [], [], [], []
    for frame in range(frames - LAST + 1, frames + 1):
        columns = read_embers(bake_folder.embers_file(folder, frame))
        velocities = np.column_stack([columns["vx"], columns["vy"], columns["vz"]]) @ to_metres.T
        sizes.append(columns["size"] * length)
        speeds.append(np.linalg.norm(velocities, axis=1))
        counts.append(len(columns["size"]))
        ages.append(columns["age"])
    return {
        "k": settings.baked_fire_scale,
        "sizes": np.concatenate(sizes),
        "speeds": np.concatenate(speeds),
        "count": np.mean(counts),
        "ages": np.concatenate(ages),
        "size range": (reference.size_min, reference.size_max),
        "lifetime max": settings.embers.lifetime_max,
    }


def test_a_scaled_campfire_sheds_the_same_embers_at_its_size(empty_scene, cache_dir):
    found = {}
    for name, options in (
        ("×1", {}),
        ("×2", {"factor": 2.0}),
        ("Flame Height ×0.5", {"flame_height_scale": 0.5}),
        ("unit scale 0.01", {"metres_per_unit": 0.01}),
    ):
        folder = cache_dir / name.replace(" ", "_")
        folder.mkdir()
        found[name] = r = _campfire(folder, **options)
        print(
            f"{name}: k {r['k']:.3f}, {r['count']:.0f} embers, radius {np.median(r['sizes']) * 1000:.2f} mm, "
            f"speed {np.median(r['speeds']):.2f} m/s"
        )
    at_size = found["×1"]
    assert at_size["k"] == pytest.approx(make_presets.CAMPFIRE_SIZE, rel=1e-3)
    # The embers judged on the Campfire at its own size: 2–5 mm.
    assert at_size["sizes"].min() >= 0.002 * (1 - 1e-3) and at_size["sizes"].max() <= 0.005 * (1 + 1e-3)
    assert at_size["count"] > 50
    for name, r in found.items():
        k = r["k"]
        low, high = r["size range"]
        assert r["sizes"].min() >= low * k * (1 - 1e-4) and r["sizes"].max() <= high * k * (1 + 1e-4), name
        assert r["ages"].max() <= r["lifetime max"] * math.sqrt(k) * (1 + 1e-4), name  # its lives, √k as long
        ratio = k / at_size["k"]
        assert np.median(r["sizes"]) == pytest.approx(np.median(at_size["sizes"]) * ratio, rel=0.1), name
        assert np.median(r["speeds"]) == pytest.approx(np.median(at_size["speeds"]) * math.sqrt(ratio), rel=0.25), name
        assert r["count"] == pytest.approx(at_size["count"], rel=0.35), name  # as many at a time
    assert found["×2"]["k"] == pytest.approx(2 * at_size["k"], rel=1e-4)
    assert found["Flame Height ×0.5"]["k"] == pytest.approx(0.5 * at_size["k"], rel=1e-3)
    # In centimetres the same fire: embers of the same size in metres, from the same simulation.
    centimetres = found["unit scale 0.01"]
    assert centimetres["k"] == pytest.approx(at_size["k"], rel=1e-4)
    np.testing.assert_allclose(np.sort(centimetres["sizes"]), np.sort(at_size["sizes"]), rtol=1e-3)
