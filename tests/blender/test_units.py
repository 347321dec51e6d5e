"""The scene's unit scale: the engine works in metres, Blender stores scene units (one Blender unit is
``scale_length`` metres). A fire made, baked and rendered in a scene modelled in centimetres is the same fire
as in one modelled in metres: presets and Quick Fire come out in real size, the reader hands the engine
metres, and the baked volume, the lights and the preview come back in scene units."""

import pathlib

import bpy
import numpy as np
import pytest
from mathutils import Vector

from blender_fire_addon.content import settings_presets
from blender_fire_addon.core import DensitySettings, FieldSettings, FireSizeSettings, FlowPrimitive
from blender_fire_addon.preview import display as preview_display
from blender_fire_addon.scene import domains
from blender_fire_addon.scene.bake_digest import bake_digest
from blender_fire_addon.scene.reader import SceneReader
from blender_fire_addon.scene.units import SceneUnits, is_scaled
from tests.support.blender_scenes import bake_frames, frame_path, render, select_only, world_density
from tools import fire_render

SHIPPED = ("Candle", "Torch", "Campfire", "Burning_Ring", "Moving_Torch", "Tempest")


def _set_unit_scale(scene, metres_per_unit):
    scene.unit_settings.system = "METRIC"
    scene.unit_settings.scale_length = metres_per_unit


def _emitters_base(domain):
    return min(
        (ob.matrix_world @ Vector(c)).z for ob in domains.emitters_of(bpy.context.scene, domain) for c in ob.bound_box
    )


def _flame_heights(openvdb, domain, frames, metres_per_unit):
    """Per frame, how high the fire's gas (heat > 0.1) reaches above the emitters' lowest point, metres."""
    base = _emitters_base(domain)
    heights = []
    for frame in frames:
        points, values = world_density(openvdb, frame_path(domain, frame), domain, "heat")
        heights.append((points[values > 0.1, 2].max() - base) * metres_per_unit)
    return np.array(heights)


def _light_watts(domain, scene, frames, metres_per_unit):
    """The lights' total power per frame in real watts (a stored watt lights a set 1/s² times its size)."""
    lights = [ob for ob in domain.fire.domain.light_collection.objects if ob.type == "LIGHT"]
    watts = []
    for frame in frames:
        scene.frame_set(frame)
        watts.append(sum(ob.data.energy for ob in lights) * metres_per_unit**2)
    return np.array(watts)


def _lights_inside(domain, scene, frame):
    scene.frame_set(frame)
    lo, hi = domains.domain_bounds(domain)
    lights = [ob for ob in domain.fire.domain.light_collection.objects if ob.type == "LIGHT"]
    return all(
        np.all(np.array(ob.matrix_world.translation) >= lo - 1e-6)
        and np.all(np.array(ob.matrix_world.translation) <= hi + 1e-6)
        for ob in lights
    )


# ------------------------------------------------------------------------------------------- reading
def test_a_new_domain_and_flow_primitive_get_their_defaults_in_scene_units(empty_scene):
    _set_unit_scale(empty_scene, 0.01)
    domain = bpy.data.objects.new("Fire", bpy.data.volumes.new("Fire"))
    empty_scene.collection.objects.link(domain)
    domain.fire.role = "DOMAIN"
    settings = domain.fire.domain
    assert settings.density.thickness == pytest.approx(DensitySettings().thickness / 0.01, rel=1e-6)
    assert settings.field.buoyancy == pytest.approx(FieldSettings().buoyancy / 0.01, rel=1e-6)
    domain.fire.role = "NONE"
    domain.fire.role = "DOMAIN"  # a second time: no second conversion
    assert settings.density.thickness == pytest.approx(DensitySettings().thickness / 0.01, rel=1e-6)

    bpy.context.view_layer.objects.active = domain
    assert bpy.ops.fire.add_flow_primitive(kind="VORTEX") == {"FINISHED"}
    flow = bpy.context.active_object
    assert flow.fire.flow.radius == pytest.approx(FlowPrimitive("VORTEX").radius / 0.01, rel=1e-6)
    assert flow.empty_display_size == pytest.approx(flow.fire.flow.radius, rel=1e-6)


