"""An emitter object as the engine's fire source: built once, then read at every step — its geometry (a
surface's evaluated world mesh, a volume's local mesh and transform), when and how strongly it burns (animated
ignition, propagation, burn duration and fuel strength), and the frame its image-sequence maps show.
Main thread only."""

from dataclasses import dataclass, field

import numpy as np

from ..core import FireSettingsError, SourceGeometry, SurfaceSource, VolumeSource
from ..core.jets import set_jet
from . import checks
from .engine_settings import emitter_emission
from .jets import emitter_jet
from .maps import image_pixels, sequence_file, sequence_numbered, sequence_pixels, volume_map_values
from .meshes import evaluated_mesh, matrix_array
from .point_sources import POINT_EMISSIONS, point_geometry, point_source
from .problems import FireProblem, problem_from
from .units import METRES, SceneUnits
from .vertex_maps import vertex_map_values, wanted_maps

MAP_LABELS = ("fuel map", "propagation map")


class MapReader:
    """A surface emitter's fuel and propagation images: read once, or (an image sequence) again whenever the
    frame shows another image of it."""

    def __init__(self, obj):
        e = obj.fire.emitter
        self.obj = obj
        self.images = (e.fuel_image, e.propagation_image)
        self.frame_start, self.cyclic = e.map_frame_start, e.map_cyclic
        self.files = [
            sequence_numbered(image) if image is not None and image.source == "SEQUENCE" else None
            for image in self.images
        ]
        self.shown = [None, None]  # the sequence file each map shows
        self.pixels = [None, None]

    @property
    def has_maps(self) -> bool:
        return any(image is not None for image in self.images)

    def check(self):
        for label, image in zip(MAP_LABELS, self.images):
            if image is not None:
                checks.check_uv_map(self.obj, self.obj.data, label, image)
                checks.check_image_readable(self.obj, label, image)

    def read(self, frame: int) -> bool:
        """The maps as they show at ``frame`` (``pixels``); True when one changed since the last read."""
        changed = False
        for index, (image, files) in enumerate(zip(self.images, self.files)):
            if image is None:
                continue
            shown = "" if files is None else sequence_file(files, frame, self.frame_start, self.cyclic)
            if shown == self.shown[index]:
                continue
            self.pixels[index] = image_pixels(image) if files is None else sequence_pixels(image, shown)
            self.shown[index] = shown
            changed = True
        return changed


@dataclass
class EmitterReading:
    """How an emitter is read at each step."""

    obj: object
    kind: str  # "SURFACE" or "VOLUME"
    uv_map: str | None  # UV map read with the mesh (None: no image maps, or a volume)
    maps: MapReader | None = None  # a surface's image maps
    sequences: bool = field(default=False)  # a map is an image sequence: read it at every step
    vertex_maps: tuple = ()  # the fuel and propagation read from the mesh (scene.vertex_maps.wanted_maps)
    vertex_values: dict = field(default_factory=dict)  # what vertex_map_values keeps between steps


def emitter_reading(obj) -> EmitterReading:
    e = obj.fire.emitter
    vertex_maps = wanted_maps(obj)
    if e.emission in POINT_EMISSIONS:
        return EmitterReading(obj, e.emission, None)
    if e.emission == "VOLUME":
        return EmitterReading(obj, "VOLUME", None)
    maps = MapReader(obj)
    if not maps.has_maps:
        return EmitterReading(obj, "SURFACE", None, vertex_maps=vertex_maps)
    sequences = any(f is not None for f in maps.files)
    return EmitterReading(obj, "SURFACE", e.uv_map, maps, sequences, vertex_maps=vertex_maps)


