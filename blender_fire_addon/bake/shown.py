"""Queries on a domain's shown bake (the one its Volume plays) against the scene as it is now, for the panels,
the operators and a bake that resumes: where it can be resumed from, and which grids a bake now would write
that its frames lack. ``cache_options`` is what a bake of the domain writes as the scene is now (a new bake
writes by it too).
"""

import os

from ..content import material
from ..scene import paths
from ..scene.problems import FireProblem
from . import folder as bake_folder
from . import vdb_io
from .cache_options import CacheOptions


def resume_point(scene, domain) -> tuple:
    """(folder, (first, last)) for resuming ``domain``'s shown bake: its folder, and the frames after the newest
    one that kept its state (all of them when none did) up to the end of its range. Raises FireProblem when
    there is nothing to resume."""
    settings = domain.fire.domain
    start, end = settings.frame_range(scene)
    if not settings.has_bake:
        raise FireProblem(f'"{domain.name}" has no bake to resume: bake it')
    folder = paths.absolute_path(settings.bake_directory)
    if bake_folder.marker_domain(folder) != domain.name:
        raise FireProblem(f'The bake of "{domain.name}" in "{folder}" is gone or not its own: bake it again')
    if settings.baked_frame_end >= end:
        raise FireProblem(f'"{domain.name}" is baked to its last frame ({end}): there is nothing to resume')
    saved = [
        frame
        for frame in range(settings.baked_frame_end, start - 1, -1)
        if os.path.isfile(bake_folder.state_file(folder, frame))
    ]
    return folder, (saved[0] + 1 if saved else start, end)


def cache_options(scene, domain) -> CacheOptions:
    """What a bake of ``domain`` writes as the scene is now: its Cache settings, the velocity grid too when the
    scene renders motion blur, the temperature grid too when the domain's material reads it."""
    return CacheOptions.of_domain(
        domain.fire.domain,
        motion_blur=scene.render.use_motion_blur,
        temperature=material.reads_temperature(material.domain_material(domain)),
    )


def missing_grids(scene, domain) -> list:
    """The grids (their names in the files, sorted) a bake of ``domain`` would write now that the frames of its
    shown bake lack (``baked_grids``, the last frame's, which ``display.show_frames`` records). The smoke's
    grid is not among them: it follows the fire's settings, which the bake's digest holds."""
    settings = domain.fire.domain
    if not settings.has_bake:
        return []
    wanted = {vdb_io.FILE_GRID_NAMES[name] for name in cache_options(scene, domain).grids}
    return sorted(wanted - set(settings.baked_grids.split(",")))


def can_resume(scene, domain) -> bool:
    """Whether ``resume_point`` finds something to resume (the Resume button and operator)."""
    try:
        resume_point(scene, domain)
    except FireProblem:
        return False
    return True
