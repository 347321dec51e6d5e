"""Particles and points as emitters: a particle system's alive particles, a Geometry Nodes point cloud, a mesh's
vertices; each point a small burning ball carrying its velocity; a dead particle's fire goes out."""

import bpy
import numpy as np
import pytest

from tests.support.blender_scenes import add_plane, bake, frame_path, quick_fire, total_density, world_density


def _particles(obj, *, count, frames, lifetime, size=0.03, normal=0.0):
    obj.modifiers.new("Sparks", "PARTICLE_SYSTEM")
    settings = obj.particle_systems[0].settings
    settings.count = count
    settings.frame_start, settings.frame_end = frames
    settings.lifetime = lifetime
    settings.particle_size = size
    settings.normal_factor = normal
    settings.effector_weights.gravity = 0.0  # they stay where they are born (or rise with their normal speed)
    return obj.particle_systems[0]


def _alive_particles(obj, frame):
    bpy.context.scene.frame_set(frame)
    system = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).particle_systems[0]
    n = len(system.particles)
    location, state = np.empty(n * 3, np.float32), np.empty(n, np.int32)
    system.particles.foreach_get("location", location)
    system.particles.foreach_get("alive_state", state)
    alive = bpy.types.Particle.bl_rna.properties["alive_state"].enum_items["ALIVE"].value
    return location.reshape(-1, 3)[state == alive]


@pytest.fixture
def moving_emitter(empty_scene):
    """A 20 cm plane keyframed from x = −0.6 to +0.6 over frames 1–24, shedding 300 particles that live 8 frames."""
    empty_scene.frame_end = 24  # Quick Fire's box spans where the emitter goes over these frames
    plane = add_plane(size=0.2, location=(-0.6, 0.0, 0.2))
    for frame, x in ((1, -0.6), (24, 0.6)):
        plane.location.x = x
        plane.keyframe_insert("location", index=0, frame=frame)
    _particles(plane, count=300, frames=(1, 24), lifetime=8)
    return plane


def test_particles_on_a_moving_emitter_burn_where_they_are_and_trail_behind(moving_emitter, cache_dir, openvdb):
    plane = moving_emitter
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=40, frames=(1, 20))
    plane.fire.emitter.emission = "PARTICLES"
    plane.fire.emitter.glimmer_rate = 600.0
    assert bake(domain) == {"FINISHED"}
    points, density = world_density(openvdb, frame_path(domain, 20), domain)
    assert density.sum() > 0
    particles = _alive_particles(plane, 20)
    assert 50 < len(particles) < 200
    voxel = max(domain.dimensions) / domain.fire.domain.resolution
    low = points[:, 2] < particles[:, 2].max() + 0.05  # the gas at the particles, before it rises away
    centroid = (points[low] * density[low, None]).sum(axis=0) / density[low].sum()
    offset = centroid[:2] - particles[:, :2].mean(axis=0)
    assert np.all(np.abs(offset) < 2 * voxel), (offset, voxel)
    ahead = density[points[:, 0] > particles[:, 0].max() + 2 * voxel].sum()
    behind = density[points[:, 0] < particles[:, 0].min() - 2 * voxel].sum()
    # None ahead of the foremost particle; behind the last one alive, the fire of those that died burns out.
    assert ahead < 0.01 * density.sum() and behind > 20 * ahead


def test_a_dead_particles_fire_goes_out(empty_scene, cache_dir, openvdb):
    plane = add_plane(size=0.4)
    _particles(plane, count=100, frames=(1, 3), lifetime=6)  # all dead after frame 9
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=24, frames=(1, 40))
    plane.fire.emitter.emission = "PARTICLES"
    plane.fire.emitter.glimmer_rate = 1000.0
    assert bake(domain) == {"FINISHED"}
    assert total_density(openvdb, frame_path(domain, 6)) > 0
    assert total_density(openvdb, frame_path(domain, 40)) == 0


def _geometry_nodes_points():
    """A mesh object whose Geometry Nodes turn a 0.6 m grid into 49 points of radius 4 cm."""
    obj = bpy.data.objects.new("Point Cloud", bpy.data.meshes.new("Nothing"))
    bpy.context.scene.collection.objects.link(obj)
    group = bpy.data.node_groups.new("Points Maker", "GeometryNodeTree")
    group.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    output = group.nodes.new("NodeGroupOutput")
    grid = group.nodes.new("GeometryNodeMeshGrid")
    grid.inputs["Size X"].default_value = grid.inputs["Size Y"].default_value = 0.6
    grid.inputs["Vertices X"].default_value = grid.inputs["Vertices Y"].default_value = 7
    points = group.nodes.new("GeometryNodeMeshToPoints")
    points.inputs["Radius"].default_value = 0.04
    group.links.new(grid.outputs["Mesh"], points.inputs["Mesh"])
    group.links.new(points.outputs["Points"], output.inputs[0])
    obj.modifiers.new("Points", "NODES").node_group = group
    return obj


