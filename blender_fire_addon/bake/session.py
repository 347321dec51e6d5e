"""One bake of one domain, driven from Blender's main thread.

``BakeSession.start`` checks the scene (nothing is written when a check fails), makes a new bake folder and
starts a ``BakeJob`` worker. ``gather`` then sets the scene to each simulation step's time, in order, reads
the step's inputs with the scene reader (``scene.reader``) and hands them to the worker, keeping a few steps
ahead of it. ``finish`` points the domain's Volume at the finished frames, keyframes the lights, and restores
the frame the artist was on. The modal operator calls ``gather`` on a timer with the engine in a worker
thread; a headless bake calls ``run`` with the engine inline (``threaded=False``: same code, without the
hand-over between threads).

Timing: frame ``f`` shows the fire after all steps up to scene time ``f``. With ``n`` steps per frame and the
bake starting at frame ``s``, step ``k`` (1, 2, …) is taken at frame ``s − 1 + k / n``, and the simulation
starts (time 0) at frame ``s − 1``.

Part of a bake (``frames``, e.g. a farm's chunk 41–80): the simulation still starts at the domain's first
frame, so every frame comes out as the full bake's. The steps before the part are replayed without writing
anything, or skipped when the part's folder holds the saved state of the frame before it (``output``
folders, shared by the parts of one bake; ``folder.claim_output_folder``).

Resume (``resume=True``): the same path for the domain's own shown bake, cancelled before its last frame —
it continues after the newest frame that kept its state, into the same folder, if the bake's fingerprint
still matches the scene.

While a modal bake runs, ``show_progress`` lets the Volume play the frames finished so far and moves the
scene to the newest, as Mantaflow's bake does; the lights are keyframed when it finishes.
"""

import math
import os
import time
from dataclasses import dataclass

import bpy
import numpy as np
from bpy.app.handlers import persistent

from ..content.char import write_bake_char
from ..core import Simulation, density_compiled, footprint, memory, scale_factor
from ..core.lights import light_bounds
from ..core.metrics import SIDES
from ..scene import checks, paths
from ..scene.bake_digest import bake_digest
from ..scene.domains import (
    domain_grid,
    emitters_of,
    frames_outside,
    is_fire_domain,
    moving_paths,
    path_points,
    still_boxes,
)
from ..scene.meshes import matrix_array
from ..scene.point_sources import unbaked_particle_emitters
from ..scene.problems import FireProblem, stopped_by
from ..scene.reader import SceneReader
from ..scene.words import iface, report
from . import baked_size, display, interrupt, ownership, pipeline, retention, vdb_io
from . import folder as bake_folder
from . import identity as bake_identity
from . import state as bake_state
from .fingerprint import bake_fingerprint
from .job import BakeJob, fire_tiles, frame_grids
from .shown import cache_options, resume_point

CUT_OFF_SHARE = 0.1
"""A side of the box that flames reach in more than this share of a bake's frames is named in a warning: a tongue
brushing it now and then loses little."""


def cut_off_warning(outputs) -> str | None:
    """The warning for the box's sides the flames of ``outputs`` (FrameOutputs) reach in more than CUT_OFF_SHARE
    of them, or None: a clause, as it follows "Fire baked: frames …;" in the report. The bottom is left out: the
    fire stands on its fuel there."""
    reached = {side: [out.frame for out in outputs if side in out.sides] for side in SIDES if side != "-Z"}
    cut = [(side, frames) for side, frames in reached.items() if len(frames) > CUT_OFF_SHARE * len(outputs)]
    if not cut:
        return None
    where = "; ".join(
        report(
            "{side} in {count} of {frames} frames, from frame {first}",
            side=side,
            count=len(frames),
            frames=len(outputs),
            first=frames[0],
        )
        for side, frames in cut
    )
    return report(
        "the flames reach the side of the fire's box ({where}): they are cut off there, make the domain larger",
        where=where,
    )


