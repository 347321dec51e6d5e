"""The one reader of a domain's fire from the scene, for the bake and the live preview alike.

    reader = SceneReader(scene, view_layer, domain)   # finds and checks the emitters, flow primitives,
                                                      # obstacles and force fields
    sources = reader.new_sources()                    # the engine's sources, as the scene is evaluated now
    obstacles = reader.new_obstacles(sources)         # the engine's obstacles, sized for that fire
    inputs = reader.read_step()                       # this (sub)frame's settings (force fields included),
                                                      # counts and geometry (obstacles' too)

Everything is handed to the engine in metres (``units``: the scene's unit scale), and is read as the scene
is at its current (sub)frame: the bake sets each step's time first, the
preview reads the frame it shows. Animated values are checked at every read: a keyframe may push one out
of range part-way. Every problem is a ``FireProblem`` in the artist's words.
"""

from ..core import (
    FireSettingsError,
    ScaledSettingsError,
    SourceGeometry,
    SurfaceSource,
    footprint,
    scale_factor,
    scaled_settings,
    under_gravity,
)
from . import checks, engine_settings
from .digest import Digest
from .domains import domain_grid, emitters_of, flow_objects_of
from .force_fields import field_objects, force_field
from .ignition_times import ignition_lit_time
from .inputs import StepInput
from .jets import emitter_jet
from .meshes import matrix_array
from .obstacles import (
    new_obstacle,
    obstacle_geometry,
    obstacle_mesh,
    obstacle_objects,
    obstacle_reading,
    obstacle_settings,
)
from .obstacles import structure_key as obstacle_key
from .point_sources import check_points_emitter
from .problems import FireProblem, problem_from
from .sources import emitter_geometry, emitter_ignition, emitter_reading, emitter_source, merged_surface
from .spread import apply_spread, ignition_objects
from .units import SceneUnits, metres_per_unit
from .vertex_maps import vertex_map_values


def frames_per_second(scene) -> float:
    return scene.render.fps / scene.render.fps_base


def step_seconds(scene, steps_per_frame: int) -> float:
    """The simulation's time step: a frame's time over its steps."""
    return 1.0 / (frames_per_second(scene) * steps_per_frame)


def structure_digest(scene, domain) -> bytes:
    """A digest of what a reader builds the engine from (read once): when it changes, a preview starts over.
    Everything an artist animates is read per step instead. Cheap, and never raises."""
    settings = domain.fire.domain
    digest = Digest().add(
        "timing", (settings.frame_range(scene)[0], settings.steps_per_frame, frames_per_second(scene), settings.seed)
    )
    digest.add("units", metres_per_unit(scene))
    for ob in emitters_of(scene, domain):
        e = ob.fire.emitter
        maps = tuple(
            getattr(m, "name", "") for m in (e.fuel_image, e.propagation_image, e.fuel_texture, e.propagation_texture)
        )
        digest.add(
            "emitter",
            (
                ob.name,
                ob.type,
                e.emission,
                maps,
                e.uv_map,
                e.propagation_mode,
                e.propagation_axis,
                e.map_frame_start,
                e.map_cyclic,
                tuple(
                    getattr(e.vertex_maps, n)
                    for n in ("fuel_from", "fuel_name", "propagation_from", "propagation_name")
                ),
            ),
        )
    source = {
        "OBJECT": getattr(settings.vortex_source_object, "name", ""),
        "COLLECTION": getattr(settings.vortex_source_collection, "name", ""),
    }
    digest.add("vortex source", (settings.vortex_born_from, source.get(settings.vortex_born_from, "")))
    for ob in obstacle_objects(scene, domain):
        digest.add("obstacle", obstacle_key(ob))
    for ob in ignition_objects(scene, domain):  # the flame front is computed when the sources are built
        i = ob.fire.ignition
        try:  # when it lights over the bake's range, not Lit At now: scrubbing a keyframed one keeps the preview
            lit = ignition_lit_time(ob, scene, settings, step_seconds(scene, settings.steps_per_frame))
        except FireProblem as exc:
            lit = str(exc)
        digest.add("ignition", (ob.name, tuple(ob.matrix_world.translation), lit, i.radius))
    for ob in emitters_of(scene, domain):
        s = ob.fire.emitter.spread
        digest.add("spread", (s.use_spread, s.speed, s.upward_factor, s.burn_time, s.jump_distance))
        digest.add("spread growth", (s.max_speedup, s.growth_length))
    return digest.digest()


