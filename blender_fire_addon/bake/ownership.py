"""Who else may still need a bake folder: the .blend files saved showing it, and the processes writing into it
(no bpy: the ``fire_bake`` command holds leases too).

Blender's clean-up of old bakes (``retention``) knows only the files and bakes of its own session. Two records in
the folder tell it about the rest:

* the marker's ``saved_in``: every .blend saved while one of its domains showed the folder (*Save As* copies a
  domain's bake identity, so ``shot_v1.blend`` and ``shot_v2.blend`` share their bake folders). A listed file
  that still exists could show the folder: it is kept, unless the file is one this session knows as it is on
  disk (it opened or saved it, and it was not changed since);
* lease files, ``.lease.<host>.<pid>.<random>``, empty: a process is writing into the folder (a bake in Blender,
  the command, a farm part), or a Blender made the bake and may still save a file showing it. A lease is
  *fresh* while its heartbeat (the file's modification time, touched every HEARTBEAT_SECONDS by a thread) is
  younger than STALE_SECONDS and, on this host, its process is alive; a stale lease (a crash, a killed farm
  part) is ignored and deleted with the folder.
"""

import os
import re
import secrets
import socket
import threading
import time

from . import folder as bake_folder

HEARTBEAT_SECONDS = 30.0
STALE_SECONDS = 300.0
"""A lease untouched this long is stale even when its process cannot be asked (another host)."""
LEASE_PATTERN = bake_folder.LEASE_PATTERN
SAVED_IN = "saved_in"


def _host() -> str:
    return re.sub(r"[^A-Za-z0-9_-]", "-", socket.gethostname() or "localhost")[:60] or "localhost"


def _normal(path: str) -> str:
    return os.path.normcase(os.path.normpath(os.path.abspath(path)))


# ---------------------------------------------------------------------------------------------- leases
_held: dict[str, list] = {}  # folder → [this process's lease file in it, holders in this process]
_held_lock = threading.Lock()
_heartbeat: threading.Thread | None = None


def hold(folder: str):
    """Put this process's lease in ``folder``, or count one more holder of it (a bake, then the session that may
    save a file showing it). A lease that cannot be written (a read-only or full disk) is left out: the bake
    then cannot write its frames either."""
    folder = _normal(folder)
    with _held_lock:
        if folder in _held:
            _held[folder][1] += 1
            return
        path = os.path.join(folder, f".lease.{_host()}.{os.getpid()}.{secrets.token_hex(4)}")
        try:
            os.close(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
        except OSError:
            return
        _held[folder] = [path, 1]
    _start_heartbeat()


def release(folder: str, *, all_holders: bool = False):
    """One holder in this process lets go of ``folder`` (``all_holders``: every one, as the folder is deleted);
    the lease file goes with the last."""
    folder = _normal(folder)
    with _held_lock:
        entry = _held.get(folder)
        if entry is None:
            return
        entry[1] = 0 if all_holders else entry[1] - 1
        if entry[1] > 0:
            return
        del _held[folder]
    try:
        os.remove(entry[0])
    except OSError:
        pass


def holds(folder: str) -> bool:
    """This process holds a lease in ``folder``."""
    with _held_lock:
        return _normal(folder) in _held


def _beat():
    while True:
        time.sleep(HEARTBEAT_SECONDS)
        with _held_lock:
            paths = [path for path, _holders in _held.values()]
        for path in paths:
            try:
                os.utime(path)
            except OSError:  # the folder was deleted or the disk is gone: nothing to keep fresh
                pass


def _start_heartbeat():
    global _heartbeat
    with _held_lock:
        if _heartbeat is None or not _heartbeat.is_alive():
            _heartbeat = threading.Thread(target=_beat, name="glimmer-fire-lease", daemon=True)
            _heartbeat.start()


def _process_alive(pid: int) -> bool:
    if os.name != "posix":  # os.kill(pid, 0) would end the process on Windows: the heartbeat alone says
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def is_fresh(name: str, modified: float, now: float | None = None) -> bool:
    """A lease file of this name, last touched at ``modified``, is held by a live process (see the module)."""
    found = LEASE_PATTERN.match(name)
    if not found:
        return False
    if (now if now is not None else time.time()) - modified > STALE_SECONDS:
        return False
    if found["host"] == _host():
        return _process_alive(int(found["pid"]))
    return True


def leased_elsewhere(folder: str) -> bool:
    """Another process (or another Blender on this machine) holds a fresh lease in ``folder``."""
    try:
        names = os.listdir(folder)
    except OSError:
        return False
    own = f".lease.{_host()}.{os.getpid()}."
    for name in names:
        if not LEASE_PATTERN.match(name) or name.startswith(own):
            continue
        try:
            modified = os.stat(os.path.join(folder, name)).st_mtime
        except OSError:
            continue
        if is_fresh(name, modified):
            return True
    return False


# ---------------------------------------------------------------------------------------------- saved files
def saved_in(folder: str) -> list[str]:
    """The .blend files that were saved showing ``folder`` (the marker's record)."""
    listed = bake_folder.read_marker(folder).get(SAVED_IN)
    return [p for p in listed if isinstance(p, str)] if isinstance(listed, list) else []


def note_saved_in(folder: str, blend_path: str) -> str | None:
    """Record in ``folder``'s marker that ``blend_path`` was saved showing it. Returns why it could not be
    recorded (None when it was)."""
    listed = saved_in(folder)
    if _normal(blend_path) in {_normal(p) for p in listed}:
        return None
    if not bake_folder.read_marker(folder):
        return None  # not a Glimmer Fire bake (a farm's folder without a marker): nothing deletes it
    try:
        bake_folder.update_marker(folder, **{SAVED_IN: [*listed, os.path.abspath(blend_path)]})
    except bake_folder.BakeFolderError as exc:
        return str(exc)
    return None


def files_that_could_show(folder: str, known: dict[str, float]) -> list[str]:
    """The files listed in ``folder``'s ``saved_in`` that exist and that this session does not know as they are
    on disk (``known``: normalized .blend path → its modification time when this session opened or saved it;
    what those show, the session knows itself)."""
    found = []
    for path in saved_in(folder):
        try:
            modified = os.stat(path).st_mtime
        except OSError:
            continue  # deleted or moved away: it shows nothing
        if known.get(_normal(path)) == modified:
            continue
        found.append(path)
    return found
