"""Bakes of a file that was never saved: they go into a temporary folder (``scene.paths.temporary_root``), and
the file's first save moves each domain's shown bake beside it, into its cache folder, as if it had been baked
there. Blender deletes the temporary folder when it quits, so an unsaved file's bake lasts the session.

The move happens in ``save_pre``, before Blender writes the file, so the saved file already points at the moved
frames (relative to it). A bake still running keeps its temporary folder; the next save moves it. When the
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
from . import folder as bake_folder
from . import retention
from . import state as bake_state


def temporary_bake_domains() -> list:
    """Domains (of any scene) whose shown bake is in the temporary folder of unsaved files."""
    return [
        ob
        for ob in bpy.data.objects
        if is_fire_domain(ob) and paths.is_temporary(paths.absolute_path(ob.fire.domain.bake_directory))
    ]


def move_bake_beside(domain, blend_path: str) -> str:
    """Move ``domain``'s temporary bake into its cache folder as seen from ``blend_path`` (the file about to be
    saved), and point the domain at it with paths relative to that file. Returns the new folder.

    The bake gets the next free ``bake_NNNN`` name there (the folder may hold other bakes already)."""
    settings = domain.fire.domain
    source = paths.absolute_path(settings.bake_directory)
    setting = paths.cache_directory_setting(domain)
    base = os.path.dirname(os.path.abspath(blend_path))
    root = paths.relative_setting_under(base, setting) if setting.startswith("//") else paths.absolute_path(setting)
    marker = bake_folder.read_marker(source)
    target, number = bake_folder.new_bake_folder(
        root, domain.name, marker.get("frames", (0, 0)), fingerprint=marker.get("fingerprint")
    )
    for name in os.listdir(source):  # the marker too: it replaces the new folder's with the bake's own record
        if not bake_folder.LEASE_PATTERN.match(name):  # this session's lease moves by note_moved
            shutil.move(os.path.join(source, name), os.path.join(target, name))
    retention.note_moved(source, target)
    os.rmdir(source)
    settings.last_bake_number = max(settings.last_bake_number, number)
    relative = bpy.path.relpath(target, start=base)
    settings.bake_directory = relative
    volume = domain.data
    volume.filepath = bpy.path.relpath(bake_folder.frame_file(target, settings.baked_frame_start), start=base)
    volume.update_tag()
    ember_object.set_folder(domain, relative)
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
            _say(
                f'could not move the bake of "{domain.name}" beside {filepath}: {exc}; it stays in '
                f"{paths.absolute_path(domain.fire.domain.bake_directory)}, which Blender deletes when it quits"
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