class SceneReader:
    def __init__(self, scene, view_layer, domain):
        """Find the domain's emitters and flow primitives and check them. Raises FireProblem."""
        self.scene = scene
        self.view_layer = view_layer
        self.domain = domain
        self.domain_name = domain.name
        self.settings = domain.fire.domain
        self.units = SceneUnits.of(scene)  # everything handed to the engine is in metres
        self.time_step = step_seconds(scene, self.settings.steps_per_frame)
        self.obstacle_memory: list = []
        """(name, faces, bytes) of each obstacle the last ``new_obstacles`` built: its field's peak memory."""
        checks.check_setting_ranges(self.settings)
        emitter_objects = emitters_of(scene, domain)
        if not emitter_objects:
            raise FireProblem(
                f'The domain "{domain.name}" has no emitters: select meshes and use Quick Fire, or '
                f"set a mesh's Fire Type to Emitter with this domain"
            )
        for obj in emitter_objects:
            check_points_emitter(obj, self.settings.frame_range(scene))
            checks.check_emitter_type(obj)
        self.emitter_objects = emitter_objects
        self.emitters = [emitter_reading(obj) for obj in emitter_objects]
        self.flow_objects = flow_objects_of(scene, domain)
        for obj in self.flow_objects:
            checks.check_flow_primitive(obj, self.units.metres)
        self.vortex_objects = self._vortex_objects()
        self.obstacles = [obstacle_reading(obj) for obj in obstacle_objects(scene, domain)]
        self.field_objects = field_objects(scene, domain)

    def _vortex_objects(self):
        """The meshes vortex particles are born on instead of the emitters, or None (the emitters)."""
        settings = self.settings
        if settings.vortex_born_from == "EMITTERS":
            return None
        if settings.vortex_born_from == "OBJECT":
            if settings.vortex_source_object is None:
                raise FireProblem(
                    f'The domain "{self.domain_name}" has its vortices born on an object, but none is '
                    f"chosen: pick the Vortex Source in the Vortex Particles panel"
                )
            objects = [settings.vortex_source_object]
        else:
            if settings.vortex_source_collection is None:
                raise FireProblem(
                    f'The domain "{self.domain_name}" has its vortices born on a collection, but '
                    f"none is chosen: pick the Vortex Collection in the Vortex Particles panel"
                )
            objects = [ob for ob in settings.vortex_source_collection.all_objects if ob.type == "MESH"]
        for obj in objects:
            checks.check_emitter_type(obj)
        return objects

    def new_sources(self, depsgraph=None) -> list:
        """The engine's sources, with their maps read, from the scene as it is evaluated now (in ``depsgraph``,
        default: the view layer's), one per emitter in the reader's order."""
        depsgraph = depsgraph or self.view_layer.depsgraph
        frame = self.scene.frame_current
        sources = [emitter_source(reading, depsgraph, frame, self.units) for reading in self.emitters]
        apply_spread(self, sources, depsgraph)  # the flame front of emitters that spread fire by themselves
        return sources

    def new_obstacles(self, sources, depsgraph=None) -> list:
        """The engine's obstacles, one per obstacle object in the reader's order, as the scene is evaluated now,
        sized for the fire ``sources`` make (its settings at its size, the domain's voxels: scene.obstacles)."""
        if not self.obstacles:
            return []
        depsgraph = depsgraph or self.view_layer.depsgraph
        settings = self.fire_settings()
        fire = footprint(sources, settings.field.up) if sources else None
        scale = scale_factor(settings.size, fire) if fire is not None else 1.0
        walls = fire.walls if fire is not None else 0.0
        scaled, density = self.scaled_settings(settings, scale, walls), self.density_settings()
        voxel_size = domain_grid(self.domain, self.units).voxel_size
        meshes = [
            obstacle_mesh(
                r, depsgraph, obstacle_settings(r.obj, scaled, density, voxel_size, scale, self.units), self.units
            )
            for r in self.obstacles
        ]
        # Checked before any field is built: a mesh of millions of faces would take the memory first.
        self.obstacle_memory = [(mesh.name, len(mesh.triangles), mesh.memory_bytes()) for mesh in meshes]
        checks.check_obstacle_memory(self.obstacle_memory)
        return [new_obstacle(mesh) for mesh in meshes]

    def scaled_settings(self, settings, scale: float, walls: float = 0.0):
        """``settings`` at the fire's size (``core.scaled_settings``, ``walls`` the emitters' sideways faces, m²);
        one leaving its range there is named."""
        try:
            return scaled_settings(under_gravity(settings), scale, walls)  # as the simulation does
        except ScaledSettingsError as exc:
            raise checks.scaled_setting_problem(exc, self.settings) from None

    def new_vortex_source(self, depsgraph=None):
        """The surface vortex particles are born on, when it is not the emitters' (else None)."""
        if self.vortex_objects is None:
            return None
        surface = self._vortex_surface(depsgraph or self.view_layer.depsgraph)
        try:
            return SurfaceSource(*surface, glimmers_per_step=0, name="vortex source")
        except FireSettingsError as exc:
            raise problem_from(exc, "The vortex source") from None

    def _vortex_surface(self, depsgraph):
        surface = merged_surface(self.vortex_objects, depsgraph, self.units)
        if surface is None:
            names = ", ".join(f'"{ob.name}"' for ob in self.vortex_objects) or "nothing"
            raise FireProblem(f'The vortex source of "{self.domain_name}" ({names}) has no faces to be born on')
        return surface

    # ------------------------------------------------------------------ at the current (sub)frame
    def fire_settings(self):
        """The engine's settings now (with the flow primitives and force fields where they are now)."""
        fields = [force_field(ob, self.units) for ob in self.field_objects]
        try:
            primitives = [engine_settings.flow_primitive(ob, self.units) for ob in self.flow_objects]
            return engine_settings.fire_settings(
                self.settings,
                self.time_step,
                primitives,
                self.units,
                force_fields=fields,
                gravity=engine_settings.scene_gravity(self.scene),
            )
        except FireSettingsError as exc:
            raise problem_from(exc, "The fire settings") from None

    def density_settings(self):
        try:
            return engine_settings.density_settings(self.settings, self.units)
        except FireSettingsError as exc:
            raise problem_from(exc, "The density settings") from None

    def light_settings(self):
        try:
            return engine_settings.light_settings(self.settings)
        except FireSettingsError as exc:
            raise problem_from(exc, "The light settings") from None

    def read_step(self, depsgraph=None) -> StepInput:
        """The step's inputs as the scene is now: settings, each source's glimmer rate, ignition, geometry, and
        its maps when they show another image (as evaluated in ``depsgraph``, default: the view layer's)."""
        checks.check_setting_ranges(self.settings)
        for obj in self.flow_objects:
            checks.check_flow_primitive(obj, self.units.metres)
        depsgraph = depsgraph or self.view_layer.depsgraph
        frame = self.scene.frame_current
        maps = [tuple(r.maps.pixels) if r.sequences and r.maps.read(frame) else None for r in self.emitters]
        vortex_geometry = None
        if self.vortex_objects is not None:
            vortex_geometry = SourceGeometry(*self._vortex_surface(depsgraph))
        return StepInput(
            settings=self.fire_settings(),
            emissions=[engine_settings.emitter_emission(r.obj) for r in self.emitters],
            geometry=[emitter_geometry(r, depsgraph, self.units) for r in self.emitters],
            ignition=[emitter_ignition(r.obj) for r in self.emitters],
            maps=maps,
            vortex_geometry=vortex_geometry,
            obstacles=[obstacle_geometry(r, depsgraph, self.units) for r in self.obstacles],
            vertex_maps=[vertex_map_values(r.obj, depsgraph, r.vertex_maps, r.vertex_values) for r in self.emitters],
            jets=[emitter_jet(r.obj, self.units) for r in self.emitters],
        )

    def read_frame(self, inputs: StepInput, frame: int):
        """Complete a step that ends a frame to write: the frame's number, its density and light settings, and
        the domain's box where it is now (a domain may move during a bake)."""
        inputs.frame = frame
        inputs.density = self.density_settings()
        inputs.lights = self.light_settings()
        inputs.grid = domain_grid(self.domain, self.units)
        inputs.domain_matrix = self.units.matrix_to_metres(matrix_array(self.domain.matrix_world))

    def check_alive(self):
        """Raise ReferenceError if an object the reader reads was deleted (or replaced by an undo). Only the
        objects' own references say so reliably, so they are touched first, and the domain's settings are
        fetched from the domain again."""
        for obj in (
            self.domain,
            *self.emitter_objects,
            *self.flow_objects,
            *(self.vortex_objects or ()),
            *(r.obj for r in self.obstacles),
            *self.field_objects,
        ):
            obj.name  # noqa: B018 - raises ReferenceError for a removed object
        self.settings = self.domain.fire.domain

    def live_emitters(self) -> list:
        """The emitter objects that still exist."""
        alive = []
        for obj in self.emitter_objects:
            try:
                obj.name  # noqa: B018 - raises ReferenceError for a removed object
                alive.append(obj)
            except ReferenceError:
                pass
        return alive
