"""An emitter object as the engine's fire source: built once with its maps read, then its geometry read at
every step (a surface's evaluated world mesh, a volume's transform). Main thread only."""

from dataclasses import dataclass

from ..core import FireSettingsError, SourceGeometry, SurfaceSource, VolumeSource
from . import checks
from .maps import VOLUME_MAP_RESOLUTION, gradient_volume, image_pixels, texture_volume
from .meshes import evaluated_mesh, matrix_array
from .problems import FireProblem, problem_from


@dataclass
class EmitterReading:
    """How an emitter is read at each step."""

    obj: object
    kind: str                # "SURFACE" or "VOLUME"
    uv_map: str | None       # UV map read with the mesh (None: no image maps, or a volume)


def emitter_reading(obj) -> EmitterReading:
    e = obj.fire.emitter
    if e.emission == "VOLUME":
        return EmitterReading(obj, "VOLUME", None)
    has_maps = e.fuel_image is not None or e.propagation_image is not None
    return EmitterReading(obj, "SURFACE", e.uv_map if has_maps else None)


def emitter_source(obj, depsgraph):
    """The engine's source for an emitter as it is evaluated now, with its maps read. Raises FireProblem."""
    e = obj.fire.emitter
    common = dict(propagation_time=e.propagation_time, ignition_time=e.ignition_time,
                  burn_duration=e.burn_duration, glimmers_per_step=(e.glimmers_min, e.glimmers_max),
                  name=obj.name)
    subject = f"\"{obj.name}\""
    if e.emission == "VOLUME":
        mesh = evaluated_mesh(obj, depsgraph, world=False)
        checks.check_has_faces(obj, len(mesh.triangles))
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
            raise problem_from(exc, subject) from None
        return source

    maps = {}
    for label, image in (("fuel map", e.fuel_image), ("propagation map", e.propagation_image)):
        if image is not None:
            checks.check_uv_map(obj, obj.data, label, image)
            checks.check_image_readable(obj, label, image)
            maps[label] = image_pixels(image)
    uv_map = e.uv_map if maps else None
    mesh = evaluated_mesh(obj, depsgraph, world=True, uv_map=uv_map)
    checks.check_has_faces(obj, len(mesh.triangles))
    try:
        source = SurfaceSource(mesh.vertices, mesh.triangles, uvs=mesh.corner_uvs,
                               fuel_map=maps.get("fuel map"), propagation_map=maps.get("propagation map"),
                               **common)
    except FireSettingsError as exc:
        raise problem_from(exc, subject) from None
    return source


def emitter_geometry(emitter: EmitterReading, depsgraph) -> SourceGeometry:
    """Where the emitter is now: its evaluated world mesh (surface) or its world transform (volume)."""
    obj = emitter.obj
    if emitter.kind == "VOLUME":
        return SourceGeometry(transform=matrix_array(obj.evaluated_get(depsgraph).matrix_world))
    mesh = evaluated_mesh(obj, depsgraph, world=True, uv_map=emitter.uv_map)
    if len(mesh.triangles) == 0:
        raise FireProblem(f"\"{obj.name}\" has no faces left to burn")
    return SourceGeometry(mesh.vertices, mesh.triangles, mesh.corner_uvs)
