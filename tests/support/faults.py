"""Faults for the fault-injection tests: a tiny file system that fills up, a read-only folder.

Both need a real file system where the machine allows it (root, ``mount``): a tmpfs of a few pages, a
read-only bind mount. Without those rights the full disk falls back to a write hook (the test says which
it used) and a read-only folder to file permissions (which root ignores: then the test is skipped).
``FIRE_TEST_NO_MOUNT=1`` takes the fallbacks even where mounting works (to test them).
"""

import contextlib
import os
import shutil
import stat
import subprocess


def _run(*command) -> bool:
    try:
        return subprocess.run(command, capture_output=True, timeout=30).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


def _can_mount() -> bool:
    return (
        os.name == "posix"
        and os.geteuid() == 0
        and shutil.which("mount") is not None
        and os.environ.get("FIRE_TEST_NO_MOUNT") != "1"
    )


def _unmount(path):
    if not _run("umount", str(path)):
        _run("umount", "-l", str(path))


@contextlib.contextmanager
def tiny_filesystem(path, size_bytes: int):
    """Mount a tmpfs of ``size_bytes`` (rounded up to pages) at ``path`` (made when missing). Yields True
    when it is mounted, False when the machine does not allow it (nothing is mounted then)."""
    os.makedirs(path, exist_ok=True)
    mounted = _can_mount() and _run("mount", "-t", "tmpfs", "-o", f"size={max(size_bytes, 4096)}", "tmpfs", str(path))
    try:
        yield mounted
    finally:
        if mounted:
            _unmount(path)


@contextlib.contextmanager
def read_only(path):
    """Make the folder ``path`` read-only (its files cannot be added, changed or deleted) while the block
    runs: a read-only bind mount as root, else permissions. Yields how ("mount" or "permissions"), or None
    when neither works here (root without mount rights)."""
    path = str(path)
    if _can_mount() and _run("mount", "--bind", path, path):
        if _run("mount", "-o", "remount,bind,ro", path):
            try:
                yield "mount"
            finally:
                _unmount(path)
            return
        _unmount(path)
    if os.name == "posix" and os.geteuid() == 0:
        yield None  # root ignores permissions
        return
    mode = stat.S_IMODE(os.stat(path).st_mode)
    os.chmod(path, 0o555)
    try:
        yield "permissions"
    finally:
        os.chmod(path, mode)
