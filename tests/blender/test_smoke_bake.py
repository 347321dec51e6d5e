"""Smoke in a baked frame lands where the puffs are: above the flames, up through the domain, whatever the
domain's place (every preset's domain is centred above its fire, not at the world origin)."""

import bpy
import numpy as np

from tests.support.blender_scenes import frame_path, world_density


def test_a_presets_smoke_rises_above_its_flames_through_the_domain(empty_scene, cache_dir, openvdb):
    assert bpy.ops.fire.add_preset_fire(preset="TORCH") == {"FINISHED"}
    domain = bpy.context.active_object
    settings = domain.fire.domain
    assert settings.smoke.amount > 0
    settings.cache_directory = str(cache_dir)
    settings.resolution = 32
    settings.use_scene_frame_range = False
    settings.frame_start, settings.frame_end = 1, 48
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
    path = frame_path(domain, 48)
    flame_points, flame = world_density(openvdb, path, domain, "flame")
    smoke_points, smoke = world_density(openvdb, path, domain, "density")
    assert smoke.size > 50
    centre_z = domain.matrix_world.translation.z
    flame_top = np.percentile(flame_points[flame > 0.1, 2], 99)
    smoke_z = np.average(smoke_points[:, 2], weights=smoke)
    # The torch's domain reaches from 0.55 to 1.45 m; its flames end near 1 m. Smoke once ended at the height
    # of the domain's centre (its grid was the domain's box centred at the world origin).
    print(f"domain centre {centre_z:.2f} m, flame top {flame_top:.2f} m, smoke centre {smoke_z:.2f} m")
    assert smoke_z > flame_top
    assert np.average(smoke_points[:, 2] > centre_z + 0.5 * domain.scale.z, weights=smoke) > 0.3
