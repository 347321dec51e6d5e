"""Where a domain's cache folder is: its setting resolved against the .blend, and paths as the .blend
keeps them. The files inside a bake folder are ``bake.folder``'s business."""

import os

import bpy

from .problems import FireProblem


class CachePathError(FireProblem):
    """The cache folder cannot be used; the message tells the artist why and what to do."""


def default_cache_directory(domain_name: str) -> str:
    return f"//fire_cache/{bpy.path.clean_name(domain_name)}/"


def cache_directory_setting(domain_obj) -> str:
    return domain_obj.fire.domain.cache_directory or default_cache_directory(domain_obj.name)


def resolve_cache_directory(domain_obj) -> str:
    """The domain's cache folder as an absolute path."""
    setting = cache_directory_setting(domain_obj)
    if setting.startswith("//") and not bpy.data.filepath:
        raise CachePathError(
            f"Save the .blend file first: the cache folder \"{setting}\" is relative to it "
            f"(or choose an absolute cache folder in the domain's Bake settings)")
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
