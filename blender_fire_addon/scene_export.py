"""Blender scene → plain arrays and settings for the engine (main thread only).

Everything here reads the scene as it is at the current (sub)frame; the bake calls it once per simulation
step after ``scene.frame_set``, so animated values and moving or deforming meshes are seen where they are.
"""

from dataclasses import dataclass

import numpy as np

from . import bake_checks
from .bake_checks import BakeProblem
from .core import (
    FieldSettings,
    FireSettings,
    FireSizeSettings,
    FlowPrimitive,
    GlimmerSettings,
    PuffSettings,
    SurfaceSource,
    VolumeSource,
    VortexParticleSettings,
)
from .core.density import DensitySettings, GridSpec
from .core.lights import LightTableSettings
from .core.validation import FireSettingsError

VOLUME_MAP_RESOLUTION = 24
"""Cells per side of the grid a 3D texture map is sampled on (over the emitter's local bounds)."""

UNIT_CUBE_CORNERS = np.array([[x, y, z, 1.0] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])

GRADIENT_AXES = {"POS_X": (0, 1), "POS_Y": (1, 1), "POS_Z": (2, 1), "NEG_X": (0, -1), "NEG_Y": (1, -1),
                 "NEG_Z": (2, -1)}


def matrix_array(matrix) -> np.ndarray:
    """A mathutils Matrix as a 4×4 float64 array (column vectors, as Blender)."""
    return np.array(matrix, dtype=np.float64)


# --------------------------------------------------------------------------------------------- domain
def domain_bounds(domain_obj):
    """World-axis-aligned bounds (min, max) of the domain's box: its local cube [-1, 1]³ in the world."""
    corners = UNIT_CUBE_CORNERS @ matrix_array(domain_obj.matrix_world).T
    return corners[:, :3].min(axis=0), corners[:, :3].max(axis=0)


def domain_grid(domain_obj) -> GridSpec:
    lo, hi = domain_bounds(domain_obj)
    return GridSpec.from_resolution(lo, hi, domain_obj.fire.domain.resolution)


def emitters_of(scene, domain_obj) -> list:
    """The domain's emitters in the scene, by name (a stable order keeps bakes reproducible)."""
    found = [ob for ob in scene.objects if ob.fire.role == "EMITTER" and ob.fire.emitter.domain == domain_obj]
    return sorted(found, key=lambda ob: ob.name)


def flow_objects_of(scene, domain_obj) -> list:
    found = [ob for ob in scene.objects if ob.fire.role == "FLOW" and ob.fire.flow.domain == domain_obj]
    return sorted(found, key=lambda ob: ob.name)


def flow_primitive(flow_obj) -> FlowPrimitive:
    """The Empty's primitive now: its world position, its local Z axis as the vortex axis."""
    props = flow_obj.fire.flow
    m = matrix_array(flow_obj.matrix_world)
    axis = m[:3, 2]
    if not np.any(axis):  # a zero scale on Z leaves no axis; any axis will do for a non-vortex
        axis = np.array([0.0, 0.0, 1.0])
    return FlowPrimitive(kind=props.kind, position=tuple(m[:3, 3]), power=props.power, radius=props.radius,
                         axis=tuple(axis), core_radius=min(props.core_radius, props.radius),
                         falloff=props.falloff)


def uses_rates(domain_settings) -> bool:
    """False for domains made before emission rates and fire sizes (settings version 0): they bake as they
    were made, with counts per step, no scaling and no puffing."""
    return domain_settings.settings_version >= 1


