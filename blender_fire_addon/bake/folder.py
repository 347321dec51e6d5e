"""The files of one bake on disk (no bpy: the bake worker and a command-line bake use it too).

Every bake goes into a new ``<cache folder>/bake_NNNN/`` holding, per frame, ``fire_####.vdb`` (frame
number in the name), ``state_####.npz`` (the simulation state after that frame, so a bake can resume),
``lights_####.npz`` (the light table) and, when the fire sheds embers, ``embers_####.csv``
(bake/ember_points.py). A folder name is never handed out twice in a session: Blender caches
volume files by path for the whole session, so a rebake written over an old path would keep showing the
old fire.

A ``bake.json`` marker names the domain that made the folder (its name, and its identity, which survives a
rename); only marked folders of that domain are ever deleted, and in them only the files a bake writes. It also
records the size the bake burned at (bake/baked_size.py: the scene's unit scale, the domain's matrix in metres,
the fire's size), so loading it into a scene of another unit scale shows it at its size in metres.

Several processes may write into one folder at once (a farm's parts): every file is written under a
temporary name of its own (``.<name>.<random>.tmp``, hidden, beside the final file) and renamed over the
final name, so a reader sees the old file or the new one, never half of one, and no two writers share a
temporary name. A temporary file left by a crash is never taken for a frame; freeing the folder deletes it.
"""

import io
import itertools
import json
import os
import re
import secrets
import shutil

import numpy as np

from ..core.validation import StateError
from ..scene.problems import FireProblem

FOLDER_PATTERN = re.compile(r"^bake_(\d{4,})$")
FRAME_FILE_PATTERN = re.compile(r"^(fire|state|lights)_-?\d+\.(vdb|npz)$|^embers_-?\d+\.csv$")
"""A frame's finished files (never a temporary one)."""
TEMPORARY_PATTERN = re.compile(
    r"^\.(fire|state|lights)_-?\d+\.(vdb|npz)\.[0-9a-f]+\.tmp$"
    r"|^\.embers_-?\d+\.csv\.[0-9a-f]+\.tmp$"
    r"|^\.bake\.json\.[0-9a-f]+\.tmp$|^\.glimmer_write_test\.[0-9a-f]+\.tmp$"
)
"""A file being written, or left by a write that was interrupted."""
LEASE_PATTERN = re.compile(r"^\.lease\.(?P<host>[A-Za-z0-9_-]+)\.(?P<pid>\d+)\.[0-9a-f]+$")
"""A process's lease on the folder (bake/ownership.py): it writes there, or may still save a file showing it."""
MARKER_NAME = "bake.json"
TOOL = "glimmer_fire"

# Bake folders made in this session: never handed out again, even after they are freed.
_used_this_session: set[str] = set()


class BakeFolderError(FireProblem):
    """A bake folder cannot be made, claimed or written; the message says why in plain words."""


class DamagedFileError(FireProblem):
    """A bake's file cannot be read (truncated, empty, flipped bytes, not what it should be)."""


class DamagedMarkerError(BakeFolderError):
    """The folder's bake.json exists but cannot be read."""


class RemovalError(BakeFolderError):
    """An old bake folder could not be (completely) deleted."""


def frame_file(folder: str, frame: int) -> str:
    return os.path.join(folder, f"fire_{frame:04d}.vdb")


def state_file(folder: str, frame: int) -> str:
    return os.path.join(folder, f"state_{frame:04d}.npz")


def lights_file(folder: str, frame: int) -> str:
    return os.path.join(folder, f"lights_{frame:04d}.npz")


def embers_file(folder: str, frame: int) -> str:
    return os.path.join(folder, f"embers_{frame:04d}.csv")


def is_owned_file(name: str) -> bool:
    """A file a bake writes (its frames, states, light tables, marker, their temporary files and its leases)."""
    patterns = (FRAME_FILE_PATTERN, TEMPORARY_PATTERN, LEASE_PATTERN)
    return name == MARKER_NAME or any(pattern.match(name) for pattern in patterns)


