"""Showing baked frames on their domain: the Volume plays the frame files, reads the velocity grid for
motion blur, and the domain's lights are keyframed from the frames' light tables.

Frames come from a bake that just finished (``show_frames``) or from a bake folder on disk
(``show_bake_folder``): a bake made on a farm or on the command line, brought into the .blend afterwards. A
folder's bake is shown at the size in metres it burned at, whatever the scene's unit scale is now
(bake/baked_size.py).
"""

import os
import re
from dataclasses import dataclass, field

import bpy
import numpy as np

from ..content import embers as ember_object
from ..content import light_rig, material, shown_size
from ..scene import checks, paths
from ..scene.domains import emitters_of
from ..scene.meshes import matrix_array
from ..scene.problems import FireProblem
from ..scene.units import SceneUnits, metres_per_unit
from ..scene.words import report
from . import ember_points, vdb_header, vdb_io
from . import folder as bake_folder
from . import identity as bake_identity
from .baked_size import BakedSize

_FRAME_FILE = re.compile(r"^fire_(-?\d+)\.vdb$")
LIGHT_TABLE_ARRAYS = {"positions": 2, "powers": 1, "colours": 2}
"""The arrays of a light table and their dimensions: (L, 3), (L,), (L, 3)."""


class BakeFolderProblem(FireProblem):
    """The folder's frames cannot be shown on this domain; the message says why."""


class MissingFolderProblem(BakeFolderProblem):
    """The folder does not exist (the command calls it a usage error)."""


class NotABakeProblem(BakeFolderProblem):
    """The folder holds no bake: no bake marker, or no frames (the command calls it a usage error)."""


@dataclass
class ShownBake:
    first: int
    last: int
    damaged: dict = field(default_factory=dict)  # frame → why its files cannot be shown (not shown, nor after it)
    scale: float = 1.0  # how many times its files' size it is shown (baked_size)
    baked_metres_per_unit: float = 1.0  # the unit scale it was baked at

    def size_report(self, metres_per_unit_now: float) -> str:
        """Why the bake is shown at another size than its files' (empty when it is not)."""
        if self.scale == 1.0:
            return ""
        baked = self.baked_metres_per_unit
        if abs(baked - metres_per_unit_now) > 1e-9 * baked:
            why = f"it was baked at a unit scale of {baked:g}, this scene's is {metres_per_unit_now:g}"
        else:
            why = "its domain is of another size than at the bake"
        return f"shown at {self.scale:.4g}× its files' size, the size in metres it burned at: {why}"

    def damage_report(self, folder: str) -> str:
        """The damaged frames, for the artist (empty when there are none)."""
        if not self.damaged:
            return ""
        frames = sorted(self.damaged)
        named = ", ".join(str(f) for f in frames[:12]) + (f" and {len(frames) - 12} more" if len(frames) > 12 else "")
        reasons = "; ".join(self.damaged[f] for f in frames[:3]) + ("; …" if len(frames) > 3 else "")
        return (
            f'Frame{"s" if len(frames) > 1 else ""} {named} in "{folder}" {"are" if len(frames) > 1 else "is"} '
            f"damaged ({reasons}). Frames {self.first}–{self.last} are shown; bake the damaged frames again "
            f"(e.g. fire_bake --frames {frames[0]}-{frames[-1]} --output with this folder)"
        )


def show_frames(
    scene, domain, folder, frames, light_positions, light_powers, light_colours, emitters=(), shown_scale: float = 1.0
):
    """Point ``domain`` at the consecutive ``frames`` in ``folder`` and keyframe its lights.

    ``light_positions`` (F, L, 3), ``light_powers`` (F, L), ``light_colours`` (F, L, 3), one row per frame.
    ``shown_scale``: the Volume and the embers are shown that many times their files' size (``BakedSize``; the
    light positions are where they light that fire).
    """
    first, last = frames[0], frames[-1]
    volume = domain.data
    volume.filepath = paths.stored_path(bake_folder.frame_file(folder, first))
    volume.is_sequence = True
    volume.frame_start = first
    volume.frame_duration = last - first + 1
    volume.frame_offset = first - 1  # file number = scene frame
    volume.sequence_mode = "CLIP"
    # Motion blur reads the velocity grid (scene units per second); Blender accepts the name only once it sees it.
    scene.frame_set(last)
    volume.grids.load()
    names = {grid.name for grid in volume.grids}
    if "velocity" in names:
        volume.velocity_grid = "velocity"
        volume.velocity_unit = "SECOND"
    settings = domain.fire.domain
    settings.baked_grids = ",".join(sorted(names))  # what the last frame holds (shown.missing_grids)
    settings.bake_directory = paths.stored_path(folder)
    settings.baked_frame_start = first
    settings.baked_frame_end = last
    light_rig.keyframe_lights(
        domain, scene, list(frames), light_positions, light_powers, light_colours, emitters=emitters
    )
    # in the scene's units, as the material's smoke:
    material.set_scene_units(material.domain_material(domain), metres_per_unit(scene))
    _show_embers(scene, domain, folder, first, last)
    settings.baked_shown_scale = shown_scale
    shown_size.show_at_scale(domain, shown_scale)
    volume.update_tag()


