"""Presets: the Domain panel's settings presets (shipped and the artist's own) and the preset fires, each
of which builds its scene, bakes and renders visible fire."""

import ast
import os
import pathlib

import bpy
import numpy as np
import pytest

from blender_fire_addon.content import artist_presets, preset_scenes, settings_presets
from blender_fire_addon.panels.physics import FIRE_PT_domain
from tests.support.blender_scenes import density_centroid, frame_path, render
from tools import fire_render, make_presets

SHIPPED = ("Candle", "Torch", "Campfire", "Burning_Ring", "Moving_Torch", "Tempest", "Gas_Burner")


def _new_domain(name="Fire"):
    domain = bpy.data.objects.new(name, bpy.data.volumes.new(name))
    bpy.context.scene.collection.objects.link(domain)
    domain.fire.role = "DOMAIN"
    return domain


def _assignments(path) -> dict:
    """{"domain.glimmers.chain_step": value, ...} of a preset file."""
    out = {}
    for node in ast.parse(pathlib.Path(path).read_text()).body:
        if isinstance(node, ast.Assign) and ast.unparse(node.targets[0]).startswith("domain."):
            out[ast.unparse(node.targets[0])] = ast.literal_eval(node.value)
    return out


def _value(domain_settings, path):
    target = domain_settings
    for name in path.split(".")[1:]:
        target = getattr(target, name)
    return tuple(target) if hasattr(target, "__len__") and not isinstance(target, str) else target


def test_the_domain_panel_lists_the_shipped_presets(addon):
    assert hasattr(FIRE_PT_domain, "draw_header_preset")
    assert settings_presets.SHIPPED_PRESETS in bpy.utils.preset_paths(settings_presets.PRESET_SUBDIR)
    for stem in SHIPPED:
        assert bpy.utils.preset_find(stem, settings_presets.PRESET_SUBDIR) == settings_presets.shipped_preset_path(stem)


@pytest.mark.parametrize("stem", SHIPPED)
def test_a_shipped_preset_sets_every_setting_it_holds(empty_scene, stem):
    domain = _new_domain()
    settings = domain.fire.domain
    settings.glimmers.chain_step, settings.field.wind, settings.lights.cells = 0.5, (3.0, 2.0, 1.0), (5, 5, 5)
    settings_presets.load_preset(bpy.context, domain, settings_presets.shipped_preset_path(stem))
    written = _assignments(settings_presets.shipped_preset_path(stem))
    for path, value in written.items():
        expected = value if isinstance(value, str) else pytest.approx(value, rel=1e-6)
        assert _value(settings, path) == expected, path
    for path, value in make_presets.RECIPES[stem].items():
        if path in artist_presets.FIRE_PATHS or path in artist_presets.DENSITY_PATHS:
            continue  # re-expressed through the artist controls (test_preset_artist_layer)
        assert _value(settings, "domain." + path) == pytest.approx(value, rel=1e-6), path


def test_shipped_presets_are_complete_and_follow_their_recipes(empty_scene, tmp_path):
    """Every shipped preset sets what Add Preset saves today (a new setting must be added to them), with
    its recipe's values. If this fails, run `.venv/bin/python -m tools.make_presets`."""
    for generated in make_presets.write_presets(tmp_path):
        shipped = _assignments(settings_presets.shipped_preset_path(generated.stem))
        fresh = _assignments(generated)
        assert shipped.keys() == fresh.keys(), f"{generated.stem}: run python -m tools.make_presets"
        for path in make_presets.RECIPES[generated.stem]:
            assert shipped["domain." + path] == pytest.approx(fresh["domain." + path]), path