# ---------------------------------------------------------------------------------------------- writing
def temporary_path(path: str) -> str:
    """Create an empty file of a name no other writer uses, beside ``path`` (same file system, so the final
    rename is atomic), with the normal permissions of a new file."""
    folder, name = os.path.split(os.path.abspath(path))
    for _ in range(100):
        candidate = os.path.join(folder, f".{name}.{secrets.token_hex(6)}.tmp")
        try:
            os.close(os.open(candidate, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
            return candidate
        except FileExistsError:
            continue
    raise FileExistsError(f"could not create a temporary file beside {path}")


def _write_atomically(path: str, write, mode: str = "wb"):
    """``write(handle)`` into a temporary file, then renamed over ``path``. On any failure
    (a full disk, Ctrl+C) the temporary file is removed and ``path`` is left as it was."""
    temporary = temporary_path(path)
    try:
        with open(temporary, mode) as handle:
            write(handle)
        os.replace(temporary, path)
    except BaseException:
        try:
            os.remove(temporary)
        except OSError:
            pass
        raise


def write_npz(path: str, arrays: dict, compressed: bool = True):
    """Write arrays to ``path`` atomically (see the module's docstring). The archive is made in memory and
    written in one go: a zip writer that fails half-way on a full disk is never left behind. Deflated: a
    simulation's state shrinks to about a third (its chains' float64 copies compress well), faster than the
    bytes it saves take to write; ``np.load`` reads either kind. ``compressed`` False: stored as they are, for
    a file that is removed again a frame later (a state file the cache options do not keep): deflating the
    Quick Fire's state at 128 took 4.5 ms of a 60 ms frame's core, storing it 0.9 ms."""
    buffer = io.BytesIO()
    (np.savez_compressed if compressed else np.savez)(buffer, **arrays)
    _write_atomically(path, lambda handle: handle.write(buffer.getbuffer()))


def write_text(path: str, text: str):
    """Write ``text`` (UTF-8) to ``path`` atomically (see the module's docstring)."""
    data = text.encode("utf-8")
    _write_atomically(path, lambda handle: handle.write(data))


def copy_file(source: str, target: str):
    """Copy ``source`` to ``target`` atomically (see the module's docstring): on a full disk ``target`` is left
    as it was, never half a file."""

    def write(handle):
        with open(source, "rb") as original:
            shutil.copyfileobj(original, handle, 1 << 20)

    _write_atomically(target, write)


def _write_json(path: str, data: dict):
    _write_atomically(path, lambda handle: json.dump(data, handle, indent=1), mode="w")


# ---------------------------------------------------------------------------------------------- reading
def read_npz(path: str) -> dict:
    """Every array of an .npz file. Raises DamagedFileError, saying what is wrong, when it cannot be read:
    missing, empty, truncated, a flipped byte (the zip's checksums), or not an .npz at all."""
    try:
        with np.load(path, allow_pickle=False) as data:
            return {k: data[k] for k in data.files}
    except FileNotFoundError:
        raise DamagedFileError(f'"{path}" is missing') from None
    except MemoryError:
        raise
    except Exception as exc:  # noqa: BLE001 - BadZipFile, EOFError, zlib.error, ValueError, OSError …
        raise DamagedFileError(f'"{path}" is damaged ({_reason(exc)})') from None


def _reason(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    text = str(exc) or type(exc).__name__
    return text if len(text) < 120 else text[:117] + "…"


def load_saved_state(simulation, path: str, step: int | None = None):
    """Continue ``simulation`` from the state saved at ``path``. Raises DamagedFileError when the file cannot
    be read, StateError (from the engine) when it does not fit the simulation or, given ``step``, was saved
    after another step than that one (a state file under another frame's name); either way the simulation is
    left as it was, so the caller can replay instead."""
    state = read_npz(path)
    if step is not None:
        saved = _saved_step(state)
        if saved != step:
            raise StateError(
                f"it was saved after simulation step {saved}, not after step {step} (the end of its frame): "
                f"it is another frame's state"
            )
    simulation.load_state_dict(state)


def _saved_step(state: dict):
    try:
        return json.loads(str(state["meta"]))["step_index"]
    except (KeyError, TypeError, ValueError):
        return None  # load_state_dict says what is wrong with the meta


def saved_state_problem(simulation, path: str, step: int | None = None) -> str | None:
    """``load_saved_state``, returning why the state could not be used (None when it was)."""
    try:
        load_saved_state(simulation, path, step)
    except (DamagedFileError, StateError) as exc:
        return str(exc)
    return None


# ---------------------------------------------------------------------------------------------- folders
def check_writable(folder: str):
    """Make the folder (and its parents) and prove a file can be written there."""
    try:
        os.makedirs(folder, exist_ok=True)
        probe = temporary_path(os.path.join(folder, "glimmer_write_test"))
        try:
            with open(probe, "w") as handle:
                handle.write("ok")
        finally:
            os.remove(probe)
    except OSError as exc:
        raise BakeFolderError(f'Cannot write to the cache folder "{folder}": {exc.strerror or exc}') from None


MAX_BAKE_NUMBER = 2**31 - 1
"""The largest bake_NNNN number: the domain keeps its last one in an integer property, which Blender holds in 32
bits."""


def _numbers(root: str):
    try:
        names = os.listdir(root)
    except OSError:
        return []
    return [int(m.group(1)) for name in names if (m := FOLDER_PATTERN.match(name))]


def new_bake_folder(
    root: str,
    domain_name: str,
    frame_range,
    after: int = 0,
    fingerprint: str | None = None,
    identity: str | None = None,
    size: dict | None = None,
) -> tuple[str, int]:
    """Make the next unused ``bake_NNNN`` under ``root`` (numbered above ``after`` and every existing one),
    marked as ``domain_name``'s (``size``: the marker's record of the bake's size, ``baked_size.record``).
    Past MAX_BAKE_NUMBER the numbering starts again at the lowest number that is free (no such folder, and none
    made in this session, whose frames Blender may still cache). Returns (folder, number)."""
    check_writable(root)
    highest = min(max([after, *_numbers(root)], default=0), MAX_BAKE_NUMBER)
    for number in itertools.chain(range(highest + 1, MAX_BAKE_NUMBER + 1), range(1, highest + 1)):
        folder = os.path.join(root, f"bake_{number:04d}")
        if os.path.normpath(folder) in _used_this_session:
            continue
        try:
            os.mkdir(folder)  # fails when another Blender made it first: take the next number
            break
        except FileExistsError:
            pass
        except OSError as exc:
            raise BakeFolderError(f'Cannot create the bake folder "{folder}": {exc.strerror or exc}') from None
    else:
        raise BakeFolderError(f'Every bake folder number is taken in "{root}": delete old bake folders')
    _used_this_session.add(os.path.normpath(folder))
    try:
        _write_json(os.path.join(folder, MARKER_NAME), _marker(domain_name, frame_range, fingerprint, identity, size))
    except OSError as exc:
        raise BakeFolderError(f'Cannot write into the bake folder "{folder}": {exc.strerror or exc}') from None
    return folder, number


def _marker(domain_name, frame_range, fingerprint, identity=None, size=None) -> dict:
    marker = {"tool": TOOL, "domain": domain_name, "frames": list(frame_range)}
    if identity:
        marker["domain_id"] = identity
    if fingerprint is not None:
        marker["fingerprint"] = fingerprint
    marker.update(size or {})
    return marker


def belongs_to(marker: dict, domain_name: str, identity: str | None = None) -> bool:
    """The marker is of the domain named ``domain_name`` with ``identity``: by identity when both have one
    (a renamed domain keeps its folders), else by name (a command-line bake, which leaves the file as it is,
    marks none when the domain has none yet)."""
    if not marker:
        return False
    if identity and marker.get("domain_id"):
        return marker["domain_id"] == identity
    return marker.get("domain") == domain_name


def claim_output_folder(
    folder: str,
    domain_name: str,
    simulation_start: int,
    fingerprint: str,
    identity: str | None = None,
    size: dict | None = None,
):
    """Make ``folder`` the home of one bake, named by the caller (a command-line or farm bake, whose parts
    may run at the same time on several machines, all writing into it).

    The first part to arrive writes the marker; any later part must be the same bake — the same domain,
    starting frame and fingerprint (the hash of everything the simulation starts from) — or it is refused,
    so frames of two different bakes never mix in one folder. Frames already in the folder are the same
    bake's, so a part may resume from their saved state and rewrite them. Temporary files (another part's
    write in flight, or one a crash left) are no frames. ``size``: as for ``new_bake_folder`` (the same for
    every part: the fingerprint holds the domain's matrix in metres)."""
    check_writable(folder)
    wanted = _marker(domain_name, (simulation_start,), fingerprint, identity, size)
    marker_path = os.path.join(folder, MARKER_NAME)
    # The folder is listed before the marker is looked for: a part writes the marker before its first
    # frame, so frames listed while the marker was still missing cannot be a part's.
    names = os.listdir(folder)
    found = load_marker(folder)
    if found is None:
        if any(FRAME_FILE_PATTERN.match(name) for name in names):
            raise BakeFolderError(f'"{folder}" holds fire frames without a bake marker: choose an empty or new folder')
        try:
            _create_marker(marker_path, wanted)
        except OSError as exc:
            raise BakeFolderError(f'Cannot write into "{folder}": {exc.strerror or exc}') from None
        found = load_marker(folder)
    if not belongs_to(found, domain_name, identity):
        raise BakeFolderError(
            f'"{folder}" holds the bake of another domain ("{found.get("domain")}"): give each domain its own folder'
        )
    if found.get("frames") != wanted["frames"] or found.get("fingerprint") != fingerprint:
        raise BakeFolderError(
            f'"{folder}" holds frames of "{domain_name}" baked from another scene or other '
            f"settings: write a changed bake into a new folder (Blender also keeps showing the old "
            f"frames of a path it has read)"
        )


def _create_marker(marker_path: str, data: dict):
    """Write the marker unless another part did first (atomically: a reader never sees half of it)."""
    temporary = temporary_path(marker_path)
    try:
        with open(temporary, "w") as handle:
            json.dump(data, handle, indent=1)
        try:
            os.link(temporary, marker_path)  # atomic, and fails if another part made the marker first
        except FileExistsError:
            pass
        except OSError:  # a file system without hard links: a rename (the last of two parts wins)
            os.replace(temporary, marker_path)
    finally:
        try:
            os.remove(temporary)
        except FileNotFoundError:
            pass


def load_marker(folder: str) -> dict | None:
    """The folder's marker; None when there is none (or it is another tool's). Raises DamagedMarkerError when
    it exists but cannot be read."""
    path = os.path.join(folder, MARKER_NAME)
    try:
        with open(path, "rb") as handle:
            raw = handle.read()
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise DamagedMarkerError(f'The bake marker "{path}" cannot be read: {exc.strerror or exc}') from None
    try:
        data = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError):
        raise DamagedMarkerError(
            f'The bake marker "{path}" is damaged ({len(raw)} bytes that are not a bake '
            f"marker): write the bake into a new folder"
        ) from None
    if not isinstance(data, dict) or data.get("tool") != TOOL:
        return None
    return data


def read_marker(folder: str) -> dict:
    """The folder's marker, or {} when there is none or it cannot be read."""
    try:
        return load_marker(folder) or {}
    except DamagedMarkerError:
        return {}


def update_marker(folder: str, **fields):
    """Add fields (e.g. the finished frames and timings) to the folder's marker, atomically. Raises
    BakeFolderError when it cannot be written (a full disk): the old marker is then left as it was."""
    data = read_marker(folder)
    data.update(fields)
    try:
        _write_json(os.path.join(folder, MARKER_NAME), data)
    except OSError as exc:
        raise BakeFolderError(f'Cannot update the bake marker in "{folder}": {exc.strerror or exc}') from None


def marker_domain(folder: str):
    """The domain name in the folder's marker, or None when it is not a Glimmer Fire bake folder."""
    return read_marker(folder).get("domain")


def domain_bake_folders(root: str, domain_name: str, identity: str | None = None) -> list[str]:
    """The domain's bake folders under ``root``, oldest first."""
    folders = [os.path.join(root, f"bake_{n:04d}") for n in sorted(_numbers(root))]
    return [f for f in folders if belongs_to(read_marker(f), domain_name, identity)]


def remove_bake_folder(folder: str) -> int:
    """Delete the files a bake wrote in ``folder`` (nothing else), then the folder if that left it empty.
    Returns the number of files removed. Raises RemovalError, after removing what it could, when a file
    cannot be deleted (a read-only folder, a file in use)."""
    removed = 0
    try:
        names = os.listdir(folder)
    except FileNotFoundError:
        return removed
    except OSError as exc:
        raise RemovalError(f'the old bake at "{folder}" could not be removed: {exc.strerror or exc}') from None
    failure = None
    # The marker last: a folder that is half removed still says whose it is.
    for name in sorted(names, key=lambda n: n == MARKER_NAME):
        path = os.path.join(folder, name)
        if is_owned_file(name) and os.path.isfile(path):
            try:
                os.remove(path)
                removed += 1
            except FileNotFoundError:
                pass
            except OSError as exc:
                failure = failure or exc
    if failure is not None:
        raise RemovalError(f'the old bake at "{folder}" could not be removed: {failure.strerror or failure}')
    try:
        os.rmdir(folder)
    except OSError:  # something a bake did not write is still there: leave it
        pass
    return removed
