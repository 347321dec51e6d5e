"""Where a domain's cache folder is: its setting resolved against the .blend, and paths as the .blend
keeps them. The files inside a bake folder are ``bake.folder``'s business.

A file that was never saved has nowhere for a folder relative to it ("//fire_cache/…"): its bakes go into
the same relative path under a temporary folder of this Blender session, as Mantaflow's do, until the file
is saved (``bake.unsaved`` then moves them beside it). Blender deletes that folder when it quits.
"""

import os
import tempfile

import bpy

from .problems import FireProblem


class CachePathError(FireProblem):
    """The cache folder cannot be used; the message tells the artist why and what to do."""


def default_cache_directory(domain_name: str) -> str:
    return f"//fire_cache/{bpy.path.clean_name(domain_name)}/"


def cache_directory_setting(domain_obj) -> str:
    return domain_obj.fire.domain.cache_directory or default_cache_directory(domain_obj.name)


UNSAVED_FOLDER = "glimmer_fire_unsaved"


def temporary_root() -> str:
    """Where bakes of a never-saved file go: inside Blender's session temporary folder (removed at exit)."""
    return os.path.join(bpy.app.tempdir or tempfile.gettempdir(), UNSAVED_FOLDER)


def is_temporary(path: str) -> bool:
    """``path`` lies in the temporary folder of unsaved files' bakes."""
    if not path:
        return False
    root = os.path.normpath(temporary_root())
    return os.path.normpath(path) == root or os.path.normpath(path).startswith(root + os.sep)


def relative_setting_under(base_folder: str, setting: str) -> str:
    """A "//…" setting resolved against ``base_folder`` (a .blend's folder, saved or about to be)."""
    return os.path.normpath(os.path.join(base_folder, *setting[2:].replace("\\", "/").split("/")))


def resolve_cache_directory(domain_obj) -> str:
    """The domain's cache folder as an absolute path (for an unsaved file and a "//" setting: the same relative
    path under ``temporary_root``)."""
    setting = cache_directory_setting(domain_obj)
    if setting.startswith("//") and not bpy.data.filepath:
        return relative_setting_under(temporary_root(), setting)
    return os.path.normpath(bpy.path.abspath(setting))


def stored_path(path: str) -> str:
    """A path as the .blend should keep it: relative to a saved .blend, so the project can move."""
    if bpy.data.filepath:
        try:
            return bpy.path.relpath(path)
        except ValueError:  # another drive on Windows
            return path
    return path


def absolute_path(stored: str) -> str:
    return os.path.normpath(bpy.path.abspath(stored)) if stored else ""