def test_a_geometry_nodes_point_cloud_emits(empty_scene, cache_dir, openvdb):
    cloud = _geometry_nodes_points()
    anchor = add_plane(size=0.6)  # Quick Fire needs faces to size the box; the cloud is an emitter of it
    domain = quick_fire(anchor, cache_dir=cache_dir, resolution=32, frames=(1, 8))
    anchor.fire.role = "NONE"
    cloud.fire.role = "EMITTER"
    cloud.fire.emitter.domain = domain
    cloud.fire.emitter.emission = "POINTS"
    bpy.context.view_layer.objects.active = cloud
    assert bpy.ops.fire.rate_for_size() == {"FINISHED"}  # its role set by hand: the default's rate for its size
    assert bake(domain) == {"FINISHED"}
    points, density = world_density(openvdb, frame_path(domain, 8), domain)
    assert density.sum() > 0
    low = points[:, 2] < 0.15
    assert np.all(np.abs(points[low, :2]) < 0.45)  # round the points, none beyond them
    centroid = (points[low, :2] * density[low, None]).sum(axis=0) / density[low].sum()
    assert np.all(np.abs(centroid) < 0.06)


def test_bad_particle_and_point_emitters_are_named(empty_scene, cache_dir):
    plane = add_plane(size=0.4)
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=16, frames=(1, 4))
    plane.fire.emitter.emission = "PARTICLES"
    with pytest.raises(RuntimeError, match="emits from particles but has no particle system"):
        bake(domain)
    system = _particles(plane, count=10, frames=(1, 2), lifetime=4)
    system.settings.type = "HAIR"
    with pytest.raises(RuntimeError, match="is hair, whose strands are never alive particles"):
        bake(domain)
    system.settings.type = "EMITTER"
    system.settings.frame_start, system.settings.frame_end, system.settings.lifetime = 20, 30, 5
    with pytest.raises(RuntimeError, match="is alive during frames 1–4"):
        bake(domain)
    cloud = bpy.data.objects.new("Cloud", bpy.data.pointclouds.new("Cloud"))
    bpy.context.scene.collection.objects.link(cloud)
    plane.fire.role = "NONE"
    cloud.fire.role, cloud.fire.emitter.domain, cloud.fire.emitter.emission = "EMITTER", domain, "VOLUME"
    with pytest.raises(RuntimeError, match="is a point cloud, which has no volume to burn: set its Emit From"):
        bake(domain)


def test_changed_particle_settings_outdate_the_bake(moving_emitter, cache_dir):
    from blender_fire_addon.scene.bake_digest import bake_digest

    plane = moving_emitter
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=16, frames=(1, 4))
    plane.fire.emitter.emission = "PARTICLES"
    scene = bpy.context.scene
    before = bake_digest(scene, domain)
    plane.particle_systems[0].settings.lifetime = 9
    assert bake_digest(scene, domain) != before


def test_a_resumed_bake_of_particles_weights_and_jets_is_the_uninterrupted_one(empty_scene, cache_dir):
    from tests.support.blender_scenes import baked_grids, cancel_after, same_grids

    empty_scene.frame_end = 12
    sparks = add_plane(size=0.3, location=(-0.3, 0.0, 0.0))
    _particles(sparks, count=120, frames=(1, 12), lifetime=6, normal=0.3)
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=6, y_subdivisions=6, size=0.4, location=(0.3, 0.0, 0.0))
    burner = bpy.context.active_object
    group = burner.vertex_groups.new(name="Fuel")
    group.add([v.index for v in burner.data.vertices if v.co.x > 0], 1.0, "REPLACE")
    domain = quick_fire(sparks, burner, cache_dir=cache_dir, resolution=20, frames=(1, 12))
    sparks.fire.emitter.emission = "PARTICLES"
    sparks.fire.emitter.glimmer_rate = 600.0
    burner.fire.emitter.vertex_maps.fuel_from, burner.fire.emitter.vertex_maps.fuel_name = "VERTEX_GROUP", "Fuel"
    burner.fire.emitter.jet.velocity = (0.5, 0.0, 0.0)
    # Blender's particles at a sub-frame depend on which frames it evaluated before, unless their cache is
    # baked: baked, a resumed fire (or a farm's part) reads the particles the uninterrupted one read.
    with bpy.context.temp_override(scene=empty_scene):
        assert bpy.ops.ptcache.bake_all(bake=True) == {"FINISHED"}
    outcome = cancel_after(domain, 4)
    last = outcome.frames[1]
    assert outcome.cancelled and last < 12
    assert bpy.ops.fire.resume_bake(domain=domain.name) == {"FINISHED"}
    resumed = baked_grids(domain, (last + 1, 12))
    assert bake(domain) == {"FINISHED"}
    assert same_grids(baked_grids(domain, (last + 1, 12)), resumed)


def test_the_preview_burns_particles(empty_scene, cache_dir):
    from blender_fire_addon.preview import live

    plane = add_plane(size=0.4)
    _particles(plane, count=100, frames=(1, 20), lifetime=10)
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=16, frames=(1, 20))
    plane.fire.emitter.emission = "PARTICLES"
    plane.fire.emitter.glimmer_rate = 1000.0
    empty_scene.frame_set(1)
    domain.fire.domain.preview.enabled = True
    for frame in range(2, 9):
        empty_scene.frame_set(frame)
    sim = live.preview_of(domain).simulation.sim
    assert sim.sources[0].kind == "POINTS" and sim.sources[0].alive.sum() > 10
    assert len(sim.glimmers) > 0
    domain.fire.domain.preview.enabled = False