def fire_settings(domain_settings, time_step: float, primitives) -> FireSettings:
    """The engine's settings from the domain's (animated) properties as they are now."""
    g, f, v = domain_settings.glimmers, domain_settings.field, domain_settings.vortices
    size, puff = domain_settings.size, domain_settings.puffing
    current = uses_rates(domain_settings)
    return FireSettings(
        time_step=time_step,
        seed=domain_settings.seed,
        max_glimmers=domain_settings.max_glimmers,
        glimmers=GlimmerSettings(
            max_length=(g.length_min, g.length_max),
            length_interval=(g.interval_min, g.interval_max),
            attached_fraction=g.attached_fraction,
            speed_multiplier=(g.speed_min, g.speed_max),
            mass=(g.mass_min, g.mass_max),
            base_speed=g.base_speed,
            chain_step=g.chain_step,
            flare_drag_time=g.flare_drag_time,
        ),
        field=FieldSettings(
            buoyancy=f.buoyancy,
            buoyancy_max_speed=f.buoyancy_max_speed,
            wind=tuple(f.wind),
            noise_amplitude=f.noise_amplitude,
            noise_scale=f.noise_scale,
            noise_rate=f.noise_rate,
            noise_octaves=f.noise_octaves,
            primitives=tuple(primitives),
        ),
        size=FireSizeSettings(mode=size.mode, reference_diameter=size.reference_diameter,
                              reference_flame_height=size.reference_flame_height, flame_height=size.flame_height)
        if current else FireSizeSettings(mode="FIXED"),
        puffing=PuffSettings(strength=puff.strength if current else 0.0, frequency=puff.frequency,
                             ring_radius=puff.ring_radius, core_radius=min(puff.core_radius, puff.reach),
                             falloff=puff.falloff, reach=puff.reach, birth_height=puff.birth_height,
                             lifetime=puff.lifetime, jitter=puff.jitter),
        vortices=VortexParticleSettings(
            rate=v.rate,
            per_step=None if current else (v.per_step_min, v.per_step_max),
            strength=v.strength,
            power_multiplier=(v.power_min, v.power_max),
            radius=(v.radius_min, v.radius_max),
            lifetime=(v.lifetime_min, v.lifetime_max),
            core_fraction=v.core_fraction,
            falloff_fraction=v.falloff_fraction,
            wander_rate=v.wander_rate,
            power_variation=v.power_variation,
            max_count=v.max_count,
        ),
    )


def density_settings(domain_settings) -> DensitySettings:
    d = domain_settings.density
    return DensitySettings(
        thickness=d.thickness,
        narrow_width=d.narrow_width,
        sigma=d.sigma,
        sigma_growth=d.sigma_growth,
        amplitude=d.amplitude,
        amplitude_fade=d.amplitude_fade,
        temperature_range=(d.temperature_old, d.temperature_young),
        voxel_filter=d.voxel_filter,
        age_along_chain=d.age_along_chain,
    )


def light_settings(domain_settings) -> LightTableSettings:
    lights = domain_settings.lights
    return LightTableSettings(cells=tuple(lights.cells), jitter=lights.jitter,
                              watts_per_cubic_metre=lights.power, seed=domain_settings.seed)


def lights_per_frame(domain_settings) -> int:
    x, y, z = domain_settings.lights.cells
    return x * y * z


# --------------------------------------------------------------------------------------------- meshes
@dataclass
class MeshArrays:
    vertices: np.ndarray       # (V, 3) float64, world (surface) or local (volume)
    triangles: np.ndarray      # (T, 3) int64
    corner_uvs: np.ndarray | None  # (T, 3, 2) float64, when asked for


def evaluated_mesh(obj, depsgraph, *, world: bool, uv_map: str | None = None) -> MeshArrays:
    """The object's mesh with modifiers as evaluated now, triangulated.

    ``uv_map``: name of the UV map to return per triangle corner ('' = the active one; None = no UVs).
    """
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        n_vertices = len(mesh.vertices)
        co = np.empty(n_vertices * 3, np.float32)
        mesh.vertices.foreach_get("co", co)
        vertices = co.reshape(-1, 3).astype(np.float64)
        if world:
            m = matrix_array(evaluated.matrix_world)
            vertices = vertices @ m[:3, :3].T + m[:3, 3]
        mesh.calc_loop_triangles()
        n_tris = len(mesh.loop_triangles)
        tri = np.empty(n_tris * 3, np.int32)
        mesh.loop_triangles.foreach_get("vertices", tri)
        corner_uvs = None
        if uv_map is not None:
            layer = mesh.uv_layers.get(uv_map) if uv_map else mesh.uv_layers.active
            if layer is not None:
                loops = np.empty(n_tris * 3, np.int32)
                mesh.loop_triangles.foreach_get("loops", loops)
                uv = np.empty(len(mesh.loops) * 2, np.float32)
                layer.data.foreach_get("uv", uv)
                corner_uvs = uv.reshape(-1, 2)[loops].reshape(n_tris, 3, 2).astype(np.float64)
        return MeshArrays(vertices, tri.reshape(-1, 3).astype(np.int64), corner_uvs)
    finally:
        evaluated.to_mesh_clear()


# --------------------------------------------------------------------------------------------- sources
def emitter_emission(obj):
    """How many glimmers the emitter makes now: its rate per m² (m³) and second, or, under a domain made
    before rates, its old (min, max) count per step."""
    e = obj.fire.emitter
    if e.domain is not None and not uses_rates(e.domain.fire.domain):
        return (e.glimmers_min, e.glimmers_max)
    return e.volume_glimmer_rate if e.emission == "VOLUME" else e.glimmer_rate


