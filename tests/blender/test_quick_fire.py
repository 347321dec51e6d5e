"""Quick Fire: one click from selected meshes to a fire ready to bake; Add Flow Primitive."""

import bpy
import numpy as np
import pytest
from mathutils import Vector

from blender_fire_addon.content import light_rig, material
from blender_fire_addon.core import FireSizeSettings, bounds_diameter, expected_flame_height, wall_area
from blender_fire_addon.operators.quick_fire import ROOM_ABOVE, ROOM_BELOW, ROOM_ROUND
from blender_fire_addon.scene.domains import domain_bounds
from blender_fire_addon.scene.sources import merged_surface
from tests.support.blender_scenes import add_plane, add_sphere, bake, select_only


def _walls(emitters):
    """m² of the emitters' sideways faces (core.wall_area): a solid's sides add to a new fire's heat release."""
    return wall_area(*merged_surface(emitters, bpy.context.evaluated_depsgraph_get()))


def _check_domain(domain, emitters):
    assert domain.type == "VOLUME" and domain.fire.role == "DOMAIN"
    assert domain.fire.domain.cache_directory == f"//fire_cache/{domain.name}/"
    for ob in emitters:
        assert ob.fire.role == "EMITTER" and ob.fire.emitter.domain == domain
    lo, hi = domain_bounds(domain)
    corners = np.array([ob.matrix_world @ Vector(c) for ob in emitters for c in ob.bound_box])
    low, high = corners.min(axis=0), corners.max(axis=0)
    # The box holds every emitter with room round them for the flames of a fire their size, and more above.
    flames = expected_flame_height(FireSizeSettings(), bounds_diameter(low, high), _walls(emitters))
    np.testing.assert_allclose(lo, low - flames * np.array([ROOM_ROUND, ROOM_ROUND, ROOM_BELOW]), atol=1e-4)
    np.testing.assert_allclose(hi, high + flames * np.array([ROOM_ROUND, ROOM_ROUND, ROOM_ABOVE]), atol=1e-4)
    mat = material.domain_material(domain)
    assert mat is not None and set(material.look_nodes(mat)) == {
        material.THRESHOLD_NODE,
        material.COLOUR_NODE,
        material.BRIGHTNESS_NODE,
        material.DENSITY_NODE,
        material.BLUE_BASE_NODE,
        material.BLUE_HEIGHT_NODE,
        material.BLUE_YOUTH_NODE,
        material.BLUE_NODE,
        material.VOLUME_NODE,
        material.SMOKE_DENSITY_NODE,
        material.SMOKE_VOLUME_NODE,
    }
    # The material's density is per world metre, and the fire lights the set through its lights only.
    assert domain.data.render.space == "WORLD" and not domain.visible_diffuse and not domain.visible_shadow
    # No lights until the fire is baked (as Quick Smoke adds only a domain): the bake makes them.
    assert light_rig.light_collection(domain) is None
    settings = domain.fire.domain
    settings.resolution, settings.use_scene_frame_range, settings.frame_start, settings.frame_end = 16, False, 1, 2
    bake(domain)
    lights = light_rig.light_collection(domain)
    assert lights is not None and len(lights.objects) == 12
    assert all(ob.type == "LIGHT" and ob.data.type == "POINT" for ob in lights.objects)
    # The lights light the set, not the fire's volume nor (by default) the burning objects inside it.
    linking = domain.fire.domain.light_linking_collection
    assert set(linking.objects) == {domain, *emitters}
    assert all(entry.light_linking.link_state == "EXCLUDE" for entry in linking.collection_objects)
    assert all(
        ob.light_linking.receiver_collection == linking == ob.light_linking.blocker_collection for ob in lights.objects
    )
    assert bpy.context.active_object == domain


def test_quick_fire_on_a_sphere(empty_scene):
    sphere = add_sphere()
    select_only(sphere)
    assert bpy.ops.fire.quick_fire() == {"FINISHED"}
    _check_domain(bpy.context.active_object, [sphere])