@pytest.mark.parametrize("key, k", [("CAMPFIRE", make_presets.CAMPFIRE_SIZE), ("TEMPEST", make_presets.TEMPEST_SIZE)])
def test_the_fires_that_shed_embers_shed_the_embers_judged_on_them_at_their_own_size(empty_scene, key, k):
    """Their ember settings are their reference fire's (embers follow the fire's size): at the size Add › Fire
    makes them (k times the reference) they are the default embers, at the rate the recipe names."""
    from blender_fire_addon.core import EmberSettings, footprint, scale_factor, scaled_settings
    from blender_fire_addon.scene.reader import SceneReader

    assert bpy.ops.fire.add_preset_fire(preset=key) == {"FINISHED"}
    domain = bpy.context.active_object
    reader = SceneReader(empty_scene, bpy.context.view_layer, domain)
    settings = reader.fire_settings()
    assert scale_factor(settings.size, footprint(reader.new_sources())) == pytest.approx(k, rel=1e-3)
    assert scaled_settings(settings, k).embers == settings.embers  # each ember scales itself, at its birth
    e, default, root = settings.embers, EmberSettings(), k**0.5
    assert e.rate / root == pytest.approx({"CAMPFIRE": 15.0, "TEMPEST": 25.0}[key], rel=1e-6)
    for name in ("kick", "drag_time", "fall_speed", "cooling_time"):
        assert getattr(e, name) * root == pytest.approx(getattr(default, name), rel=1e-6), name
    assert np.array(e.lifetime) * root == pytest.approx(default.lifetime, rel=1e-6)
    assert np.array(e.size) * k == pytest.approx(default.size, rel=1e-6)


def test_a_users_preset_is_saved_in_the_user_scripts_folder_and_loads(empty_scene):
    domain = _new_domain()
    settings = domain.fire.domain
    settings.field.buoyancy, settings.density.thickness = 4.5, 0.02
    with bpy.context.temp_override(object=domain, active_object=domain):
        assert bpy.ops.fire.domain_preset_add(name="My Slow Fire") == {"FINISHED"}
    path = bpy.utils.preset_find("My_Slow_Fire", settings_presets.PRESET_SUBDIR)
    user_folder = bpy.utils.user_resource("SCRIPTS", path=os.path.join("presets", settings_presets.PRESET_SUBDIR))
    assert path and os.path.dirname(path) == user_folder
    assert not path.startswith(settings_presets.EXTENSION_ROOT)

    settings.field.buoyancy, settings.density.thickness = 9.0, 0.06
    settings_presets.load_preset(bpy.context, domain, path)
    assert settings.field.buoyancy == pytest.approx(4.5) and settings.density.thickness == pytest.approx(0.02)

    with bpy.context.temp_override(object=domain, active_object=domain):
        bpy.ops.fire.domain_preset_add(name="My_Slow_Fire", remove_name=True)
        assert not os.path.exists(path)
        with pytest.raises(RuntimeError, match="cannot be removed"):  # the shipped ones stay
            bpy.ops.fire.domain_preset_add(name="Campfire", remove_name=True)
    assert os.path.isfile(settings_presets.shipped_preset_path("Campfire"))


def _bake_preset(key, cache_dir, frames=8, resolution=32):
    assert bpy.ops.fire.add_preset_fire(preset=key) == {"FINISHED"}
    domain = bpy.context.active_object
    settings = domain.fire.domain
    settings.cache_directory = str(cache_dir)
    settings.resolution = resolution  # small grids: the test is about the preset working, not its detail
    settings.use_scene_frame_range = False
    settings.frame_start, settings.frame_end = 1, frames
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
    return domain


