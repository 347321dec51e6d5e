"""When a domain's older bake folders are deleted: never while Undo could still show them.

A rebake, Free Fire Bake and Load Baked Frames change which folder a domain shows, and Undo (Ctrl+Z) or
Redo can change it back, restoring the domain as it was — pointing at the folder it showed then. So a
folder these operations leave behind is *condemned*, not deleted:

* a condemned folder that no state of this session showed (left by a crash or an earlier session), that no
  domain shows and no saved .blend shows, is deleted at once;
* every other condemned folder is kept until the undo history is gone: when the file is closed (another file
  opened, File › New, Revert) or Blender 5.x quits (4.5 does not say: the domain's next rebake then deletes
  what nothing shows). It is then deleted, unless a domain still shows it or a .blend
  saved in this session (or the one opened) shows it. So are the bakes made in this session that nothing shows
  then (a bake that was undone); a bake the closed file showed without being saved stays on disk.

Only Blender's own bakes are condemned by a rebake: the ``bake_NNNN`` folders in the domain's cache folder
that are the domain's (by the identity in their ``bake.json``). Free Fire Bake also condemns the folder the
domain shows (a farm's output folder too: freeing asks for it). The ``fire_bake`` command never deletes.
This module keeps its lists in memory; after a crash nothing is deleted (a later rebake cleans up).

What other sessions and other Blenders need is in the folder itself (``ownership``): a folder is never deleted
while a .blend saved showing it exists that this session does not know as it is on disk (*Save As* of a
versioned file: ``shot_v1.blend`` keeps its bake when ``shot_v2.blend`` is rebaked, in any later session), nor
while another process holds a fresh lease in it (another Blender's bake writing there, or made there and not
yet closed). This session holds a lease on each bake it made until the file is closed.
"""

import os
import sys
from dataclasses import dataclass, field

import bpy
from bpy.app.handlers import persistent

from ..scene import paths
from ..scene.domains import is_fire_domain
from . import folder as bake_folder
from . import ownership

_shown_this_session: set[str] = set()
"""Every bake folder a domain showed in this session: Undo may show it again."""
_shown_by_saved_files: dict[str, set[str]] = {}
""".blend path → the bake folders that file shows on disk (as opened, or as last saved in this session)."""
_condemned: dict[str, tuple[str, str]] = {}
"""Folder → (domain name, identity) of folders to delete once nothing can show them."""
_made_this_session: dict[str, tuple[str, str]] = {}
"""Folder → (domain name, identity) of the bakes made in this session (an undone one is nothing's at the end)."""
_known_on_disk: dict[str, float] = {}
"""Normalized .blend path → its modification time as this session opened or saved it: what it shows is known."""


def _normal(folder: str) -> str:
    return os.path.normcase(os.path.normpath(os.path.abspath(folder)))


def shown_now() -> set[str]:
    """The bake folders the domains of the open file show (every scene's)."""
    found = set()
    for ob in bpy.data.objects:
        try:
            if is_fire_domain(ob) and ob.fire.domain.bake_directory:
                found.add(_normal(paths.absolute_path(ob.fire.domain.bake_directory)))
        except (ReferenceError, AttributeError):
            continue
    return found


def _shown_by_saved() -> set[str]:
    return set().union(*_shown_by_saved_files.values()) if _shown_by_saved_files else set()


def note_shown(folder: str):
    """``folder`` is shown by a domain now (frames were loaded into it)."""
    _shown_this_session.add(_normal(folder))


def note_made(domain_obj, folder: str):
    """``folder`` is a new bake of ``domain_obj``, shown by it now."""
    note_shown(folder)
    if _normal(folder) not in _made_this_session:
        ownership.hold(folder)  # until the file is closed: this Blender may still save a file showing it
    _made_this_session[_normal(folder)] = (domain_obj.name, domain_obj.fire.domain.bake_identity)


def note_moved(source: str, target: str):
    """A bake made in this session moved from ``source`` to ``target`` (an unsaved file's first save): its lease
    and its record follow it."""
    owner = _made_this_session.pop(_normal(source), None)
    if owner is not None:
        ownership.release(source, all_holders=True)
        ownership.hold(target)
        _made_this_session[_normal(target)] = owner
    note_shown(target)


@dataclass
class Condemned:
    deleted: int = 0  # folders deleted now
    kept: int = 0  # folders kept until the file is closed (Undo may show them again)
    problems: list = field(default_factory=list)  # why a folder could not be deleted, per folder


def condemn(domain_obj, folders) -> Condemned:
    """``folders`` of ``domain_obj`` are no longer wanted: delete those nothing can show again now, keep the
    rest until the file is closed."""
    settings = domain_obj.fire.domain
    owner = (domain_obj.name, settings.bake_identity)
    keep_now = _shown_this_session | _shown_by_saved() | shown_now()
    result = Condemned()
    for folder in dict.fromkeys(_normal(f) for f in folders):
        if not os.path.isdir(folder):
            continue
        if folder in keep_now:
            _condemned[folder] = owner
            result.kept += 1
            continue
        done = _delete(folder, owner)
        if isinstance(done, str):
            result.problems.append(done)
        elif done:
            result.deleted += 1
    return result


