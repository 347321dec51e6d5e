"""The files of one bake on disk (no bpy: the bake worker and a command-line bake use it too).

Every bake goes into a new ``<cache folder>/bake_NNNN/`` holding, per frame, ``fire_####.vdb`` (frame
number in the name), ``state_####.npz`` (the simulation state after that frame, so a bake can resume) and
``lights_####.npz`` (the light table). A folder name is never handed out twice in a session: Blender caches
volume files by path for the whole session, so a rebake written over an old path would keep showing the
old fire.

A ``bake.json`` marker names the domain that made the folder; only marked folders of that domain are ever
deleted, and in them only the files a bake writes.
"""

import json
import os
import re

import numpy as np

from ..scene.problems import FireProblem

FOLDER_PATTERN = re.compile(r"^bake_(\d{4,})$")
# What a bake writes: its frames, states, light tables and marker, and the temporary files of an
# interrupted write (ours end in .partial; vdb_io's are hidden ".<name>.<hex>.tmp" files).
OWNED_FILE_PATTERN = re.compile(
    r"^(fire|state|lights)_-?\d+\.(vdb|npz)(\.partial)?$|^\.fire_-?\d+\.vdb\.[0-9a-f]+\.tmp$|^bake\.json(\.\d+)?(\.partial)?$")
MARKER_NAME = "bake.json"
PARTIAL_SUFFIX = ".partial"

# Bake folders made in this session: never handed out again, even after they are freed.
_used_this_session: set[str] = set()


class BakeFolderError(FireProblem):
    """A bake folder cannot be made or written; the message says why in plain words."""


def frame_file(folder: str, frame: int) -> str:
    return os.path.join(folder, f"fire_{frame:04d}.vdb")


def state_file(folder: str, frame: int) -> str:
    return os.path.join(folder, f"state_{frame:04d}.npz")


def lights_file(folder: str, frame: int) -> str:
    return os.path.join(folder, f"lights_{frame:04d}.npz")


def write_npz(path: str, arrays: dict):
    """Write arrays to ``path`` atomically: to a partial file first, then renamed over the final name."""
    partial = path + PARTIAL_SUFFIX
    with open(partial, "wb") as handle:
        np.savez(handle, **arrays)
    os.replace(partial, path)


