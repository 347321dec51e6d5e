"""The live preview: a domain's glimmer chains, or its fire as a volume (``volume``), in the viewport while the
artist scrubs or plays, before any bake (Physics tab › Fire › Live Preview).

Each previewing domain has a ``PreviewSimulation`` (the engine, stepped to the frame shown, with a cache of
states) and a Curves object showing its chains, or a Volume object showing its fire at the Preview Resolution
(nothing while the domain shows its bake; an animation render does not step it either: bake for that). Two
handlers drive it, installed only while some domain
previews, both ``@persistent`` (they survive loading a file) and both idle while a bake or a render runs
(the bake sets frames for its own steps; it must see the scene untouched):

* ``frame_change_post``: the frame changed — simulate to it (or restore it) and show it;
* ``depsgraph_update_post``: something changed (a setting edited in the interface, an emitter moved or
  edited, an undo): read the scene at the current frame again; if what the simulation reads differs from
  what the shown frame was simulated with, every cached state is stale and the frame is simulated anew.
  The preview's own edits (its Curves and its Volume) also come back as updates: those are recognised and
  ignored, so showing a frame never triggers another one. Edits to the domain's material need nothing: the
  Volume shares it; a density setting or the Preview Resolution makes the frame's volume again, unsimulated.

Python property assignments do not update the depsgraph: a script that changes settings and wants the
preview to follow without a frame change calls ``refresh(scene)``.

The scene is read with the bake's reader (``scene.reader``), checks included; a problem (say, a minimum above
its maximum) empties the preview and is shown in its panel. See ``simulation`` for what the preview
approximates.
"""

import time

import bpy
import numpy as np
from bpy.app.handlers import persistent

from ..bake import state as bake_state
from ..content import material
from ..content.char import write_bake_char
from ..scene.domains import is_fire_domain
from ..scene.problems import FireProblem
from ..scene.reader import SceneReader, frames_per_second, structure_digest
from ..scene.units import SceneUnits
from ..scene.words import iface
from . import display, volume
from .simulation import PreviewSimulation, flow_seeds

MEGABYTE = 1 << 20
FLOW_LINE_POINTS = 16


class DomainPreview:
    """One domain's preview: its simulation, what its objects show."""

    def __init__(self, structure):
        self.structure = structure
        self.simulation: PreviewSimulation | None = None  # None: the scene could not be read (see problem)
        self.problem: str | None = None
        self.shown = None  # what the objects show: (frame, show_flow, the volume's look), or None (unknown)
        # Seconds spent: reading the scene, the engine, the Curves; the volume's density and smoke (``volume``)
        # and handing them to Blender (writing the file, reloading the Volume: ``handover``).
        self.seconds = {"scene": 0.0, "simulate": 0.0, "display": 0.0, "volume": 0.0, "handover": 0.0}
        self.writer: volume.VolumeWriter | None = None  # the volume's files (while it shows one)


_previews: dict[str, DomainPreview] = {}  # by domain name


# --------------------------------------------------------------------------------------------- queries
def preview_of(domain) -> DomainPreview | None:
    return _previews.get(domain.name)


def previewing_domains(scene) -> list:
    return [ob for ob in scene.objects if is_fire_domain(ob) and ob.fire.domain.preview.enabled]


def any_domain_previews() -> bool:
    return any(previewing_domains(scene) for scene in bpy.data.scenes)


def status(domain):
    """For the panels: (text, is_problem) — what the preview holds, or why it shows nothing — or None."""
    preview = preview_of(domain)
    if preview is None:
        return None
    if preview.problem:
        return preview.problem, True
    if preview.simulation is None:
        return None
    cache = preview.simulation.cache
    settings = domain.fire.domain
    limit = settings.preview.cache_limit
    text = iface(
        "{glimmers} glimmers, {frames} frames cached ({used} of {limit} MB)",
        glimmers=len(preview.simulation.sim.glimmers),
        frames=len(cache),
        used=f"{cache.nbytes / MEGABYTE:.1f}",
        limit=limit,
    )
    if shows_volume(domain):
        if settings.has_bake:
            return iface("The domain shows its bake: free it to see the volume preview"), False
        text += iface(
            "; a preview volume at {resolution} voxels (coarser and smoothed: bake for the real look)",
            resolution=settings.preview.resolution,
        )
    return text, False


def shows_volume(domain) -> bool:
    """Whether the domain's preview is to show the volume (and not the chains)."""
    preview = domain.fire.domain.preview
    return preview.enabled and preview.display == "VOLUME"


def _busy() -> bool:
    """A bake or a render is setting frames: the preview keeps out of the way."""
    return bake_state.is_baking() or bpy.app.is_job_running("RENDER")


