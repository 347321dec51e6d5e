"""Faults for the fault-injection tests: a tiny file system that fills up, a read-only folder.

Both use a real file system where the machine allows it (root, ``mount``): a tmpfs of a few pages, a
read-only bind mount. Without those rights the full disk falls back to a write hook (the test says which
it used) and a read-only folder to file permissions; root (as CI runs the tests, often in a container that
cannot mount) then meets them too, by giving up its override of file permissions while the folder is
read-only. ``FIRE_TEST_NO_MOUNT=1`` takes the fallbacks even where mounting works (to test them).
"""

import contextlib
import ctypes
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


# Linux capabilities (linux/capability.h) by which root ignores file permissions: writing and reading any file,
# searching any folder.
_CAP_DAC_OVERRIDE, _CAP_DAC_READ_SEARCH = 1, 2
_CAPABILITY_VERSION_3 = 0x20080522


class _CapabilityHeader(ctypes.Structure):
    _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]


class _CapabilitySets(ctypes.Structure):
    _fields_ = [("effective", ctypes.c_uint32), ("permitted", ctypes.c_uint32), ("inheritable", ctypes.c_uint32)]


def _capability_call(libc, name, header, sets):
    if getattr(libc, name)(ctypes.byref(header), sets) != 0:
        errno = ctypes.get_errno()
        raise OSError(errno, f"{name}: {os.strerror(errno)}")


@contextlib.contextmanager
def _without_permission_override():
    """Root meets file permissions as their owner does while the block runs: CAP_DAC_OVERRIDE and
    CAP_DAC_READ_SEARCH leave this thread's effective capabilities (threads started in the block inherit
    that; a program it starts gets root's again). They stay permitted, so they come back afterwards."""
    libc = ctypes.CDLL(None, use_errno=True)
    header = _CapabilityHeader(_CAPABILITY_VERSION_3, 0)  # pid 0: this thread
    sets = (_CapabilitySets * 2)()  # capabilities 0–31, 32–63
    _capability_call(libc, "capget", header, sets)
    had = sets[0].effective
    sets[0].effective = had & ~(1 << _CAP_DAC_OVERRIDE | 1 << _CAP_DAC_READ_SEARCH)
    _capability_call(libc, "capset", header, sets)
    try:
        yield
    finally:
        sets[0].effective = had
        _capability_call(libc, "capset", header, sets)


@contextlib.contextmanager
def read_only(path):
    """Make the folder ``path`` read-only (its files cannot be added, changed or deleted) while the block
    runs: a read-only bind mount where root can mount, else permissions (root giving up its override of
    them meanwhile). Yields how: "mount" or "permissions"."""
    path = str(path)
    if _can_mount() and _run("mount", "--bind", path, path):
        if _run("mount", "-o", "remount,bind,ro", path):
            try:
                yield "mount"
            finally:
                _unmount(path)
            return
        _unmount(path)
    mode = stat.S_IMODE(os.stat(path).st_mode)
    os.chmod(path, 0o555)
    try:
        if os.geteuid() == 0:
            with _without_permission_override():
                yield "permissions"
        else:
            yield "permissions"
    finally:
        os.chmod(path, mode)
