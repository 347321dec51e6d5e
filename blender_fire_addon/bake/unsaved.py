"""Bakes of a file that was never saved: they go into a temporary folder (``scene.paths.temporary_root``), and
the file's first save moves each domain's shown bake beside it, into its cache folder, as if it had been baked
there. Blender deletes the temporary folder when it quits, so an unsaved file's bake lasts the session.

The move happens in ``save_pre``, before Blender writes the file, so the saved file already points at the moved
frames (relative to it). The move is all or nothing: a bake that does not fit, or a disk that fills up half-way,
leaves the domain showing its whole temporary bake, and the message says so. A bake still running keeps its
temporary folder; the next save moves it. When the
session's file stays unsaved after all (*Save Copy*, or a save that failed), ``save_post`` / ``save_post_fail``
point the domains at the moved frames with absolute paths, so they keep showing.
"""

import os
import shutil
import sys

import bpy
from bpy.app.handlers import persistent

from ..content import embers as ember_object
from ..scene import paths
from ..scene.domains import is_fire_domain
from ..scene.problems import FireProblem
from . import disk_usage, retention
from . import folder as bake_folder
from . import state as bake_state


def temporary_bake_domains() -> list:
    """Domains (of any scene) whose shown bake is in the temporary folder of unsaved files."""
    return [
        ob
        for ob in bpy.data.objects
        if is_fire_domain(ob) and paths.is_temporary(paths.absolute_path(ob.fire.domain.bake_directory))
    ]


ROOM_TO_SPARE = 16 * 1024 * 1024
"""Bytes left free on the target's disk besides the bake's (the .blend is written there next)."""


class NoRoomProblem(FireProblem):
    """The bake does not fit on the disk it would move to."""


def _existing_parent(path: str) -> str:
    while not os.path.isdir(path) and os.path.dirname(path) != path:
        path = os.path.dirname(path)
    return path


def _bake_files(folder: str) -> list[str]:
    """The names of the finished files of the bake in ``folder`` (its marker too; not a write in flight, nor the
    session's lease, which ``retention.note_moved`` carries over)."""
    return sorted(
        name
        for name in os.listdir(folder)
        if os.path.isfile(os.path.join(folder, name))
        and not bake_folder.TEMPORARY_PATTERN.match(name)
        and not bake_folder.LEASE_PATTERN.match(name)
    )


def check_room(folder: str, root: str, names: list[str]):
    """Raise NoRoomProblem when the files ``names`` of ``folder`` do not fit on the disk of ``root``."""
    needed = sum(os.path.getsize(os.path.join(folder, name)) for name in names) + ROOM_TO_SPARE
    free = shutil.disk_usage(_existing_parent(root)).free
    if free < needed:
        raise NoRoomProblem(
            f"it needs {disk_usage.megabytes(needed)} and only {disk_usage.megabytes(free)} are free on the disk of "
            f"{root}"
        )


def move_bake_beside(domain, blend_path: str) -> str:
    """Move ``domain``'s temporary bake into its cache folder as seen from ``blend_path`` (the file about to be
    saved), and point the domain at it with paths relative to that file. Returns the new folder.

    The bake gets the next free ``bake_NNNN`` name there (the folder may hold other bakes already). The move is
    all or nothing: the free space is checked first, every file is copied (each atomically), and only then is the
    domain pointed at the copy and the temporary folder removed. When anything fails (NoRoomProblem, OSError:
    a full disk, a read-only folder) the copies made so far are removed and the domain and its temporary bake are
    left as they were."""
    settings = domain.fire.domain
    source = paths.absolute_path(settings.bake_directory)
    setting = paths.cache_directory_setting(domain)
    base = os.path.dirname(os.path.abspath(blend_path))
    root = paths.relative_setting_under(base, setting) if setting.startswith("//") else paths.absolute_path(setting)
    names = _bake_files(source)
    check_room(source, root, names)
    marker = bake_folder.read_marker(source)
    target, number = bake_folder.new_bake_folder(
        root, domain.name, marker.get("frames", (0, 0)), fingerprint=marker.get("fingerprint")
    )
    try:
        for name in names:  # the marker too: it replaces the new folder's with the bake's own record
            bake_folder.copy_file(os.path.join(source, name), os.path.join(target, name))
    except BaseException:
        try:
            bake_folder.remove_bake_folder(target)
        except bake_folder.RemovalError:
            pass  # what is left there is no frame Blender shows: the domain still points at its whole bake
        raise
    settings.last_bake_number = max(settings.last_bake_number, number)
    relative = bpy.path.relpath(target, start=base)
    settings.bake_directory = relative
    volume = domain.data
    volume.filepath = bpy.path.relpath(bake_folder.frame_file(target, settings.baked_frame_start), start=base)
    volume.update_tag()
    ember_object.set_folder(domain, relative)
    retention.note_moved(source, target)
    try:
        bake_folder.remove_bake_folder(source)
    except bake_folder.RemovalError:
        pass  # Blender deletes the temporary folder when it quits
    return target


@persistent
def _move_temporary_bakes(filepath="", *_args):
    if not filepath:  # the startup file
        return
    for domain in temporary_bake_domains():
        if bake_state.is_baking(domain.name):
            _say(
                f'the bake of "{domain.name}" is still running: it stays in '
                f"{paths.absolute_path(domain.fire.domain.bake_directory)} until the next save"
            )
            continue
        try:
            target = move_bake_beside(domain, filepath)
        except (OSError, FireProblem) as exc:
            reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
            _say(
                f'could not move the bake of "{domain.name}" beside {filepath}: {reason}. Nothing was moved: the '
                f"whole bake is still in {paths.absolute_path(domain.fire.domain.bake_directory)}, and the saved "
                f"file shows it there, but Blender deletes that folder when it quits: make room and save again"
            )
            continue
        _moved.append((domain.name, os.path.dirname(os.path.abspath(filepath))))
        _say(f'moved the bake of "{domain.name}" beside the saved file: {target}')


_moved: list = []  # (domain name, folder the .blend was saved to) of the save under way


@persistent
def _after_save(filepath="", *_args):
    """A copy was saved, or the save failed: this session's file is still unsaved, so the moved bakes' paths
    relative to the saved file would not resolve here. Make them absolute."""
    moved, _moved[:] = list(_moved), []
    current = os.path.normpath(os.path.abspath(bpy.data.filepath)) if bpy.data.filepath else ""
    if current and current == os.path.normpath(os.path.abspath(filepath)):
        return  # saved as the session's file: the relative paths resolve
    for name, base in moved:
        domain = bpy.data.objects.get(name)
        if not is_fire_domain(domain):
            continue
        settings = domain.fire.domain
        for owner, attribute in ((settings, "bake_directory"), (domain.data, "filepath")):
            value = getattr(owner, attribute)
            if value.startswith("//"):
                setattr(owner, attribute, paths.relative_setting_under(base, value))
        ember_object.set_folder(domain, settings.bake_directory)
        domain.data.update_tag()


def _say(message):
    print(f"Glimmer Fire: {message}", file=sys.stderr)


_HANDLERS = (("save_pre", _move_temporary_bakes), ("save_post", _after_save), ("save_post_fail", _after_save))


def register():
    for name, handler in _HANDLERS:
        getattr(bpy.app.handlers, name).append(handler)


def unregister():
    for name, handler in _HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        while handler in handlers:
            handlers.remove(handler)