def emitter_source(obj, depsgraph):
    """The engine's source for an emitter as it is evaluated now, with its maps read (once).

    Returns ``(source, uv_map)``: ``uv_map`` is the UV map to read with the mesh at every step (None: the
    source has no image maps, or is a volume). Raises BakeProblem, in words for the artist.
    """
    e = obj.fire.emitter
    emission = emitter_emission(obj)
    common = dict(propagation_time=e.propagation_time, ignition_time=e.ignition_time,
                  burn_duration=e.burn_duration, name=obj.name,
                  **({"glimmers_per_step": emission} if isinstance(emission, tuple) else {"glimmer_rate": emission}))
    if e.emission == "VOLUME":
        mesh = evaluated_mesh(obj, depsgraph, world=False)
        bake_checks.check_has_faces(obj, len(mesh.triangles))
        lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
        fuel = prop = None
        if e.fuel_texture is not None:
            fuel = texture_volume(e.fuel_texture, lo, hi, VOLUME_MAP_RESOLUTION)
        if e.propagation_mode == "GRADIENT":
            prop = gradient_volume(e.propagation_axis, VOLUME_MAP_RESOLUTION)
        elif e.propagation_mode == "TEXTURE" and e.propagation_texture is not None:
            prop = texture_volume(e.propagation_texture, lo, hi, VOLUME_MAP_RESOLUTION)
        try:
            source = VolumeSource(mesh.vertices, mesh.triangles, fuel_map=fuel, propagation_map=prop,
                                  transform=matrix_array(obj.matrix_world), **common)
        except FireSettingsError as exc:
            if "no inside" in str(exc):
                raise BakeProblem(f"\"{obj.name}\" has no inside to burn: volume emission needs a closed "
                                  f"mesh with some thickness") from None
            raise BakeProblem(f"\"{obj.name}\": {exc}") from None
        return source, None

    maps = {}
    for label, image in (("fuel map", e.fuel_image), ("propagation map", e.propagation_image)):
        if image is not None:
            bake_checks.check_uv_map(obj, obj.data, label, image)
            bake_checks.check_image_readable(obj, label, image)
            maps[label] = image_pixels(image)
    uv_map = e.uv_map if maps else None
    mesh = evaluated_mesh(obj, depsgraph, world=True, uv_map=uv_map)
    bake_checks.check_has_faces(obj, len(mesh.triangles))
    try:
        source = SurfaceSource(mesh.vertices, mesh.triangles, uvs=mesh.corner_uvs,
                               fuel_map=maps.get("fuel map"), propagation_map=maps.get("propagation map"),
                               **common)
    except FireSettingsError as exc:
        raise BakeProblem(f"\"{obj.name}\" cannot burn: {exc}") from None
    return source, uv_map


# --------------------------------------------------------------------------------------------- maps
def image_pixels(image) -> np.ndarray:
    """The image as a (rows, columns, channels) float32 array, row 0 at the bottom (as UV v = 0)."""
    width, height = image.size
    channels = image.channels
    buffer = np.empty(width * height * channels, np.float32)
    image.pixels.foreach_get(buffer)
    return buffer.reshape(height, width, channels)


def local_grid_points(box_min, box_max, resolution: int) -> np.ndarray:
    """Cell centres (n, n, n, 3) of a resolution³ grid over a box, indexed [i, j, k] along x, y, z."""
    axes = [box_min[a] + (np.arange(resolution) + 0.5) / resolution * (box_max[a] - box_min[a]) for a in range(3)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)


def texture_volume(texture, box_min, box_max, resolution: int) -> np.ndarray:
    """A Blender texture sampled at the cell centres of a grid over the local box (its intensity).

    Texture coordinates are the box mapped to [-1, 1]³, as a texture on an object's generated
    coordinates, so the pattern stretches with the object.
    """
    points = local_grid_points(box_min, box_max, resolution).reshape(-1, 3)
    centre = (np.asarray(box_max) + np.asarray(box_min)) / 2
    half = np.maximum((np.asarray(box_max) - np.asarray(box_min)) / 2, 1e-12)
    coords = (points - centre) / half
    values = np.fromiter((texture.evaluate(tuple(p))[3] for p in coords), np.float64, len(coords))
    return values.reshape(resolution, resolution, resolution)


def gradient_volume(axis: str, resolution: int) -> np.ndarray:
    """0 → 1 along one local axis of the box (the paper's Figure 3 propagation map)."""
    index, sign = GRADIENT_AXES[axis]
    ramp = (np.arange(resolution) + 0.5) / resolution
    if sign < 0:
        ramp = ramp[::-1]
    shape = [1, 1, 1]
    shape[index] = resolution
    return np.broadcast_to(ramp.reshape(shape), (resolution,) * 3).copy()
