"""The scenes the bake benchmarks bake, staged in bpy the same way for each (bench_scaling, bench_memory)."""

from __future__ import annotations


def staged_domain(scene: str, resolution: int, last_frame: int, cache_directory: str):
    """A factory-fresh scene with the add-on registered and ``scene``'s fire: "quick" (Quick Fire on an
    icosphere of radius 0.5) or a preset fire's name (e.g. "tempest"); its domain at ``resolution``, baking
    frames 1 … ``last_frame`` into ``cache_directory``. Returns the domain object."""
    import bpy

    import blender_fire_addon

    blender_fire_addon.register()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    if scene == "quick":
        bpy.context.scene.frame_start, bpy.context.scene.frame_end = 1, last_frame
        bpy.ops.mesh.primitive_ico_sphere_add(radius=0.5)
        bpy.ops.fire.quick_fire()
    else:
        bpy.ops.fire.add_preset_fire(preset=scene.upper())
    domain = next(o for o in bpy.context.scene.objects if o.fire.role == "DOMAIN")
    settings = domain.fire.domain
    settings.resolution = resolution
    settings.use_scene_frame_range = False
    settings.frame_start, settings.frame_end = 1, last_frame
    settings.cache_directory = cache_directory
    return domain
