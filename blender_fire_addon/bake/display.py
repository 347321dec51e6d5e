"""Showing baked frames on their domain: the Volume plays the frame files, reads the velocity grid for
motion blur, and the domain's lights are keyframed from the frames' light tables.

Frames come from a bake that just finished (``show_frames``) or from a bake folder on disk
(``show_bake_folder``): a bake made on a farm or on the command line, brought into the .blend afterwards.
"""

import os
import re

import numpy as np

from ..build import light_rig
from ..scene import paths
from ..scene.domains import emitters_of
from ..scene.problems import FireProblem
from . import folder as bake_folder

_FRAME_FILE = re.compile(r"^fire_(-?\d+)\.vdb$")


class BakeFolderProblem(FireProblem):
    """The folder's frames cannot be shown on this domain; the message says why."""


def show_frames(scene, domain, folder, frames, light_positions, light_powers, light_colours, emitters=()):
    """Point ``domain`` at the consecutive ``frames`` in ``folder`` and keyframe its lights.

    ``light_positions`` (F, L, 3), ``light_powers`` (F, L), ``light_colours`` (F, L, 3), one row per frame.
    """
    first, last = frames[0], frames[-1]
    volume = domain.data
    volume.filepath = paths.stored_path(bake_folder.frame_file(folder, first))
    volume.is_sequence = True
    volume.frame_start = first
    volume.frame_duration = last - first + 1
    volume.frame_offset = first - 1  # file number = scene frame
    volume.sequence_mode = "CLIP"
    # Motion blur reads the velocity grid (m/s); Blender accepts the name only once it sees the grid.
    scene.frame_set(last)
    volume.grids.load()
    if "velocity" in {grid.name for grid in volume.grids}:
        volume.velocity_grid = "velocity"
        volume.velocity_unit = "SECOND"
    settings = domain.fire.domain
    settings.bake_directory = paths.stored_path(folder)
    settings.baked_frame_start = first
    settings.baked_frame_end = last
    light_rig.keyframe_lights(domain, scene, list(frames), light_positions, light_powers, light_colours,
                               emitters=emitters)
    volume.update_tag()


def show_frames_so_far(domain, folder, first, last):
    """While a bake runs: the Volume plays ``folder``'s frames ``first`` … ``last`` (the lights follow when it
    finishes, with ``show_frames``)."""
    volume = domain.data
    path = paths.stored_path(bake_folder.frame_file(folder, first))
    if volume.filepath != path:
        volume.filepath = path
        volume.is_sequence = True
        volume.frame_start = first
        volume.frame_offset = first - 1  # file number = scene frame
        volume.sequence_mode = "CLIP"
    volume.frame_duration = last - first + 1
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


def show_bake_folder(scene, domain, folder) -> tuple[int, int]:
    """Show the frames of the bake in ``folder`` (absolute) on ``domain``; returns (first, last)."""
    if not os.path.isdir(folder):
        raise BakeFolderProblem(f"There is no folder \"{folder}\"")
    owner = bake_folder.marker_domain(folder)
    if owner is None:
        raise BakeFolderProblem(f"\"{folder}\" is not a Glimmer Fire bake folder (it has no bake.json)")
    if owner != domain.name:
        raise BakeFolderProblem(f"\"{folder}\" holds the bake of the domain \"{owner}\", not of \"{domain.name}\"")
    frames = baked_frames(folder)
    domain.fire.domain.baked_digest = ""  # what the frames were baked from is not known here
    if not frames:
        raise BakeFolderProblem(f"\"{folder}\" holds no baked frames")
    tables = [bake_folder.read_npz(bake_folder.lights_file(folder, f)) for f in frames]
    sizes = {len(t["powers"]) for t in tables}
    if len(sizes) != 1:
        raise BakeFolderProblem(f"The light tables in \"{folder}\" differ in size from frame to frame")
    emitters = emitters_of(scene, domain)
    show_frames(scene, domain, folder, frames, np.stack([t["positions"] for t in tables]),
                np.stack([t["powers"] for t in tables]), np.stack([t["colours"] for t in tables]), emitters)
    return frames[0], frames[-1]