def test_the_reader_hands_the_engine_metres(empty_scene):
    """A 1 m plane modelled as 100 units at a unit scale of 0.01: the engine sees a 1 m plane, the domain's grid
    and the flow primitives in metres, and every length, speed and acceleration setting in metres."""
    _set_unit_scale(empty_scene, 0.01)
    bpy.ops.mesh.primitive_plane_add(size=100.0, location=(200.0, 0.0, 0.0))
    plane = bpy.context.active_object
    select_only(plane)
    assert bpy.ops.fire.quick_fire() == {"FINISHED"}
    domain = bpy.context.active_object
    flow = bpy.data.objects.new("Vortex", None)
    empty_scene.collection.objects.link(flow)
    flow.location = (250.0, 0.0, 30.0)
    flow.fire.role = "FLOW"
    flow.fire.flow.domain = domain
    flow.fire.flow.radius, flow.fire.flow.core_radius, flow.fire.flow.power = 20.0, 5.0, 100.0  # 20 cm, 1 m/s
    bpy.context.view_layer.update()

    reader = SceneReader(empty_scene, bpy.context.view_layer, domain)
    vertices = reader.new_sources()[0].world_vertices()
    np.testing.assert_allclose(vertices.max(axis=0) - vertices.min(axis=0), (1.0, 1.0, 0.0), atol=1e-9)
    np.testing.assert_allclose(vertices.mean(axis=0), (2.0, 0.0, 0.0), atol=1e-9)
    settings = reader.fire_settings()
    primitive = settings.field.primitives[0]
    np.testing.assert_allclose(primitive.position, (2.5, 0.0, 0.3), atol=1e-9)
    assert (primitive.radius, primitive.core_radius, primitive.power) == pytest.approx((0.2, 0.05, 1.0))
    # The domain's defaults were turned into scene units when it was made: in metres they are the engine's.
    field, size = FieldSettings(), FireSizeSettings()
    assert settings.field.buoyancy == pytest.approx(field.buoyancy, rel=1e-6)
    assert settings.field.buoyancy_max_speed == pytest.approx(field.buoyancy_max_speed, rel=1e-6)
    assert settings.field.noise_scale == pytest.approx(field.noise_scale, rel=1e-6)
    assert settings.size.reference_diameter == pytest.approx(size.reference_diameter, rel=1e-6)
    assert reader.density_settings().thickness == pytest.approx(DensitySettings().thickness, rel=1e-6)
    grid = domains.domain_grid(domain, reader.units)
    lo, hi = domains.domain_bounds(domain)
    assert grid.voxel_size == pytest.approx((hi - lo).max() * 0.01 / domain.fire.domain.resolution, rel=1e-6)


@pytest.mark.parametrize("metres_per_unit", [0.001, 0.01, 100.0])
def test_settings_presets_hold_metres_at_any_unit_scale(empty_scene, metres_per_unit):
    """Loaded into a scene of any unit scale, a shipped preset's values are in metres what its file says
    (none clipped by a property's limits); saved from it, the file holds metres again."""
    _set_unit_scale(empty_scene, metres_per_unit)
    domain = bpy.data.objects.new("Fire", bpy.data.volumes.new("Fire"))
    empty_scene.collection.objects.link(domain)
    domain.fire.role = "DOMAIN"
    settings = domain.fire.domain
    units = SceneUnits.of(empty_scene)
    for stem in SHIPPED:
        path = settings_presets.shipped_preset_path(stem)
        settings_presets.load_preset(bpy.context, domain, path)
        scope = {"bpy": bpy}
        written = {}
        for line in pathlib.Path(path).read_text().splitlines():
            if line.startswith("domain.") and " = " in line:
                target, value = line.split(" = ", 1)
                written[target] = eval(value, scope)  # noqa: S307 - our own shipped file
        for target, value in written.items():
            *groups, name = target.split(".")[1:]
            group = settings
            for g in groups:
                group = getattr(group, g)
            shown = getattr(units.in_metres(group), name)
            if isinstance(value, float):
                assert shown == pytest.approx(value, rel=2e-6), f"{stem}: {target}"
                if is_scaled(group, name):
                    assert getattr(group, name) == pytest.approx(value / metres_per_unit, rel=2e-6), target
    with bpy.context.temp_override(object=domain, active_object=domain):
        assert bpy.ops.fire.domain_preset_add(name="Saved Here") == {"FINISHED"}
    saved = bpy.utils.preset_find("Saved_Here", settings_presets.PRESET_SUBDIR)
    try:
        lines = dict(line.split(" = ", 1) for line in pathlib.Path(saved).read_text().splitlines() if " = " in line)
        tempest = dict(
            line.split(" = ", 1)
            for line in pathlib.Path(settings_presets.shipped_preset_path("Tempest")).read_text().splitlines()
            if " = " in line
        )
        for target in ("domain.density.thickness", "domain.field.buoyancy", "domain.size.reference_diameter"):
            assert float(lines[target]) == pytest.approx(float(tempest[target]), rel=2e-6), target
    finally:
        with bpy.context.temp_override(object=domain, active_object=domain):
            bpy.ops.fire.domain_preset_add(name="Saved_Here", remove_name=True)


