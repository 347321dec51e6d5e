"""A .vdb file's structure checked before OpenVDB reads it (no bpy, no OpenVDB).

OpenVDB trusts the lengths a file gives: a file truncated to a few hundred bytes made it allocate until the
machine ran out of memory (24 GB). ``structure_problem`` walks what OpenVDB reads first — the header, the file's
metadata and every grid's descriptor with the byte offsets of its data — reading at most MAX_HEADER_BYTES, and
refuses a file whose strings, metadata or grids reach past its end. Only a file that passes is handed to OpenVDB
(whose own checks then catch damage inside a grid's values).

The layout (OpenVDB's io/File.cc, io/GridDescriptor.cc; little-endian): int64 magic, uint32 file version, uint32
library major and minor, char "has grid offsets", a 36-character UUID, the file's metadata (int32 count; per entry
a name and a type string, then uint32 size and the value's bytes), int32 grid count and, per grid, its name, type
and instance parent strings (uint32 length + characters) and three int64 offsets: where the grid, its data and its
end are. The next grid's descriptor starts at its end.
"""

import os
import struct

MAGIC = 0x56444220
OLDEST_VERSION = 222  # OpenVDB 3 and later; the bundled module writes 224 and above
NEWEST_VERSION = 1000
MAX_HEADER_BYTES = 1 << 20
"""A descriptor region longer than this is no frame file (the extension's hold a few hundred bytes)."""
MAX_ENTRIES = 10_000
"""Metadata entries or grids in one file: a damaged count is far beyond this."""


class _Truncated(Exception):
    pass


class _Reader:
    def __init__(self, handle, size: int):
        self.handle, self.size = handle, size
        self.read_so_far = 0

    @property
    def position(self) -> int:
        return self.handle.tell()

    def take(self, count: int) -> bytes:
        if count < 0 or self.position + count > self.size or self.read_so_far + count > MAX_HEADER_BYTES:
            raise _Truncated
        self.read_so_far += count
        return self.handle.read(count)

    def unpack(self, layout: str):
        return struct.unpack("<" + layout, self.take(struct.calcsize("<" + layout)))[0]

    def string(self) -> bytes:
        return self.take(self.unpack("I"))

    def seek(self, position: int):
        self.handle.seek(position)


def structure_problem(path: str) -> str | None:
    """Why ``path`` is no whole .vdb file, in a few words ("it ends inside its header", "grid 1 reaches past the
    end of the file"), or None when its structure is sound. Raises OSError when it cannot be opened."""
    size = os.path.getsize(path)
    with open(path, "rb") as handle:
        reader = _Reader(handle, size)
        try:
            if reader.unpack("q") != MAGIC:
                return "it is not an OpenVDB file"
            version = reader.unpack("I")
            if not OLDEST_VERSION <= version <= NEWEST_VERSION:
                return f"its file version {version} is not one OpenVDB writes"
            reader.take(8)  # the library's version
            has_offsets = reader.take(1) != b"\x00"
            reader.take(36)  # the UUID
            entries = reader.unpack("i")
            if not 0 <= entries <= MAX_ENTRIES:
                return f"its metadata count {entries} is damaged"
            for _ in range(entries):
                reader.string(), reader.string(), reader.string()  # name, type, value
            grids = reader.unpack("i")
        except _Truncated:
            return f"it ends inside its header ({size} bytes)"
        if not 0 <= grids <= MAX_ENTRIES:
            return f"its grid count {grids} is damaged"
        if not has_offsets:
            return "it has no grid offsets (not a file this extension writes)"
        for index in range(1, grids + 1):
            try:
                reader.string(), reader.string(), reader.string()  # name, type, instance parent
                start, data, end = reader.unpack("q"), reader.unpack("q"), reader.unpack("q")
            except _Truncated:
                return f"it ends inside the description of grid {index} ({size} bytes)"
            if not reader.position <= start <= data <= end:
                return f"the offsets of grid {index} are damaged"
            if end > size:
                return f"grid {index} reaches past the end of the file ({end} of {size} bytes)"
            reader.seek(end)
    return None