def glimmer_cap_warning(capped_frames, frames: int) -> str | None:
    """The warning for a bake whose glimmers met Max Glimmers in ``capped_frames`` (frame numbers) of its
    ``frames``, or None: a clause, as it follows "Fire baked: frames …;" in the report. Births past the cap are
    skipped, so the fire is thinner there than its emitters' rates ask."""
    if not capped_frames:
        return None
    return report(
        "the glimmers met Max Glimmers in {count} of {frames} frames, from frame {first}: the fire is thinner than "
        "its emitters' rates ask (lower a rate, press Rate for This Size on a scaled emitter, or raise Max Glimmers)",
        count=len(capped_frames),
        frames=frames,
        first=capped_frames[0],
    )


@dataclass
class BakeOutcome:
    frames: tuple  # (first, last) finished frames, or None
    cancelled: bool
    problem: str | None  # why the bake stopped early, for the artist
    folder: str
    warnings: tuple = ()  # what went wrong around a bake that finished (an old bake not removed, …)

    @property
    def complete(self) -> bool:
        return not self.cancelled and self.problem is None


class BakeSession:
    # A threaded bake reads the scene in bursts: when the worker has at most LOW_WATER steps left, the next
    # steps up to HIGH_WATER are gathered at once. Handing steps over one at a time while the worker computed
    # made it 10-15 % slower (every hand-over takes the GIL and the cache from it); bursts need a few a second.
    LOW_WATER = 4
    HIGH_WATER = 32

    @classmethod
    def start(
        cls,
        context,
        domain_obj,
        *,
        threaded: bool = True,
        frames=None,
        output: str | None = None,
        on_frame=None,
        on_replay=None,
        keep_older_bakes: bool = False,
        resume: bool = False,
    ) -> "BakeSession":
        """Check the scene, make the bake's folder and start its worker; the bake runs when this returns.
        Raises FireProblem, having written nothing, when the bake cannot start.

        ``threaded``: the engine runs in a worker thread (the interface stays responsive); without it, each
        step runs on this thread as soon as it is read (headless bakes: less overhead). ``frames``: (first,
        last) frames to write, a part of the bake or beyond its end (default: the domain's frame range).
        ``output``: an absolute folder to write into, shared by the parts of one bake (default: a new
        ``bake_NNNN`` folder in the domain's cache folder). ``on_frame(FrameOutput)`` is called as each frame
        is written (from the worker thread when threaded, from a writer thread for a small bake: no bpy in it).
        ``on_replay(replayed, to_replay)`` is called on this thread as each frame before a part is handed to the
        engine, to be simulated without being written (done at once when not threaded). ``keep_older_bakes``: leave the
        domain's earlier bake folders (a command-line bake whose .blend may not be saved still needs them).
        ``resume``: continue the domain's shown bake, cancelled before its end, from its newest saved state
        (``frames`` and ``output`` are then found from it; see ``shown.resume_point``)."""
        if resume:
            output, frames = resume_point(context.scene, domain_obj)
        session = cls(
            context,
            domain_obj,
            threaded=threaded,
            frames=frames,
            output=output,
            on_frame=on_frame,
            keep_older_bakes=keep_older_bakes or resume,
        )
        session.resuming = resume
        session.on_replay = on_replay
        # Running from its first frame change on: frame-change handlers (the live preview) keep out of a bake.
        bake_state.begin(session)
        try:
            session._open()
        except BaseException:
            session._restore_frame()
            bake_state.end(session)
            raise
        return session

    def __init__(self, context, domain_obj, *, threaded, frames, output, on_frame, keep_older_bakes):
        self.scene = context.scene
        self.view_layer = context.view_layer
        self.domain = domain_obj
        self.domain_name = domain_obj.name
        self.settings = domain_obj.fire.domain
        self.original_frame = (self.scene.frame_current, self.scene.frame_subframe)
        # frame_start: where the simulation starts; write_start … frame_end: the frames written.
        self.frame_start, self.frame_end = self.settings.frame_range(self.scene)
        self.write_start = self.frame_start
        if frames is not None:
            self.write_start, self.frame_end = frames
        self.steps_per_frame = self.settings.steps_per_frame
        self.total_steps = (self.frame_end - self.frame_start + 1) * self.steps_per_frame
        self.output = output
        self.on_frame = on_frame
        self.on_replay = None  # see start
        self.keep_older_bakes = keep_older_bakes or output is not None
        self.threaded = threaded
        self.resumed_from: int | None = None  # the frame whose saved state the bake started from
        self.leaving_box: dict = {}  # {emitter name: first frame its centre is outside the domain's box}
        self.unbaked_particles: list = []  # particle emitters whose particle cache is not baked
        self.no_char: list = []  # spreading emitters whose char could not be written (a modifier changes them)
        self._char_sources: list = []  # the simulation's sources, whose burns the char shows
        self.outside_box: list = []  # the still emitters whose centre is outside the domain's box
        self.replay_reason: str | None = None  # why a saved state before the part could not be used
        self.numbering_restarted = False  # the bake counter was at its largest: this folder has a low number again
        self.next_step = 1
        self.problem: str | None = None
        self.started = time.perf_counter()
        self.gather_seconds = 0.0  # reading the scene: the Blender layer's share of a bake
        self.finish_seconds = 0.0
        self.reader = None
        self.fire_scale = 1.0  # k of the fire's size at the bake's start (its glimmers' thickness, its light box)
        self.job = None
        self.folder = ""
        self.resuming = False
        self.digest = ""  # what the bake read (scene.bake_digest), kept on the domain with its frames
        self._shown_frames = 0  # frames the Volume plays while the bake runs (show_progress)

    # ------------------------------------------------------------------ set-up
    def _open(self):
        checks.check_frame_range(self.frame_start, self.frame_end)
        checks.check_part_of_range(self.frame_start, self.write_start, self.frame_end)
        self._set_time(0)  # animated values are checked as they are where the simulation starts
        self.reader = SceneReader(self.scene, self.view_layer, self.domain)
        root = None
        if self.output is None:
            root = paths.resolve_cache_directory(self.domain)
            bake_folder.check_writable(root)
        self.cache = cache_options(self.scene, self.domain)
        self.grid = domain_grid(self.domain, self.reader.units)
        checks.check_light_count(self.reader.light_settings().cells, self.frame_end - self.write_start + 1)
        if not self.keep_older_bakes:  # a bake that changes the file (the command's files may stay unsaved)
            bake_identity.ensure(self.domain)
            if not self.settings.cache_directory:  # the default follows the name: fixed now, a rename keeps it
                self.settings.cache_directory = paths.cache_directory_setting(self.domain)
        identity = self.settings.bake_identity or None
        # Here, on the main thread: loading may call into bpy, which the worker thread must never do.
        vdb_io.load_openvdb()

        # The light table's box covers where the emitters are as the bake starts and, for those that move, where
        # they go over the domain's whole frame range (the same box for every part of a bake), for a fire of their
        # size (FireSizeSettings): a torch carried across the set keeps lights near it.
        moving = moving_paths(
            self.scene, self.view_layer, emitters_of(self.scene, self.domain), *self.settings.frame_range(self.scene)
        )
        # An emitter carried out of the box burns there unseen: the operator and the command say so.
        self.leaving_box = frames_outside(self.domain, moving)
        # A still emitter outside it bakes no fire at all (often an emitter moved after its Quick Fire).
        self.outside_box = sorted(
            frames_outside(self.domain, still_boxes(self.view_layer, emitters_of(self.scene, self.domain)))
        )
        self.unbaked_particles = unbaked_particle_emitters(emitters_of(self.scene, self.domain))
        swept = self.reader.units.points_to_metres(path_points(moving))
        simulation = self._new_simulation()
        fire = footprint(simulation.sources, simulation.settings.field.up)
        scale = self.fire_scale = scale_factor(simulation.settings.size, fire)
        lights_box = light_bounds(
            np.concatenate([src.world_vertices() for src in simulation.sources] + [swept]),
            self.reader.scaled_settings(simulation.settings, scale, fire.walls),
            self.reader.density_settings(),
            self.grid,
            scale,
        )
        checks.check_memory(
            self.settings.resolution,
            self.grid,
            fire_tiles(simulation, self.grid, lights_box, self.reader.density_settings()),
            *frame_grids(self.cache, simulation),
            obstacles=self.reader.obstacle_memory,
            light_bytes=memory.light_bytes(
                math.prod(self.reader.light_settings().cells), self.frame_end - self.write_start + 1
            ),
        )
        self.digest = bake_digest(self.scene, self.domain)
        object_matrix = self.reader.units.matrix_to_metres(matrix_array(self.domain.matrix_world))  # the grid's space
        fingerprint = bake_fingerprint(
            simulation,
            self.grid,
            object_matrix,
            first_frame=self.frame_start,
            steps_per_frame=self.steps_per_frame,
            density=self.reader.density_settings(),
            lights=self.reader.light_settings(),
        )

        # What the marker says of the bake's size: loaded into a scene of another unit scale, it shows at this one.
        size = baked_size.record(self.reader.units.metres, object_matrix, scale)

        # Everything checked: from here on the bake writes.
        if self.output is None:
            folder, number = bake_folder.new_bake_folder(
                root,
                self.domain_name,
                (self.frame_start, self.frame_end),
                after=self.settings.last_bake_number,
                fingerprint=fingerprint,
                identity=identity,
                size=size,
            )
            self.numbering_restarted = number <= self.settings.last_bake_number
            self.settings.last_bake_number = number
        elif self.resuming:
            folder = self.output
            if bake_folder.read_marker(folder).get("fingerprint") != fingerprint:
                raise FireProblem(
                    f'"{self.domain_name}" has changed since its bake: Resume would join two different '
                    f"fires. Bake it again"
                )
            self._skip_to_saved_state(simulation, folder)
        else:
            folder = self.output
            bake_folder.claim_output_folder(folder, self.domain_name, self.frame_start, fingerprint, identity, size)
            self._skip_to_saved_state(simulation, folder)
        self.folder = folder
        metadata = {
            "tool": "glimmer_fire",
            "domain": self.domain_name,
            "voxel_size": float(self.grid.voxel_size),
            "seed": int(self.settings.seed),
            "steps_per_frame": int(self.steps_per_frame),
        }
        self.job = BakeJob(
            simulation,
            self.grid,
            folder,
            object_matrix=object_matrix,
            metadata=metadata,
            max_pending_steps=self.HIGH_WATER,
            threaded=self.threaded,
            on_frame=self.on_frame,
            light_bounds=lights_box,
            cache=self.cache,
            frame_range=(self.frame_start, self.frame_end),
            frames_to_write=self.frame_end - self.write_start + 1,
        )
        if self.resuming and self.resumed_from is not None:  # its own state file follows the cache options too
            self.job.drop_state_when_passed(self.resumed_from)
        # A spreading fire's char: when each point caught, on the emitters' meshes (the same in every part).
        self.no_char = write_bake_char(self.reader.emitter_objects, simulation.sources, self._seconds_before_start())
        self._char_sources = simulation.sources  # written again at the end: flares may have lit more sooner
        ownership.hold(folder)  # no other Blender deletes the folder while this bake writes into it
        self.job.start()

    def _new_simulation(self) -> Simulation:
        """The simulation as it starts (scene time: the frame before the first), its sources and obstacles read
        now."""
        self._set_time(0)
        sources = self.reader.new_sources()
        return Simulation(
            self.reader.fire_settings(),
            sources,
            vortex_source=self.reader.new_vortex_source(),
            obstacles=self.reader.new_obstacles(sources),
        )

    def _seconds_before_start(self) -> float:
        """Scene seconds (frame / fps) where the simulation's time is 0: the frame before the first."""
        render = self.scene.render
        return (self.frame_start - 1) * render.fps_base / render.fps

    def _skip_to_saved_state(self, simulation, folder):
        """Load into ``simulation`` the saved state of the frame just before the part to write, when ``folder``
        holds it (the folder is this bake's: ``claim_output_folder`` checked it), and skip the steps before the
        part. Otherwise they are replayed, also when that state cannot be read or does not fit (``replay_reason``
        says why)."""
        before = self.write_start - 1
        path = bake_folder.state_file(folder, before)
        if self.write_start == self.frame_start or not os.path.isfile(path):
            return
        steps_before = (before - self.frame_start + 1) * self.steps_per_frame
        # The simulation is unchanged if it fails; a state saved after another step is another frame's.
        problem = bake_folder.saved_state_problem(simulation, path, step=steps_before)
        if problem is not None:
            self.replay_reason = f"the saved state of frame {before} cannot be used: {problem}"
            return
        self.next_step = steps_before + 1
        self.resumed_from = before

    # ------------------------------------------------------------------ per step
    def _set_time(self, step: int):
        frame_float = self.frame_start - 1 + step / self.steps_per_frame
        frame = math.floor(frame_float + 1e-9)
        self.scene.frame_set(frame, subframe=max(frame_float - frame, 0.0))

    def _frame_of_step(self, step: int) -> int:
        return self.frame_start - 1 + math.ceil(step / self.steps_per_frame)

    def _gather_step(self, step: int):
        """The inputs of simulation step ``step``, read from the scene at that step's time."""
        self._set_time(step)
        try:
            inputs = self.reader.read_step()
            if step % self.steps_per_frame == 0 and self._frame_of_step(step) >= self.write_start:
                self.reader.read_frame(inputs, self._frame_of_step(step))
        except FireProblem as exc:
            raise FireProblem(f"The bake stopped at frame {self._frame_of_step(step)}: {exc}") from None
        return inputs

    # ------------------------------------------------------------------ driving
    @property
    def all_gathered(self) -> bool:
        return self.next_step > self.total_steps

    @property
    def stopping(self) -> bool:
        """Cancelled, or stopped by a problem: no more steps are gathered."""
        return self.problem is not None or self.job.cancelled

    @property
    def done(self) -> bool:
        """The worker has ended: all frames finished, cancelled, or failed."""
        return not self.job.is_running

    def gather(self, time_budget: float | None = None):
        """When the worker is running low (LOW_WATER steps left), hand it the next steps, up to HIGH_WATER
        pending, for at most ``time_budget`` seconds. Stops the bake on a problem."""
        clock = time.perf_counter
        t0 = clock()
        try:
            if self.job.pending_steps > self.LOW_WATER:
                return
            self.reader.check_alive()
            while not self.all_gathered and not self.stopping and self.job.is_running:
                if self.job.pending_steps >= self.HIGH_WATER:
                    break
                t_step = clock()
                inputs = self._gather_step(self.next_step)
                self.gather_seconds += clock() - t_step
                if not self.job.submit(inputs, timeout=1.0):
                    return  # the worker has stopped; finish() reports why
                self.next_step += 1
                if self.on_replay is not None and (self.next_step - 1) % self.steps_per_frame == 0:
                    self._tell_replay()  # the step handed over was a frame's last
                if time_budget is not None and clock() - t0 >= time_budget:
                    break
            if self.all_gathered:
                self.job.close()
        except FireProblem as exc:
            # The steps already handed over are valid: let the worker finish them, then stop.
            self.problem = str(exc)
            self.job.close()
        except ReferenceError:  # an object the bake reads was deleted, or replaced by an undo
            self.problem = (
                f"The bake stopped at frame {self._frame_of_step(self.next_step)}: an object it reads "
                f"was deleted or undone while baking"
            )
            self.job.close()

    @property
    def frames_to_replay(self) -> int:
        """Frames before the part that the bake simulates without writing them (none when it resumed)."""
        return 0 if self.resumed_from is not None else self.write_start - self.frame_start

    @property
    def frames_replayed(self) -> int:
        """Frames before the part the engine has simulated so far."""
        return min(self.job.steps_done // self.steps_per_frame, self.frames_to_replay)

    def _tell_replay(self):
        replayed = (self.next_step - 1) // self.steps_per_frame
        if replayed <= self.frames_to_replay:
            self.on_replay(replayed, self.frames_to_replay)

    def run(self) -> BakeOutcome:
        """Bake to the end (headless, scripts), then finish. Ctrl+C stops it like Esc: frames are kept (a
        second Ctrl+C ends the process at once: ``interrupt``)."""
        with interrupt.cancel_on_interrupt(self.cancel, f'the bake of "{self.domain_name}"'):
            try:
                while not self.all_gathered and not self.stopping and self.job.is_running:
                    self.job.wait_until_pending_at_most(self.LOW_WATER)
                    self.gather()
                self.job.wait()
            except KeyboardInterrupt:  # raised by other code than the handler (off the main thread)
                self.cancel()
            return self.finish()

    def cancel(self):
        self.job.cancel()

    def show_progress(self):
        """The Volume plays the frames finished so far and the scene shows the newest (between the modal bake's
        timer ticks; reading the scene moves it ahead). Cheap when nothing new is finished."""
        outputs = self.job.outputs
        if not outputs:
            return
        newest = outputs[-1].frame
        try:
            if len(outputs) != self._shown_frames:
                first = self.settings.baked_frame_start if self.resuming else outputs[0].frame
                display.show_frames_so_far(self.domain, self.folder, first, newest)
                self._shown_frames = len(outputs)
            if self.scene.frame_current != newest or self.scene.frame_subframe != 0.0:
                self.scene.frame_set(newest)
        except ReferenceError:  # the domain or scene went (undo, deletion): gather() stops the bake
            pass

    @property
    def progress(self) -> float:
        """Share of the bake's steps done (skipped steps of a resumed bake count as done), 0 … 1."""
        skipped = 0
        if self.resumed_from is not None:
            skipped = (self.resumed_from - self.frame_start + 1) * self.steps_per_frame
        return (skipped + self.job.steps_done) / self.total_steps if self.total_steps else 1.0

    @property
    def frames_done(self) -> int:
        return len(self.job.outputs)

    def _replay_text(self) -> str | None:
        """What the bake has done while it still simulates the frames before its part, else None."""
        if self.frames_replayed >= self.frames_to_replay:
            return None
        return iface(
            'Baking fire "{domain}": simulating frame {frame} of {first}–{last} first, not written ({percent})',
            domain=self.domain_name,
            frame=self.frame_start + self.frames_replayed,
            first=self.frame_start,
            last=self.write_start - 1,
            percent=f"{self.progress:.0%}",
        )

    def progress_text(self) -> str:
        """What the bake has done, for a progress bar."""
        replaying = self._replay_text()
        if replaying is not None:
            return replaying
        frames = self.frame_end - self.write_start + 1
        return iface(
            'Baking fire "{domain}": frame {done} of {total} ({percent})',
            domain=self.domain_name,
            done=self.frames_done,
            total=frames,
            percent=f"{self.progress:.0%}",
        )

    def status_text(self) -> str:
        """The progress and how to stop it, for the status bar."""
        replaying = self._replay_text()
        if replaying is not None:
            return replaying + iface(" — Esc to cancel")
        frames = self.frame_end - self.write_start + 1
        return iface(
            'Baking fire "{domain}": frame {done} of {total} ({percent}) — Esc to cancel',
            domain=self.domain_name,
            done=self.frames_done,
            total=frames,
            percent=f"{self.progress:.0%}",
        )

    def timings(self) -> dict:
        """Seconds spent: in all, reading the scene (the Blender layer's share), in the engine (worker), and
        showing the result (finish)."""
        return {
            "total": time.perf_counter() - self.started,
            "scene": self.gather_seconds,
            "engine": self.job.core_seconds,
            "finish": self.finish_seconds,
        }

    def _restore_frame(self):
        frame, subframe = self.original_frame
        try:
            self.scene.frame_set(frame, subframe=subframe)
        except ReferenceError:  # the scene was deleted or undone: the artist's frame is on the one shown now
            bpy.context.scene.frame_set(frame, subframe=subframe)

    def _next_frame(self, outputs) -> int:
        return outputs[-1].frame + 1 if outputs else self.write_start

    def start_warnings(self) -> list:
        """What the artist should know as the bake starts: bake folder numbers starting again, each emitter carried
        out of the domain's box, and each still one outside it (its fire is cut off there), particles without a baked
        cache, emitters that cannot char, in Blender's translation."""
        warnings = []
        if self.numbering_restarted:
            warnings.append(
                report(
                    "The bake counter (Last Bake Number) was at its largest, {largest}: the numbering starts again "
                    'at the lowest free number, "{folder}"',
                    largest=bake_folder.MAX_BAKE_NUMBER,
                    folder=os.path.basename(self.folder),
                )
            )
        for name, frame in sorted(self.leaving_box.items()):
            warnings.append(
                report(
                    '"{emitter}" leaves the fire\'s box at frame {frame}: its fire is cut off outside it. '
                    "Make the domain larger (Quick Fire on a moving mesh spans its path)",
                    emitter=name,
                    frame=frame,
                )
            )
        for name in self.outside_box:
            warnings.append(
                report(
                    '"{emitter}" is outside the fire\'s box: its fire is cut off there (none of it burns when all of '
                    "it is outside). Move it into the box, or make the domain larger (Quick Fire on it fits a box "
                    "around it)",
                    emitter=name,
                )
            )
        for name in self.unbaked_particles:
            warnings.append(
                report(
                    '"{emitter}" burns particles whose cache is not baked: a Resume or a farm part may continue a '
                    "slightly different fire than one bake. Bake the particle cache first (Particles › Cache › Bake)",
                    emitter=name,
                )
            )
        for name in self.no_char:
            warnings.append(
                report(
                    '"{emitter}" spreads fire, but a modifier changes its vertices: its char attributes are not '
                    "written (apply the modifier to char it)",
                    emitter=name,
                )
            )
        return warnings

    def finish(self) -> BakeOutcome:
        """End the worker (if still running) and show what it finished. Safe to call once.

        Whatever fails here (showing the frames, a full disk while the marker is updated, an old bake that
        cannot be deleted) becomes the outcome's problem or warning, never an exception: the frames written
        stay, the artist's frame is restored and the bake is no longer running."""
        t0 = time.perf_counter()
        outputs, warnings = [], []
        try:
            if self.job.is_running or not self.job.threaded:  # an inline job stopped by an error: its frames end too
                self.job.close()
                self.job.wait()
            outputs = self.job.outputs
            if self.job.error is not None and self.problem is None:
                self.problem = stopped_by(self.job.error, self._next_frame(outputs))
            if not self._find_scene_again():
                self.problem = self.problem or "The fire domain was deleted while baking"
            elif outputs:
                cut_off = cut_off_warning(outputs)
                if cut_off:
                    warnings.append(cut_off)
                capped = glimmer_cap_warning(self.job.capped_frames, len(outputs))
                if capped:
                    warnings.append(capped)
                try:
                    warnings += self._show_frames(outputs)
                except Exception as exc:  # noqa: BLE001 - the frames are on disk: say so, never a traceback
                    self.problem = self.problem or (
                        f"The frames could not be shown on the domain ({type(exc).__name__}: {exc})"
                    )
                try:  # the char as the fire ended: flares light surfaces sooner as it burns
                    write_bake_char(self.reader.emitter_objects, self._char_sources, self._seconds_before_start())
                except ReferenceError:
                    pass  # an emitter undone or deleted while baking keeps the char written as the bake started
            elif self.output is None:  # a shared output folder may hold other parts' frames
                try:
                    bake_folder.remove_bake_folder(self.folder)
                except bake_folder.RemovalError:
                    pass  # an empty bake folder left behind is harmless
        finally:
            try:
                self._restore_frame()
            finally:
                ownership.release(self.folder)  # a bake Blender shows is held on by retention.note_made
                bake_state.end(self)
        self.finish_seconds = time.perf_counter() - t0
        first_last = (outputs[0].frame, outputs[-1].frame) if outputs else None
        if outputs and (self.output is None or self.resuming):  # how it went, beside its frames (not shared folders)
            finished = [self.settings.baked_frame_start if self.resuming else first_last[0], first_last[1]]
            try:
                bake_folder.update_marker(
                    self.folder,
                    finished_frames=finished,
                    cancelled=self.job.cancelled,
                    problem=self.problem,
                    seconds=self.timings(),
                )
            except bake_folder.BakeFolderError as exc:
                if self.problem is None:  # after a failed write the disk being full is already said
                    warnings.append(str(exc))
        return BakeOutcome(
            first_last,
            self.job.cancelled and self.problem is None,
            self.problem,
            self.folder,
            tuple(warnings),
        )

    def abandon(self):
        """Drop a bake that cannot finish (its domain or its file is gone): the worker is cancelled and waited
        for, and the frames it finished stay on disk."""
        self.job.cancel()
        self.job.wait()
        ownership.release(self.folder)
        bake_state.end(self)

    def _find_scene_again(self) -> bool:
        """After an undo (or a deletion) the session's scene and domain may be stale Python references:
        find them again by name. False when the domain is gone."""
        try:
            self.scene.name, self.domain.name  # noqa: B018 - touching a stale reference raises
            return True
        except ReferenceError:
            pass
        scene = bpy.context.scene
        domain = scene.objects.get(self.domain_name)
        if not is_fire_domain(domain):
            return False
        self.scene, self.view_layer, self.domain = scene, bpy.context.view_layer, domain
        self.settings = domain.fire.domain
        return True

    def _show_frames(self, outputs) -> list[str]:
        """Point the Volume at the finished frames (after a resume, the whole bake from its first frame) and
        keyframe the lights; the domain's older bakes are condemned (``retention``: deleted once Undo can no
        longer show them). Returns why an old bake stayed on disk."""
        self.settings.baked_fire_scale = self.fire_scale  # the material and the lights' size follow it
        self.settings.baked_metres_per_unit = self.reader.units.metres
        if self.resuming:  # the frames before the resumed ones are on disk: show the whole bake from there
            display.show_bake_folder(self.scene, self.domain, self.folder)
        else:
            display.show_frames(
                self.scene,
                self.domain,
                self.folder,
                [o.frame for o in outputs],
                np.stack([o.light_positions for o in outputs]),
                np.stack([o.light_powers for o in outputs]),
                np.stack([o.light_colours for o in outputs]),
                emitters=self.reader.live_emitters(),
            )
        self.settings.baked_digest = self.digest
        if self.keep_older_bakes:
            return []
        retention.note_made(self.domain, self.folder)
        return retention.condemn(self.domain, retention.replaced_bakes(self.domain, self.folder)).problems


@persistent
def _abandon_bake_on_load(*_args):
    # Loading a file removes the bake's modal handler: stop its worker, or no bake could ever start again.
    abandon_running_bake()


def abandon_running_bake():
    session = bake_state.current()
    if isinstance(session, BakeSession):
        session.abandon()


KERNEL_LOAD_DELAY = 1.0
"""Seconds after Blender's interface is up (its first timers) that the compiled kernel starts loading in the
background (``_load_kernel_when_idle``): not during Blender's start, which it would slow."""


def _load_kernel_when_idle():
    """Load the compiled density kernel (numba's import and its cache: about half a second of a core, once per
    session) in a background thread while Blender's interface idles, before the artist's first bake, which would
    otherwise wait for it before its first frame: that bake then starts as a later one does, unless it starts
    within that half second (it waits for the rest). Blender's main thread holds no GIL while it idles, so the load
    takes another core's time, not the interface's. It costs the session about 100 MB of resident memory (LLVM's
    library, mostly), whether it bakes or not. Not in background mode (a farm's or a script's bake, the bpy module):
    there the main thread runs the script and the load would only take turns with it; the bake loads the kernel
    as it starts (``BakeJob.start``)."""
    density_compiled.load_in_background()
    return None  # once


def register():
    bpy.app.handlers.load_pre.append(_abandon_bake_on_load)
    if not bpy.app.background and not bpy.app.timers.is_registered(_load_kernel_when_idle):
        # persistent: a .blend opened as Blender starts (before its first timers) must not drop it
        bpy.app.timers.register(_load_kernel_when_idle, first_interval=KERNEL_LOAD_DELAY, persistent=True)


def unregister():
    if bpy.app.timers.is_registered(_load_kernel_when_idle):
        bpy.app.timers.unregister(_load_kernel_when_idle)
    while _abandon_bake_on_load in bpy.app.handlers.load_pre:
        bpy.app.handlers.load_pre.remove(_abandon_bake_on_load)
    abandon_running_bake()
    pipeline.release_kept_workers()  # the workers kept for the next bake run this add-on's code: they end with it