# --------------------------------------------------------------------------------------------- scene reading
def _build(reader: SceneReader, depsgraph, preview: DomainPreview):
    """The engine, its sources and obstacles, from the scene as it is now (the bake builds its own at its
    start)."""
    scene, settings = reader.scene, reader.settings
    sources = reader.new_sources(depsgraph)
    if not settings.has_bake:  # a spreading fire's char before any bake (a bake writes its own)
        first = settings.frame_range(scene)[0]
        write_bake_char(reader.emitter_objects, sources, (first - 1) / frames_per_second(scene))
    preview.simulation = PreviewSimulation(
        reader.fire_settings(),
        sources,
        frame_start=settings.frame_range(scene)[0],
        steps_per_frame=settings.steps_per_frame,
        cache_bytes=settings.preview.cache_limit * MEGABYTE,
        vortex_source=reader.new_vortex_source(depsgraph),
        obstacles=reader.new_obstacles(sources, depsgraph),
    )


# --------------------------------------------------------------------------------------------- refreshing
def refresh(scene, depsgraph=None):
    """Bring every previewing domain of ``scene`` to the current frame (no-op where nothing changed)."""
    if depsgraph is None:
        depsgraph = bpy.context.evaluated_depsgraph_get()
    domains = previewing_domains(scene)
    for domain in domains:
        refresh_domain(scene, domain, depsgraph)
    names = {d.name for d in domains}
    for name in [n for n in _previews if n not in names and not _previews_elsewhere(n, scene)]:
        gone = _previews.pop(name)  # renamed, deleted or switched off without its callback (e.g. by an undo)
        if gone.writer is not None:
            gone.writer.remove_all()


def _previews_elsewhere(name, scene) -> bool:
    return any(name in other.objects and other != scene for other in bpy.data.scenes)


def refresh_domain(scene, domain, depsgraph):
    settings = domain.fire.domain
    structure = structure_digest(scene, domain)
    preview = _previews.get(domain.name)
    if preview is None or preview.structure != structure:
        preview = _previews[domain.name] = DomainPreview(structure)
    show_flow = settings.preview.show_flow
    clock = time.perf_counter
    t0 = clock()
    frame = scene.frame_current
    start, end = settings.frame_range(scene)
    try:
        # A reader per refresh: it finds the objects afresh, as an undo may have replaced them.
        reader = SceneReader(scene, bpy.context.view_layer, domain)
        if preview.simulation is None:
            _build(reader, depsgraph, preview)
        if not start <= frame <= end:  # as the bake: no fire outside its frame range
            _set_problem(preview, None)
            if preview.shown != ("outside", show_flow):
                _show(scene, domain, preview, None, None, ("outside", show_flow))
            return
        inputs = reader.read_step(depsgraph)
        volume_look = _volume_look(scene, domain, reader)
        t1 = clock()
        changed = preview.simulation.go_to(frame, inputs)
        t2 = clock()
        preview.seconds["scene"] += t1 - t0
        preview.seconds["simulate"] += t2 - t1
    except FireProblem as exc:
        _set_problem(preview, f"Preview stopped: {exc}")
        preview.simulation = None  # read everything afresh once the artist fixes it
        if preview.shown != ("problem", show_flow):
            _show(scene, domain, preview, None, None, ("problem", show_flow))
        return
    except BaseException:
        _previews.pop(domain.name, None)  # never step on from a half-done state
        raise
    _set_problem(preview, None)
    look = (frame, show_flow, volume_look)
    if changed or preview.shown != look:
        _show(scene, domain, preview, preview.simulation, inputs, look)


def _volume_look(scene, domain, reader):
    """What the volume shown depends on besides the simulation (None: no volume): its grid, the density settings,
    whether the material reads the temperature, whether the domain shows a bake. A change here writes the frame's
    volume again without simulating it anew."""
    settings = domain.fire.domain
    if not shows_volume(domain) or settings.has_bake:
        return None
    mat = material.domain_material(domain)
    return (
        settings.preview.resolution,
        reader.density_settings(),
        tuple(map(tuple, domain.matrix_world)),
        material.reads_temperature(mat),
        SceneUnits.of(scene).metres,
    )


def _set_problem(preview: DomainPreview, problem: str | None):
    if problem is not None and problem != preview.problem:
        print(f"Glimmer Fire: {problem}")  # the panel shows it too; handlers cannot report
    preview.problem = problem