def test_quick_fire_on_a_plane_and_a_sphere_makes_one_domain(empty_scene):
    plane = add_plane(location=(2, 0, 0))
    sphere = add_sphere(location=(-1, 0, 0.5))
    select_only(plane, sphere)
    assert bpy.ops.fire.quick_fire() == {"FINISHED"}
    domain = bpy.context.active_object
    _check_domain(domain, [plane, sphere])
    assert [ob.name for ob in bpy.data.objects if ob.fire.role == "DOMAIN"] == [domain.name]


def test_quick_fire_on_a_moving_mesh_spans_its_path(empty_scene):
    """A sphere keyframed 2 m along X over the scene's frames: the box reaches round both ends of its path, with
    the room of a fire the sphere's size (not its path's), and the scene stays at its frame."""
    scene = empty_scene
    scene.frame_start, scene.frame_end = 1, 24
    sphere = add_sphere(radius=0.25)
    for frame, x in ((1, 0.0), (24, 2.0)):
        sphere.location.x = x
        sphere.keyframe_insert("location", index=0, frame=frame)
    scene.frame_set(5)
    start = sphere.matrix_world.translation.copy()
    select_only(sphere)
    assert bpy.ops.fire.quick_fire() == {"FINISHED"}
    domain = bpy.context.active_object
    assert scene.frame_current == 5 and sphere.matrix_world.translation == start
    lo, hi = domain_bounds(domain)
    box = np.array([tuple(c) for c in sphere.bound_box])  # the sphere's own box, at x = 0 and at x = 2
    low, high = box.min(axis=0), box.max(axis=0) + [2.0, 0.0, 0.0]
    flames = expected_flame_height(
        FireSizeSettings(), bounds_diameter(box.min(axis=0), box.max(axis=0)), _walls([sphere])
    )
    np.testing.assert_allclose(lo, low - flames * np.array([ROOM_ROUND, ROOM_ROUND, ROOM_BELOW]), atol=1e-4)
    np.testing.assert_allclose(hi, high + flames * np.array([ROOM_ROUND, ROOM_ROUND, ROOM_ABOVE]), atol=1e-4)


def test_quick_fire_reports_what_it_cannot_burn(empty_scene):
    sphere = add_sphere()
    bpy.ops.object.camera_add()
    camera = bpy.context.active_object
    select_only(sphere, camera)
    assert bpy.ops.fire.quick_fire() == {"FINISHED"}  # the sphere burns; the camera is named in a warning
    assert camera.fire.role == "NONE"

    bpy.ops.object.empty_add()
    empty = bpy.context.active_object
    select_only(empty)
    domains = len(bpy.data.volumes)
    with pytest.raises(RuntimeError, match='Nothing to set on fire: "Empty" has no faces to burn'):
        bpy.ops.fire.quick_fire()
    select_only()
    with pytest.raises(
        RuntimeError, match=r"Select at least one object with faces \(a mesh, curve or text\) to set on fire"
    ):
        bpy.ops.fire.quick_fire()
    assert len(bpy.data.volumes) == domains


@pytest.mark.parametrize("kind", ["SOURCE", "SINK", "VORTEX"])
def test_add_flow_primitive_at_the_cursor(empty_scene, kind):
    sphere = add_sphere()
    select_only(sphere)
    bpy.ops.fire.quick_fire()
    domain = bpy.context.active_object
    empty_scene.cursor.location = (0.3, -0.2, 1.1)
    assert bpy.ops.fire.add_flow_primitive(kind=kind) == {"FINISHED"}
    primitive = bpy.context.active_object
    assert primitive.type == "EMPTY" and primitive.fire.role == "FLOW"
    assert primitive.fire.flow.kind == kind and primitive.fire.flow.domain == domain
    assert tuple(primitive.location) == pytest.approx((0.3, -0.2, 1.1))
    primitive.fire.flow.radius = 0.7  # the Empty shows the radius of influence
    assert primitive.empty_display_size == pytest.approx(0.7)