def test_the_preview_draws_in_scene_units(empty_scene, cache_dir):
    _set_unit_scale(empty_scene, 0.01)
    bpy.ops.mesh.primitive_plane_add(size=60.0)
    plane = bpy.context.active_object
    select_only(plane)
    assert bpy.ops.fire.quick_fire() == {"FINISHED"}
    domain = bpy.context.active_object
    domain.fire.domain.use_scene_frame_range = False
    domain.fire.domain.frame_start, domain.fire.domain.frame_end = 1, 40
    empty_scene.frame_set(1)
    domain.fire.domain.preview.enabled = True
    empty_scene.frame_set(20)
    points = preview_display.curve_points(domain.fire.domain.preview.object)
    lo, hi = domains.domain_bounds(domain)
    assert len(points) > 100
    assert np.all(points >= lo - 1e-3) and np.all(points <= hi + 1e-3)
    assert points[:, 2].max() - points[:, 2].min() > 10.0  # flames some 10 cm tall, not 1 mm
    domain.fire.domain.preview.enabled = False


# ------------------------------------------------------------------------------------------- baking
def _candle(scene, metres_per_unit, cache_dir, openvdb, tmp_path):
    """The Candle preset at ``metres_per_unit``, baked and rendered small on the render stage."""
    _set_unit_scale(scene, metres_per_unit)
    assert bpy.ops.fire.add_preset_fire(preset="CANDLE") == {"FINISHED"}
    domain = bpy.context.active_object
    candle = bpy.data.objects["Candle"]
    height = (candle.dimensions.z * metres_per_unit, candle.dimensions.x * metres_per_unit)
    bake_frames(domain, cache_dir, 36, 40, cache_grids={"DENSITY"})
    frames = range(25, 37)
    flames = _flame_heights(openvdb, domain, frames, metres_per_unit)
    watts = _light_watts(domain, scene, frames, metres_per_unit)
    inside = _lights_inside(domain, scene, 36)
    fire_render.stage(scene, domain, width=48, height=36, samples=16)
    scene.cycles.use_adaptive_sampling = False
    scene.view_settings.view_transform = "Standard"
    pixels = render(scene, tmp_path / f"candle_{metres_per_unit}.png")
    return height, flames, watts, inside, pixels


def test_the_candle_is_the_same_candle_at_unit_scales_1_and_0_01(empty_scene, cache_dir, openvdb, tmp_path):
    """Modelled in metres or in centimetres, the Candle preset is a 10 cm candle whose flame stands 3–5 cm
    tall, its light has the same real power, and the render shows the same picture."""
    results = {}
    for metres_per_unit in (1.0, 0.01):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        folder = cache_dir / str(metres_per_unit)
        folder.mkdir()
        results[metres_per_unit] = _candle(bpy.context.scene, metres_per_unit, folder, openvdb, tmp_path)
    for metres_per_unit, (size, flames, watts, inside, _pixels) in results.items():
        print(
            f"unit scale {metres_per_unit}: candle {size[0]:.3f} m × {size[1]:.3f} m, flame "
            f"{flames.mean() * 100:.2f} cm, light {watts.mean():.4f} W"
        )
        assert size == pytest.approx((0.1, 0.024), rel=1e-4)
        assert 0.03 < flames.mean() < 0.05
        assert inside
    (_, flames_m, watts_m, _, pixels_m), (_, flames_cm, watts_cm, _, pixels_cm) = results[1.0], results[0.01]
    assert flames_cm.mean() == pytest.approx(flames_m.mean(), rel=0.1)
    assert watts_cm.mean() == pytest.approx(watts_m.mean(), rel=0.05)
    # The same picture: the flame and the wax and floor it lights, pixel by pixel within the noise.
    brightness_m, brightness_cm = pixels_m.mean(axis=2), pixels_cm.mean(axis=2)
    print(f"mean pixel {brightness_m.mean():.4f} (m) and {brightness_cm.mean():.4f} (cm)")
    assert brightness_cm.mean() == pytest.approx(brightness_m.mean(), rel=0.15)
    lit = brightness_m > 0.02
    assert lit.sum() > 50 and brightness_cm[lit].mean() == pytest.approx(brightness_m[lit].mean(), rel=0.15)