def _show(scene, domain, preview: DomainPreview, simulation, inputs, look):
    """Write what the simulation holds (None: nothing) into the domain's preview objects (the engine's metres
    as scene units)."""
    t0 = time.perf_counter()
    units = SceneUnits.of(scene)
    settings = domain.fire.domain.preview
    volume_look = look[2] if len(look) > 2 else None
    if shows_volume(domain):
        _show_strokes(scene, domain, "CHAINS", None)
        _show_strokes(scene, domain, "SMOKE", None)
        t1 = time.perf_counter()
        _show_volume(scene, domain, preview, simulation if volume_look is not None else None, volume_look)
        t0 += time.perf_counter() - t1  # the volume's time is counted apart
    else:
        _remove_volume(domain, preview)
        chains = settings.object or _adopt(scene, domain, "CHAINS")
        if simulation is None:
            display.write_curves(chains, np.zeros(0, np.int32), np.zeros((0, 3)))
        else:
            frame = simulation.sim.frame()
            display.write_curves(
                chains, frame.lengths, units.points_to_scene(display.chain_points(frame.positions, frame.lengths))
            )
        _show_smoke(scene, domain, simulation, units)
    _show_embers(scene, domain, simulation, units)
    flow = settings.flow_object
    if settings.show_flow:
        flow = flow or _adopt(scene, domain, "FLOW")
        primitives = inputs.settings.field.primitives if inputs is not None else ()
        if simulation is None or not primitives:
            display.write_curves(flow, np.zeros(0, np.int32), np.zeros((0, 3)))
        else:
            lines = simulation.flow_lines(inputs.settings, flow_seeds(primitives), FLOW_LINE_POINTS)
            display.write_curves(
                flow, np.full(len(lines), FLOW_LINE_POINTS), units.points_to_scene(lines.reshape(-1, 3))
            )
    elif flow is not None:
        settings.flow_object = None
        display.remove_object(flow)
    preview.shown = look
    preview.seconds["display"] += time.perf_counter() - t0


def _show_volume(scene, domain, preview: DomainPreview, simulation, volume_look):
    """The frame's fire (and smoke) on the domain's preview Volume; ``simulation`` None: the object goes (a problem,
    outside the frame range, or the domain shows its bake)."""
    settings = domain.fire.domain.preview
    if simulation is None:
        _remove_volume(domain, preview)
        return
    clock = time.perf_counter
    t0 = clock()
    resolution, density, _matrix, temperature, metres = volume_look
    units = SceneUnits.of(scene)
    sim = simulation.sim
    grid = volume.preview_grid(domain, units, resolution)
    fire, smoke = volume.make_volume(sim, grid, density, temperature=temperature)
    t1 = clock()
    if preview.writer is None:
        preview.writer = volume.VolumeWriter(domain.name)
    object_matrix = units.matrix_to_metres(np.array(domain.matrix_world))
    path = volume.write_volume(preview.writer, grid, fire, smoke, object_matrix)
    obj = settings.volume_object
    if obj is None:
        obj = settings.volume_object = volume.new_object(domain, scene)
    volume.show_file(obj, domain, path, sim.scale, metres)
    preview.writer.drop_old()
    preview.seconds["volume"] += t1 - t0
    preview.seconds["handover"] += clock() - t1


def _remove_volume(domain, preview: DomainPreview | None):
    """The domain's preview Volume and its files, if it has them."""
    settings = domain.fire.domain.preview
    obj = settings.volume_object
    if obj is not None:
        settings.volume_object = None  # the pointer is a user: clear it before removing
        volume.remove_object(obj)
    if preview is not None and preview.writer is not None:
        preview.writer.remove_all()
        preview.writer = None


def _drop_folder_when_unused():
    """The temporary folder goes once no domain shows a volume preview."""
    if not any(shows_volume(d) for scene in bpy.data.scenes for d in previewing_domains(scene)):
        volume.remove_folder()


def _show_smoke(scene, domain, simulation, units: SceneUnits):
    """The smoke puffs as strokes, while the fire smokes (the object goes when it stops)."""
    sim = simulation.sim if simulation is not None else None
    if sim is None or not sim.settings.smoke.enabled:
        _show_strokes(scene, domain, "SMOKE", None)
        return
    puffs = sim.smoke_frame()
    _show_strokes(scene, domain, "SMOKE", units.points_to_scene(display.puff_strokes(puffs.positions, puffs.sigmas)))


def _show_embers(scene, domain, simulation, units: SceneUnits):
    """The embers as short streaks along their flight, while there are any to shed or show."""
    sim = simulation.sim if simulation is not None else None
    if sim is None or not (sim.settings.embers.enabled or len(sim.embers) > 0):
        _show_strokes(scene, domain, "EMBERS", None)
        return
    frame = sim.ember_frame()
    _show_strokes(
        scene, domain, "EMBERS", units.points_to_scene(display.ember_strokes(frame.positions, frame.velocities))
    )