def test_a_preset_added_while_a_domain_is_active_gets_surface_materials(empty_scene):
    """Blender 4.5 gives a new material a Principled Volume tree while a volume is the active object."""
    assert bpy.ops.fire.add_preset_fire(preset="CANDLE") == {"FINISHED"}  # leaves its domain active
    assert bpy.context.active_object.type == "VOLUME"
    assert bpy.ops.fire.add_preset_fire(preset="TORCH") == {"FINISHED"}
    for ob in bpy.data.collections["Torch"].objects:
        if ob.type == "MESH":
            tree = ob.data.materials[0].node_tree
            output = next(n for n in tree.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
            assert output.inputs["Surface"].is_linked and not output.inputs["Volume"].is_linked, ob.name


@pytest.mark.parametrize("key", [p.key for p in preset_scenes.PRESET_FIRES])
def test_each_preset_fire_bakes_and_renders_visible_fire(empty_scene, cache_dir, tmp_path, key):
    bpy.context.scene.cursor.location = (2.0, -1.0, 0.5)  # built where the artist points
    frames = 16 if key == "BURNING_RING" else 8  # the ring starts from one point: give it time to spread
    domain = _bake_preset(key, cache_dir, frames=frames)
    preset = preset_scenes.preset_fire(key)
    assert preset.label in bpy.data.collections
    members = bpy.data.collections[preset.label].objects
    emitters = [ob for ob in members if ob.fire.role == "EMITTER"]
    assert emitters and all(ob.fire.emitter.domain == domain for ob in emitters)
    centre = np.mean([ob.matrix_world.translation for ob in emitters], axis=0)  # the fuel (the box may reach
    assert np.linalg.norm(centre[:2] - (2.0, -1.0)) < 1.0  # downwind of it)
    assert len(domain.fire.domain.light_collection.objects) == int(np.prod(domain.fire.domain.lights.cells))

    fire_render.stage(empty_scene, domain, width=64, height=64, samples=16)
    empty_scene.frame_set(frames)
    pixels = render(empty_scene, tmp_path / f"{key}.png")
    warm = pixels[:, :, 0] > pixels[:, :, 2] + 0.1
    if key == "GAS_BURNER":  # premixed gas burns blue (Flame Colour)
        warm = pixels[:, :, 2] > pixels[:, :, 0] + 0.1
    fire = pixels[(pixels.max(axis=2) > 0.35) & warm]
    assert len(fire) >= 12, f"{key}: only {len(fire)} bright, warm (or, for gas, blue) pixels"


def test_the_burning_ring_is_lit_at_one_point_and_its_maps_travel_with_the_file(empty_scene, cache_dir, openvdb):
    domain = _bake_preset("BURNING_RING", cache_dir)
    plane = bpy.data.objects["Burning Ring Plane"]
    emitter = plane.fire.emitter
    assert emitter.fuel_image.packed_file is not None and emitter.propagation_image.packed_file is not None
    # A quarter of a second after the start only the +X side of the ring (black in the propagation map) burns.
    x, y, _ = density_centroid(openvdb, frame_path(domain, 6), domain)
    assert x > 0.45 and abs(y) < 0.25
    # The plane is the floor the ring runs over: its lights light it (Light the Emitters), the fire does not.
    assert domain.fire.domain.lights.light_emitters
    assert domain.fire.domain.puffing.strength == 0  # a line of fire round a ring, not a pool: it sheds no rings
    assert set(domain.fire.domain.light_linking_collection.objects) == {domain}


def test_the_moving_torch_moves_and_its_fire_follows(empty_scene, cache_dir, openvdb):
    domain = _bake_preset("MOVING_TORCH", cache_dir, frames=24)
    head = bpy.data.objects["Torch Head"]
    scene = bpy.context.scene
    scene.frame_set(1)
    start = head.matrix_world.translation.x
    scene.frame_set(24)
    assert head.matrix_world.translation.x > start + 0.5  # swinging towards +X
    # At a steady pace between brisk turns (its flames trail at one length, so their puffing shows): the same
    # speed, about 1.1 m/s, over the middle of the crossing, and still at the end.
    fps = scene.render.fps / scene.render.fps_base
    xs = []
    for frame in range(8, 32):
        scene.frame_set(frame)
        xs.append(head.matrix_world.translation.x)
    speeds = np.diff(xs) * fps
    assert 1.0 < speeds.min() and speeds.max() < 1.2, speeds
    scene.frame_set(37)
    turn = head.matrix_world.translation.x
    scene.frame_set(38)
    assert abs(head.matrix_world.translation.x - turn) * fps < 0.5
    first = density_centroid(openvdb, frame_path(domain, 4), domain)[0]
    last = density_centroid(openvdb, frame_path(domain, 24), domain)[0]
    assert last > first + 0.4
    # Its lights go with it: the light table's box spans the swing, and the lit cells follow the fire.
    lights = list(domain.fire.domain.light_collection.objects)
    centres = []
    for frame in (4, 24):
        scene.frame_set(frame)
        energy = np.array([ob.data.energy for ob in lights])
        centres.append(float(np.dot(energy, [ob.matrix_world.translation.x for ob in lights]) / energy.sum()))
    assert centres[1] > centres[0] + 0.4, centres