def _has_embers(folder, frame) -> bool:
    return os.path.isfile(bake_folder.embers_file(folder, frame))


def _show_embers(scene, domain, folder, first, last):
    """The bake's embers on the domain's Embers object (made when the bake has ember files; removed when not)."""
    if _has_embers(folder, first) or _has_embers(folder, last):
        ember_object.show_embers(scene, domain, paths.stored_path(folder), first, last)
    else:
        ember_object.remove_embers(domain)


def show_frames_so_far(domain, folder, first, last):
    """While a bake runs: the Volume plays ``folder``'s frames ``first`` … ``last`` (the lights follow when it
    finishes, with ``show_frames``)."""
    volume = domain.data
    path = paths.stored_path(bake_folder.frame_file(folder, first))
    if volume.filepath != path:
        shown_size.show_at_scale(domain, 1.0)  # a bake running here is in this scene's units and on this domain
        domain.fire.domain.baked_shown_scale = 1.0
        volume.filepath = path
        volume.is_sequence = True
        volume.frame_start = first
        volume.frame_offset = first - 1  # file number = scene frame
        volume.sequence_mode = "CLIP"
    volume.frame_duration = last - first + 1
    if _has_embers(folder, last):
        scene = domain.users_scene[0] if domain.users_scene else bpy.context.scene
        ember_object.show_embers(scene, domain, paths.stored_path(folder), first, last)
    volume.update_tag()


def baked_frames(folder) -> list[int]:
    """The longest run of consecutive frames from the first frame file in ``folder`` whose light tables are
    there too (a farm part that failed leaves a gap; frames after it are not shown)."""
    numbers = sorted(int(m.group(1)) for name in os.listdir(folder) if (m := _FRAME_FILE.match(name)))
    run = []
    for number in numbers:
        if run and number != run[-1] + 1:
            break
        if not os.path.isfile(bake_folder.lights_file(folder, number)):
            break
        run.append(number)
    return run


def frame_damage(folder: str, frame: int) -> str | None:
    """Why frame ``frame`` of the bake in ``folder`` cannot be shown, or None: its .vdb's structure is checked
    within its size first (``vdb_header``: OpenVDB would trust a truncated file's lengths and exhaust memory),
    then it is opened and every grid read (a flipped byte inside the values may still pass), it must hold the
    fire's flame grid (the material reads it) and, when it says, be that frame; its light table must be whole, and
    so must its embers file when it has one (``ember_points.read_embers``)."""
    path = bake_folder.frame_file(folder, frame)
    name = os.path.basename(path)
    try:
        if os.path.getsize(path) == 0:
            return f"{name} is empty"
        broken = vdb_header.structure_problem(path)
        if broken:
            return f"{name} is damaged: {broken}"
        vdb = vdb_io.load_openvdb()
        grids, metadata = vdb.readAll(path)
        try:
            names = {grid.name for grid in grids}
            for grid in grids:  # every value: delayed loading must not hide a truncated grid
                grid.evalMinMax()
        finally:
            del grids
    except (Exception, MemoryError) as exc:  # noqa: BLE001 - OpenVDB raises OSError, LookupError, RuntimeError …
        return f"{name} cannot be read ({type(exc).__name__}: {str(exc)[:80]})"
    if vdb_io.FILE_GRID_NAMES["flame"] not in names:
        return f"{name} has no {vdb_io.FILE_GRID_NAMES['flame']} grid"
    if "frame" in metadata and metadata["frame"] != frame:
        return f"{name} holds frame {metadata['frame']}"
    lights = os.path.basename(bake_folder.lights_file(folder, frame))
    try:
        table = bake_folder.read_npz(bake_folder.lights_file(folder, frame))
    except bake_folder.DamagedFileError as exc:
        return f"{lights} cannot be read ({str(exc).split(' (', 1)[-1].rstrip(')')})"
    for key, ndim in LIGHT_TABLE_ARRAYS.items():
        value = table.get(key)
        if value is None or value.ndim != ndim or value.dtype.kind != "f" or not np.all(np.isfinite(value)):
            return f"{lights} has no proper {key}"
    count = len(table["powers"])
    if table["positions"].shape != (count, 3) or table["colours"].shape != (count, 3):
        return f"{lights} has arrays of different lengths"
    if _has_embers(folder, frame):
        embers = os.path.basename(bake_folder.embers_file(folder, frame))
        try:
            ember_points.read_embers(bake_folder.embers_file(folder, frame))
        except bake_folder.DamagedFileError as exc:
            return f"{embers} cannot be read ({str(exc).split(' (', 1)[-1].rstrip(')')})"
    return None