def test_points_burn_by_their_fuel_attribute(empty_scene, cache_dir, openvdb):
    cloud = _geometry_nodes_points()
    group = cloud.modifiers[0].node_group
    points, output = group.nodes["Mesh to Points"], group.nodes["Group Output"]
    store = group.nodes.new("GeometryNodeStoreNamedAttribute")
    store.data_type, store.domain = "FLOAT", "POINT"
    store.inputs["Name"].default_value = "fuel"
    position = group.nodes.new("GeometryNodeInputPosition")
    axes = group.nodes.new("ShaderNodeSeparateXYZ")
    right = group.nodes.new("ShaderNodeMath")
    right.operation = "GREATER_THAN"
    right.inputs[1].default_value = 0.0
    group.links.new(position.outputs[0], axes.inputs[0])
    group.links.new(axes.outputs["X"], right.inputs[0])
    group.links.new(points.outputs["Points"], store.inputs["Geometry"])
    group.links.new(right.outputs[0], store.inputs["Value"])
    group.links.new(store.outputs["Geometry"], output.inputs[0])
    anchor = add_plane(size=0.6)
    domain = quick_fire(anchor, cache_dir=cache_dir, resolution=32, frames=(1, 8))
    anchor.fire.role = "NONE"
    cloud.fire.role, cloud.fire.emitter.domain, cloud.fire.emitter.emission = "EMITTER", domain, "POINTS"
    cloud.fire.emitter.vertex_maps.fuel_from, cloud.fire.emitter.vertex_maps.fuel_name = "ATTRIBUTE", "fuel"
    assert bake(domain) == {"FINISHED"}
    where, density = world_density(openvdb, frame_path(domain, 8), domain)
    low = where[:, 2] < 0.15
    assert density[low].sum() > 0
    assert density[low & (where[:, 0] < -0.1)].sum() < 0.02 * density[low].sum()  # the unfuelled half
    cloud.fire.emitter.vertex_maps.fuel_name = "heat"
    with pytest.raises(RuntimeError, match='has no point attribute "heat" to read its fuel from'):
        bake(domain)


def test_a_farms_parts_of_a_particle_fire_write_the_full_bakes_frames(
    empty_scene, cache_dir, tmp_path, capsys, openvdb
):
    import pathlib

    from blender_fire_addon.bake import cli
    from blender_fire_addon.bake import folder as bake_folder
    from tests.support.blender_scenes import vdb_contents

    empty_scene.frame_end = 8
    plane = add_plane(size=0.3)
    plane.location.x = -0.2
    plane.keyframe_insert("location", index=0, frame=1)
    plane.location.x = 0.2
    plane.keyframe_insert("location", index=0, frame=8)
    _particles(plane, count=150, frames=(1, 8), lifetime=5, normal=0.3)
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=20, frames=(1, 8))
    plane.fire.emitter.emission = "PARTICLES"
    plane.fire.emitter.glimmer_rate = 600.0
    domain.fire.domain.state_files = "EVERY_FRAME"
    blend = tmp_path / "sparks.blend"
    full, parts, unbaked = tmp_path / "full", tmp_path / "parts", tmp_path / "unbaked"

    def run(*argv):
        code = cli.main([str(a) for a in argv])
        return code, capsys.readouterr()[1]

    name = plane.name
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    code, err = run(blend, "--frames", "1-2", "--output", unbaked)  # the particles' cache not baked: told so
    assert code == 0 and f'"{name}" burns particles whose cache is not baked' in err, err
    bpy.ops.wm.open_mainfile(filepath=str(blend))  # the command loaded the file: its scene is the one baked
    with bpy.context.temp_override(scene=bpy.context.scene):  # baked: every process reads the same particles
        assert bpy.ops.ptcache.bake_all(bake=True) == {"FINISHED"}
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))

    code, err = run(blend, "--output", full)
    assert code == 0 and "cache is not baked" not in err, err
    code, err = run(blend, "--frames", "5-6", "--output", parts)  # replays frames 1-4 first
    assert code == 0, err
    assert run(blend, "--frames", "1-4", "--output", parts)[0] == 0
    code, err = run(blend, "--frames", "7-8", "--output", parts)  # resumes from frame 6's state
    assert code == 0 and "resuming from the saved state of frame 6" in err
    for frame in range(1, 9):
        assert vdb_contents(openvdb, bake_folder.frame_file(parts, frame)) == vdb_contents(
            openvdb, bake_folder.frame_file(full, frame)
        ), frame
    assert len(sorted(pathlib.Path(parts).glob("fire_*.vdb"))) == 8
    assert total_density(openvdb, bake_folder.frame_file(full, 8)) > 0  # a fire, not empty frames, compared
