"""How much disk a bake folder takes, for the panel (no bpy). A panel redraws often: the sum is kept until the
folder changes (a file added, removed or renamed changes the folder's modification time)."""

import os

_known: dict = {}


def folder_bytes(folder: str) -> int:
    """Bytes of the files directly in ``folder`` (0 when it does not exist)."""
    try:
        stamp = os.stat(folder).st_mtime_ns
    except OSError:
        return 0
    cached = _known.get(folder)
    if cached is not None and cached[0] == stamp:
        return cached[1]
    total = 0
    with os.scandir(folder) as entries:
        for entry in entries:
            try:
                if entry.is_file():
                    total += entry.stat().st_size
            except OSError:  # removed while we looked
                pass
    _known[folder] = (stamp, total)
    return total


def megabytes(size: int) -> str:
    """ "12.3 MB", "850 KB", "1.2 GB"."""
    if size >= 1e9:
        return f"{size / 1e9:.1f} GB"
    if size >= 1e6:
        return f"{size / 1e6:.1f} MB"
    return f"{size / 1e3:.0f} KB"