def emitter_source(reading: EmitterReading, depsgraph, frame: int, units: SceneUnits = METRES):
    """The engine's source for an emitter as it is evaluated now (its maps as they show at ``frame``), in
    metres. Raises FireProblem."""
    obj = reading.obj
    e = obj.fire.emitter
    common = dict(
        propagation_time=e.propagation_time,
        ignition_time=e.ignition_time,
        burn_duration=e.burn_duration,
        name=obj.name,
        glimmer_rate=emitter_emission(obj),
    )
    subject = f'"{obj.name}"'
    if reading.kind in POINT_EMISSIONS:
        source = point_source(obj, depsgraph, units, common)
    elif reading.kind == "VOLUME":
        mesh = evaluated_mesh(obj, depsgraph, world=False)
        checks.check_has_faces(obj, len(mesh.triangles))
        lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
        fuel = volume_map_values(e, "FUEL", lo, hi)
        prop = volume_map_values(e, "PROPAGATION", lo, hi)
        try:
            source = VolumeSource(
                mesh.vertices,
                mesh.triangles,
                fuel_map=fuel,
                propagation_map=prop,
                transform=units.matrix_to_metres(matrix_array(obj.matrix_world)),
                **common,
            )
        except FireSettingsError as exc:
            raise problem_from(exc, subject) from None
    else:
        fuel = prop = None
        if reading.maps is not None:
            reading.maps.check()
            reading.maps.read(frame)
            fuel, prop = reading.maps.pixels
        mesh = evaluated_mesh(obj, depsgraph, world=True, uv_map=reading.uv_map)
        checks.check_has_faces(obj, len(mesh.triangles))
        try:
            source = SurfaceSource(
                units.points_to_metres(mesh.vertices),
                mesh.triangles,
                uvs=mesh.corner_uvs,
                fuel_map=fuel,
                propagation_map=prop,
                **common,
            )
            if reading.vertex_maps:
                source.set_vertex_maps(*vertex_map_values(obj, depsgraph, reading.vertex_maps, reading.vertex_values))
        except FireSettingsError as exc:
            raise problem_from(exc, subject) from None
    source.fire_size_scales_rate = False  # the emitter's rate is this fire's (its property says so)
    try:
        source.set_ignition(fuel_strength=e.fuel_strength)
        set_jet(source, emitter_jet(obj, units))
    except FireSettingsError as exc:
        raise problem_from(exc, subject) from None
    return source


def emitter_geometry(emitter: EmitterReading, depsgraph, units: SceneUnits = METRES) -> SourceGeometry:
    """Where the emitter is now, in metres: its evaluated world mesh (surface), or its evaluated local mesh and
    world transform (volume: it may deform as well as move)."""
    obj = emitter.obj
    if emitter.kind in POINT_EMISSIONS:
        return point_geometry(obj, depsgraph, units)
    evaluated = obj.evaluated_get(depsgraph)
    if emitter.kind == "VOLUME":
        mesh = evaluated_mesh(obj, depsgraph, world=False)
        if len(mesh.triangles) == 0:
            raise FireProblem(f'"{obj.name}" has no faces left to burn')
        return SourceGeometry(
            mesh.vertices, mesh.triangles, transform=units.matrix_to_metres(matrix_array(evaluated.matrix_world))
        )
    mesh = evaluated_mesh(obj, depsgraph, world=True, uv_map=emitter.uv_map)
    if len(mesh.triangles) == 0:
        raise FireProblem(f'"{obj.name}" has no faces left to burn')
    return SourceGeometry(units.points_to_metres(mesh.vertices), mesh.triangles, mesh.corner_uvs)


def emitter_ignition(obj) -> tuple:
    """When and how strongly the emitter burns now: (propagation time, ignition time, burn duration, fuel
    strength), as ``set_ignition`` takes them."""
    e = obj.fire.emitter
    return e.propagation_time, e.ignition_time, e.burn_duration, e.fuel_strength


def merged_surface(objects, depsgraph, units: SceneUnits = METRES):
    """The evaluated world meshes of ``objects`` as one (vertices in metres, triangles), or None when none has
    faces."""
    vertices, triangles, offset = [], [], 0
    for obj in objects:
        mesh = evaluated_mesh(obj, depsgraph, world=True)
        if len(mesh.triangles):
            vertices.append(units.points_to_metres(mesh.vertices))
            triangles.append(mesh.triangles + offset)
            offset += len(mesh.vertices)
    if not vertices:
        return None
    return np.concatenate(vertices), np.concatenate(triangles)