def _show_strokes(scene, domain, kind, points):
    """Two-point strokes (``points``: (2·N, 3) in scene units) on the domain's preview object of ``kind``, made
    when first needed; None: the object goes."""
    settings = domain.fire.domain.preview
    obj = getattr(settings, _POINTERS[kind])
    if points is None:
        if obj is not None:
            setattr(settings, _POINTERS[kind], None)
            display.remove_object(obj)
        return
    obj = obj or _adopt(scene, domain, kind)
    display.write_curves(obj, np.full(len(points) // 2, 2), points)


_POINTERS = {"CHAINS": "object", "FLOW": "flow_object", "SMOKE": "smoke_object", "EMBERS": "embers_object"}


def _adopt(scene, domain, kind):
    obj = display.new_object(domain, kind, scene)
    setattr(domain.fire.domain.preview, _POINTERS[kind], obj)
    return obj


# --------------------------------------------------------------------------------------------- toggling
def preview_toggled(domain, context):
    """``preview.enabled`` changed (property update callback)."""
    settings = domain.fire.domain.preview
    if settings.enabled:
        install_handlers()
        if domain.name in context.scene.objects and not _busy():
            refresh_domain(context.scene, domain, context.evaluated_depsgraph_get())
        return
    _remove_volume(domain, _previews.pop(domain.name, None))
    for attribute in _POINTERS.values():
        obj = getattr(settings, attribute)
        if obj is not None:
            setattr(settings, attribute, None)  # the pointer is a user: clear it before removing
            display.remove_object(obj)
    _drop_folder_when_unused()
    if not any_domain_previews():
        remove_handlers()


def display_changed(domain, context):
    """``show_flow``, ``display`` or the Preview Resolution changed: show the frame so now."""
    preview = preview_of(domain)
    if preview is not None and domain.fire.domain.preview.enabled and not _busy():
        preview.shown = None
        if domain.name in context.scene.objects:
            refresh_domain(context.scene, domain, context.evaluated_depsgraph_get())
    _drop_folder_when_unused()


def cache_limit_changed(domain):
    preview = preview_of(domain)
    if preview is not None and preview.simulation is not None:
        preview.simulation.cache.set_max_bytes(domain.fire.domain.preview.cache_limit * MEGABYTE)


# --------------------------------------------------------------------------------------------- handlers
@persistent
def _on_frame_change(scene, depsgraph=None):
    if not _busy():
        refresh(scene, depsgraph)


@persistent
def _on_depsgraph_update(scene, depsgraph):
    if _busy():
        return
    if all(display.is_preview_data(update.id) for update in depsgraph.updates):
        return  # only the preview's own objects changed: showing a frame must not trigger another
    refresh(scene, depsgraph)


@persistent
def _on_undo(scene, *_args):
    # An undo may bring back older preview curves (they are scene data): show the frame again.
    for preview in _previews.values():
        preview.shown = None
    if not _busy():
        refresh(scene)


_HANDLERS = (
    (bpy.app.handlers.frame_change_post, _on_frame_change),
    (bpy.app.handlers.depsgraph_update_post, _on_depsgraph_update),
    (bpy.app.handlers.undo_post, _on_undo),
    (bpy.app.handlers.redo_post, _on_undo),
)


def install_handlers():
    for handlers, function in _HANDLERS:
        if function not in handlers:
            handlers.append(function)


def remove_handlers():
    for handlers, function in _HANDLERS:
        while function in handlers:
            handlers.remove(function)


@persistent
def _on_save_pre(*_args):
    # The .blend keeps no path into this session's temporary folder (the file is opened again without it).
    volume.forget_files(_volume_objects())


@persistent
def _on_save_post(*_args):
    for preview in _previews.values():
        preview.shown = None  # show the frame's volume again
    if any_domain_previews() and not _busy():
        refresh(bpy.context.scene)


def _volume_objects() -> list:
    return [
        ob.fire.domain.preview.volume_object
        for ob in bpy.data.objects
        if is_fire_domain(ob) and ob.fire.domain.preview.volume_object is not None
    ]


@persistent
def _on_load_pre(*_args):
    for preview in _previews.values():
        if preview.writer is not None:
            preview.writer.remove_all()
    _previews.clear()  # their objects belong to the file being closed
    volume.remove_folder()


@persistent
def _on_load_post(*_args):
    # The persistent handlers stay across a load: keep them only if the new file previews.
    if any_domain_previews():
        install_handlers()
        refresh(bpy.context.scene)
    else:
        remove_handlers()


_FILE_HANDLERS = (
    (bpy.app.handlers.load_pre, _on_load_pre),
    (bpy.app.handlers.load_post, _on_load_post),
    (bpy.app.handlers.save_pre, _on_save_pre),
    (bpy.app.handlers.save_post, _on_save_post),
)


def register():
    for handlers, function in _FILE_HANDLERS:
        handlers.append(function)
    if any_domain_previews():  # enabled in a file that already previews
        install_handlers()


def unregister():
    remove_handlers()
    for handlers, function in _FILE_HANDLERS:
        while function in handlers:
            handlers.remove(function)
    for preview in _previews.values():
        if preview.writer is not None:
            preview.writer.remove_all()
    _previews.clear()
    volume.remove_folder()