def replaced_bakes(domain_obj, new_folder: str | None) -> list[str]:
    """The domain's own ``bake_NNNN`` folders in its cache folder, other than ``new_folder``."""
    try:
        root = paths.resolve_cache_directory(domain_obj)
    except paths.CachePathError:
        return []  # an unsaved file with a relative cache folder: no folder of its own is known
    settings = domain_obj.fire.domain
    new = _normal(new_folder) if new_folder else None
    return [
        f for f in bake_folder.domain_bake_folders(root, domain_obj.name, settings.bake_identity) if _normal(f) != new
    ]


def _delete(folder: str, owner) -> bool | str:
    """Delete the folder's bake files if its marker is still the owner's and nothing outside this session needs
    it (``ownership``): True when deleted, False when it is left alone, or why it could not be deleted."""
    name, identity = owner
    if not bake_folder.belongs_to(bake_folder.read_marker(folder), name, identity):
        return False
    if ownership.leased_elsewhere(folder) or ownership.files_that_could_show(folder, _known_on_disk):
        return False
    ownership.release(folder, all_holders=True)
    try:
        bake_folder.remove_bake_folder(folder)
    except bake_folder.RemovalError as exc:
        return str(exc)
    return True


def close_session():
    """The undo history is gone (a file is closed, or Blender quits): delete the condemned folders and this
    session's bakes that nothing shows. Problems go to stderr (no operator is there to report them)."""
    candidates = {**_made_this_session, **_condemned}
    made = list(_made_this_session)
    _made_this_session.clear()
    _condemned.clear()
    if not candidates:
        return
    try:
        keep = _shown_by_saved() | shown_now()
    except Exception:  # noqa: BLE001 - at exit Blender's data may be gone: then delete nothing
        keep = None
    for folder in made:  # the file is closed: it can no longer be saved showing them
        ownership.release(folder)
    if keep is None:
        return
    for folder, owner in candidates.items():
        if folder in keep:
            continue
        done = _delete(folder, owner)
        if isinstance(done, str):
            try:
                print(f"Glimmer Fire: {done}", file=sys.stderr, flush=True)
            except (OSError, ValueError):
                pass


@persistent
def _on_load_pre(*_args):
    close_session()


def _note_on_disk(blend: str, shown: set[str]):
    """The .blend ``blend`` is on disk as the open file is now (just opened or saved), showing ``shown``."""
    path = _normal(blend)
    _shown_by_saved_files[path] = shown
    try:
        _known_on_disk[path] = os.stat(path).st_mtime
    except OSError:
        _known_on_disk.pop(path, None)


@persistent
def _on_load_post(*_args):
    shown = shown_now()
    _shown_this_session.clear()
    _shown_this_session.update(shown)
    if bpy.data.filepath:
        _note_on_disk(bpy.data.filepath, shown)


@persistent
def _on_save_post(filepath="", *_args):
    shown = shown_now()
    _shown_this_session.update(shown)
    written = filepath if isinstance(filepath, str) and filepath else bpy.data.filepath  # a copy's path too
    if written:
        _note_on_disk(written, shown)
        for folder in sorted(shown):  # another session, or another Blender, must know this file shows them
            problem = ownership.note_saved_in(folder, written)
            if problem:
                print(f"Glimmer Fire: {problem}", file=sys.stderr, flush=True)


@persistent
def _on_undo_redo(*_args):
    _shown_this_session.update(shown_now())


@persistent
def _on_exit(*_args):
    # A Python process that ends with the add-on still registered (a script under the bpy module) calls this
    # while the interpreter tears the module down, its globals already None: nothing is left to close then.
    close = globals().get("close_session")
    if callable(close):
        close()


_HANDLERS = (
    ("load_pre", _on_load_pre),
    ("load_post", _on_load_post),
    ("save_post", _on_save_post),
    ("undo_post", _on_undo_redo),
    ("redo_post", _on_undo_redo),
)


def register():
    for name, handler in _HANDLERS:
        getattr(bpy.app.handlers, name).append(handler)
    # Blender 5.x says when it quits. 4.5 does not (Python's atexit may run after Blender freed its data): there
    # the folders stay, and the domain's next rebake deletes those nothing shows.
    if hasattr(bpy.app.handlers, "exit_pre"):
        bpy.app.handlers.exit_pre.append(_on_exit)
    _on_load_post()  # the file that is open as the extension is enabled


def unregister():
    for name, handler in _HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        while handler in handlers:
            handlers.remove(handler)
    if hasattr(bpy.app.handlers, "exit_pre"):
        while _on_exit in bpy.app.handlers.exit_pre:
            bpy.app.handlers.exit_pre.remove(_on_exit)