def test_add_flow_primitive_needs_a_domain(empty_scene):
    with pytest.raises(RuntimeError, match="Select a fire domain"):
        bpy.ops.fire.add_flow_primitive(kind="VORTEX")
    assert not [ob for ob in bpy.data.objects if ob.type == "EMPTY"]


def _flat(settings):
    def walk(prefix, value):
        if isinstance(value, dict):
            for k, v in value.items():
                yield from walk(f"{prefix}{k}.", v)
        elif isinstance(value, (list, tuple)):
            for i, v in enumerate(value):
                yield from walk(f"{prefix}{i}.", v)
        else:
            yield prefix.rstrip("."), value

    return dict(walk("", settings))


def test_a_new_domain_starts_from_the_engines_defaults(empty_scene):
    from blender_fire_addon.core import DensitySettings, FireSettings, LightTableSettings
    from blender_fire_addon.core.density import DOMAIN_FLAME_SHELL, DOMAIN_FLAME_SHELL_GAIN
    from blender_fire_addon.properties import FLAME_DETAIL
    from blender_fire_addon.scene import engine_settings

    select_only(add_sphere())
    bpy.ops.fire.quick_fire()
    settings = bpy.context.active_object.fire.domain
    ours = _flat(engine_settings.fire_settings(settings, 1 / 48, []).as_dict())
    engine = _flat(FireSettings(time_step=1 / 48).as_dict())
    assert ours.keys() == engine.keys()
    for name, value in engine.items():
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            assert ours[name] == pytest.approx(value, rel=1e-6), name
        else:
            assert ours[name] == value, name
    density = engine_settings.density_settings(settings)
    # The one difference on purpose: the engine's glimmers are the paper's smooth ones (detail 0); a domain
    # starts with the close-up detail on (properties.FLAME_DETAIL).
    assert DensitySettings().detail == 0 < FLAME_DETAIL == pytest.approx(density.detail)
    # And the luminous shell, the domains' own (core/density.py DOMAIN_FLAME_SHELL; the engine's flame fills its
    # glimmers, DensitySettings().flame_shell 0).
    assert density.flame_shell == pytest.approx(DOMAIN_FLAME_SHELL) and DensitySettings().flame_shell == 0
    assert density.flame_shell_gain == pytest.approx(DOMAIN_FLAME_SHELL_GAIN)
    for name in set(DensitySettings.__dataclass_fields__) - {"detail", "flame_shell", "flame_shell_gain"}:
        assert getattr(density, name) == pytest.approx(getattr(DensitySettings(), name), rel=1e-6), name
    lights = engine_settings.light_settings(settings)
    assert lights.cells == LightTableSettings().cells
    assert lights.strength == LightTableSettings().strength == 1  # as bright as the material glows
    assert lights.jitter == pytest.approx(LightTableSettings().jitter)


def test_quick_fire_leaves_the_scenes_lights_as_they_are_until_the_bake(empty_scene, cache_dir):
    """Blender's default scene: a cube and a light. Quick Fire adds a domain and no light; the bake adds the
    fire's lights, in their own collection."""
    scene = bpy.context.scene
    lamp = bpy.data.objects.new("Light", bpy.data.lights.new("Light", "POINT"))
    scene.collection.objects.link(lamp)
    bpy.ops.mesh.primitive_cube_add()
    cube = bpy.context.active_object

    def light_count():
        return sum(ob.type == "LIGHT" for ob in scene.objects)

    before, collections = light_count(), len(bpy.data.collections)
    select_only(cube)
    assert bpy.ops.fire.quick_fire() == {"FINISHED"}
    domain = bpy.context.active_object
    assert light_count() == before and len(bpy.data.collections) == collections
    settings = domain.fire.domain
    settings.cache_directory, settings.resolution = str(cache_dir), 16
    settings.use_scene_frame_range, settings.frame_start, settings.frame_end = False, 1, 2
    bake(domain)
    assert light_count() == before + 12
    assert light_rig.light_collection(domain).name == "Fire Lights"