def read_npz(path: str) -> dict:
    with np.load(path, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


def check_writable(folder: str):
    """Make the folder (and its parents) and prove a file can be written there."""
    try:
        os.makedirs(folder, exist_ok=True)
        probe = os.path.join(folder, f".glimmer_write_test{PARTIAL_SUFFIX}")
        with open(probe, "w") as handle:
            handle.write("ok")
        os.remove(probe)
    except OSError as exc:
        raise BakeFolderError(f"Cannot write to the cache folder \"{folder}\": {exc.strerror or exc}") from None


def _numbers(root: str):
    if not os.path.isdir(root):
        return []
    return [int(m.group(1)) for name in os.listdir(root) if (m := FOLDER_PATTERN.match(name))]


def new_bake_folder(root: str, domain_name: str, frame_range, after: int = 0,
                    fingerprint: str | None = None) -> tuple[str, int]:
    """Make the next unused ``bake_NNNN`` under ``root`` (numbered above ``after`` and every existing one),
    marked as ``domain_name``'s. Returns (folder, number)."""
    check_writable(root)
    number = max([after, *_numbers(root)], default=0) + 1
    while True:
        folder = os.path.join(root, f"bake_{number:04d}")
        if os.path.normpath(folder) not in _used_this_session and not os.path.exists(folder):
            break
        number += 1
    try:
        os.makedirs(folder)
        with open(os.path.join(folder, MARKER_NAME), "w") as handle:
            json.dump(_marker(domain_name, frame_range, fingerprint), handle)
    except OSError as exc:
        raise BakeFolderError(f"Cannot create the bake folder \"{folder}\": {exc.strerror or exc}") from None
    _used_this_session.add(os.path.normpath(folder))
    return folder, number


def _marker(domain_name, frame_range, fingerprint) -> dict:
    marker = {"tool": "glimmer_fire", "domain": domain_name, "frames": list(frame_range)}
    if fingerprint is not None:
        marker["fingerprint"] = fingerprint
    return marker


def claim_output_folder(folder: str, domain_name: str, simulation_start: int, fingerprint: str):
    """Make ``folder`` the home of one bake, named by the caller (a command-line or farm bake, whose parts
    may run at the same time on several machines, all writing into it).

    The first part to arrive writes the marker; any later part must be the same bake — the same domain,
    starting frame and fingerprint (the hash of everything the simulation starts from) — or it is refused,
    so frames of two different bakes never mix in one folder. Frames already in the folder are the same
    bake's, so a part may resume from their saved state and rewrite them."""
    check_writable(folder)
    wanted = _marker(domain_name, (simulation_start,), fingerprint)
    marker_path = os.path.join(folder, MARKER_NAME)
    if not os.path.exists(marker_path):
        if any(OWNED_FILE_PATTERN.match(name) for name in os.listdir(folder)):
            raise BakeFolderError(f"\"{folder}\" holds fire frames without a bake marker: choose an empty or new "
                                  f"folder")
        partial = f"{marker_path}.{os.getpid()}{PARTIAL_SUFFIX}"
        with open(partial, "w") as handle:
            json.dump(wanted, handle, indent=1)
        try:
            os.link(partial, marker_path)  # atomic, and fails if another part made the marker first
        except FileExistsError:
            pass
        except OSError:  # a file system without hard links: last writer wins, with the same content
            os.replace(partial, marker_path)
        finally:
            if os.path.exists(partial):
                os.remove(partial)
    found = read_marker(folder)
    if found.get("domain") != domain_name:
        raise BakeFolderError(f"\"{folder}\" holds the bake of another domain (\"{found.get('domain')}\"): give each "
                              f"domain its own folder")
    if found.get("frames") != wanted["frames"] or found.get("fingerprint") != fingerprint:
        raise BakeFolderError(f"\"{folder}\" holds frames of \"{domain_name}\" baked from another scene or other "
                              f"settings: write a changed bake into a new folder (Blender also keeps showing the old "
                              f"frames of a path it has read)")


def read_marker(folder: str) -> dict:
    try:
        with open(os.path.join(folder, MARKER_NAME)) as handle:
            data = json.load(handle)
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) and data.get("tool") == "glimmer_fire" else {}


def update_marker(folder: str, **fields):
    """Add fields (e.g. the finished frames and timings) to the folder's marker, atomically."""
    data = read_marker(folder)
    data.update(fields)
    partial = os.path.join(folder, MARKER_NAME + PARTIAL_SUFFIX)
    with open(partial, "w") as handle:
        json.dump(data, handle, indent=1)
    os.replace(partial, os.path.join(folder, MARKER_NAME))


def marker_domain(folder: str):
    """The domain name in the folder's marker, or None when it is not a Glimmer Fire bake folder."""
    return read_marker(folder).get("domain")


def domain_bake_folders(root: str, domain_name: str) -> list[str]:
    """``domain_name``'s bake folders under ``root``, oldest first."""
    folders = [os.path.join(root, f"bake_{n:04d}") for n in sorted(_numbers(root))]
    return [f for f in folders if marker_domain(f) == domain_name]


def remove_bake_folder(folder: str) -> int:
    """Delete the files a bake wrote in ``folder`` (nothing else), then the folder if that left it empty.
    Returns the number of files removed."""
    removed = 0
    if not os.path.isdir(folder):
        return removed
    for name in os.listdir(folder):
        path = os.path.join(folder, name)
        if OWNED_FILE_PATTERN.match(name) and os.path.isfile(path):
            os.remove(path)
            removed += 1
    try:
        os.rmdir(folder)
    except OSError:  # something a bake did not write is still there: leave it
        pass
    return removed