def show_bake_folder(scene, domain, folder) -> ShownBake:
    """Show the frames of the bake in ``folder`` (absolute) on ``domain``: every frame is checked first
    (``frame_damage``) and the run of good frames before the first damaged one is shown; the result names the
    damaged ones. Raises BakeFolderProblem when nothing can be shown."""
    if not os.path.isdir(folder):
        raise MissingFolderProblem(f'There is no folder "{folder}"')
    try:
        marker = bake_folder.load_marker(folder)
    except bake_folder.DamagedMarkerError as exc:
        raise BakeFolderProblem(str(exc)) from None
    if marker is None:
        raise NotABakeProblem(
            report('"{folder}" is not a Glimmer Fire bake folder (it has no bake.json)', folder=folder)
        )
    frames = baked_frames(folder)
    if not frames:
        raise NotABakeProblem(
            report('"{folder}" is not a bake folder yet: it holds no baked frames (fire_####.vdb)', folder=folder)
        )
    settings = domain.fire.domain
    recorded = marker.get("domain_id")
    if not (
        bake_identity.is_own(domain, recorded) or bake_folder.belongs_to(marker, domain.name, settings.bake_identity)
    ):
        if marker.get("domain") == domain.name:  # the same name, another identity
            raise BakeFolderProblem(
                report(
                    '"{folder}" holds the bake of another domain named "{domain}" (in another file, or a copy '
                    "of this domain that was baked)",
                    folder=folder,
                    domain=domain.name,
                )
            )
        raise BakeFolderProblem(
            report(
                '"{folder}" holds the bake of the domain "{other}", not of "{domain}"',
                folder=folder,
                other=marker.get("domain"),
                domain=domain.name,
            )
        )
    baked = BakedSize.of_marker(marker)
    if baked is None:
        raise BakeFolderProblem(f'The bake marker in "{folder}" does not record the size the bake burned at')
    domain.fire.domain.baked_digest = ""  # what the frames were baked from is not known here
    damaged = {f: why for f in frames if (why := frame_damage(folder, f)) is not None}
    good = [f for f in frames if f < min(damaged)] if damaged else frames
    if not good:
        why = "; ".join(damaged[f] for f in sorted(damaged)[:3])
        raise BakeFolderProblem(f'"{folder}" holds no frame that can be shown: its first frame is damaged ({why})')
    tables = [bake_folder.read_npz(bake_folder.lights_file(folder, f)) for f in good]
    sizes = {len(t["powers"]) for t in tables}
    if len(sizes) != 1:
        raise BakeFolderProblem(f'The light tables in "{folder}" differ in size from frame to frame')
    checks.check_light_count(sizes.pop(), len(good))
    if not settings.bake_identity and marker.get("domain_id"):
        settings.bake_identity = marker["domain_id"]  # the folder's domain, before it had an identity in this file
    bake_identity.note(domain)
    # At the size in metres it burned at, in this scene's units and on the domain as it is now.
    domain_now = SceneUnits.of(scene).matrix_to_metres(matrix_array(domain.matrix_world))
    scale = baked.shown_scale(domain_now)
    settings.baked_fire_scale = baked.fire_scale  # the material and the lights' size follow the fire's size
    settings.baked_metres_per_unit = baked.metres_per_unit
    positions = baked.light_positions(np.stack([t["positions"] for t in tables]), domain_now, scale)
    emitters = emitters_of(scene, domain)
    show_frames(
        scene,
        domain,
        folder,
        good,
        positions,
        np.stack([t["powers"] for t in tables]),
        np.stack([t["colours"] for t in tables]),
        emitters,
        shown_scale=scale,
    )
    return ShownBake(good[0], good[-1], damaged, scale, baked.metres_per_unit)