def test_quick_fire_on_a_2_m_cube_is_the_same_fire_at_unit_scales_1_and_0_01(empty_scene, cache_dir, openvdb):
    heights, boxes, watts = {}, {}, {}
    for metres_per_unit in (1.0, 0.01):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        scene = bpy.context.scene
        _set_unit_scale(scene, metres_per_unit)
        bpy.ops.mesh.primitive_cube_add(size=2.0 / metres_per_unit)  # 2 m: 200 units at 0.01
        cube = bpy.context.active_object
        select_only(cube)
        assert bpy.ops.fire.quick_fire() == {"FINISHED"}
        domain = bpy.context.active_object
        lo, hi = domains.domain_bounds(domain)
        boxes[metres_per_unit] = np.concatenate([lo, hi]) * metres_per_unit
        folder = cache_dir / str(metres_per_unit)
        folder.mkdir()
        bake_frames(domain, folder, 30, 24, cache_grids={"DENSITY"})
        frames = range(19, 31)
        heights[metres_per_unit] = _flame_heights(openvdb, domain, frames, metres_per_unit)
        watts[metres_per_unit] = _light_watts(domain, scene, frames, metres_per_unit)
        assert _lights_inside(domain, scene, 30)
        # The bake read the unit scale: changing it makes the bake outdated.
        assert domain.fire.domain.baked_digest == bake_digest(scene, domain)
        scene.unit_settings.scale_length = metres_per_unit * 2
        assert domain.fire.domain.baked_digest != bake_digest(scene, domain)
        scene.unit_settings.scale_length = metres_per_unit
        print(
            f"unit scale {metres_per_unit}: flames {heights[metres_per_unit].mean():.3f} m, "
            f"lights {watts[metres_per_unit].mean():.1f} W"
        )
    np.testing.assert_allclose(boxes[0.01], boxes[1.0], rtol=1e-5, atol=1e-5)  # the same box, in metres
    assert heights[1.0].mean() > 1.0  # a fire 2 m across: flames of metres, not centimetres
    assert heights[0.01].mean() == pytest.approx(heights[1.0].mean(), rel=0.1)
    assert watts[0.01].mean() == pytest.approx(watts[1.0].mean(), rel=0.05)


def test_the_reader_hands_the_engine_obstacles_and_force_fields_in_metres(empty_scene):
    """At a unit scale of 0.01: a 1 m plate 30 cm up (100 and 30 units) with a 5 mm Collision thickness
    (Blender caps it at 1 unit), and a Wind 50 cm away whose reach ends at 40 cm, reach the engine in metres;
    the Wind's strength stays as it is."""
    _set_unit_scale(empty_scene, 0.01)
    bpy.ops.mesh.primitive_plane_add(size=50.0)
    select_only(bpy.context.active_object)
    assert bpy.ops.fire.quick_fire() == {"FINISHED"}
    domain = bpy.context.active_object
    bpy.ops.mesh.primitive_plane_add(size=100.0, location=(0.0, 0.0, 30.0))
    plate = bpy.context.active_object
    plate.modifiers.new("Collision", "COLLISION")
    plate.collision.thickness_outer = 0.5
    bpy.ops.object.effector_add(type="WIND", location=(50.0, 0.0, 10.0))
    wind = bpy.context.active_object
    wind.field.strength = 3.0
    wind.field.use_max_distance, wind.field.distance_max = True, 40.0
    bpy.context.view_layer.update()

    reader = SceneReader(empty_scene, bpy.context.view_layer, domain)
    (obstacle,) = reader.new_obstacles(reader.new_sources())
    corners = obstacle.local_vertices @ obstacle.transform[:3, :3].T + obstacle.transform[:3, 3]
    np.testing.assert_allclose(corners.max(axis=0) - corners.min(axis=0), (1.0, 1.0, 0.0), atol=1e-9)
    np.testing.assert_allclose(corners[:, 2], 0.3, atol=1e-9)
    assert obstacle.settings.thickness == pytest.approx(0.005, rel=1e-6)
    assert obstacle.distance(np.array([[0.0, 0.0, 0.35]]))[0] == pytest.approx(0.05 - 0.005, abs=0.005)
    (field,) = reader.fire_settings().field.force_fields
    np.testing.assert_allclose(np.array(field.transform)[:3, 3], (0.5, 0.0, 0.1), atol=1e-9)
    assert field.distance_max == pytest.approx(0.4, rel=1e-6)
    assert field.strength == pytest.approx(3.0)
