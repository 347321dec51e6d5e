"""Fingerprints of what the engine reads (no bpy): the one hashing scheme of the Blender layer.

A bake's folder is claimed by the digest of everything its simulation starts from; the live preview keeps a
digest of each frame's step input to know when a cached frame is stale, and of the scene's structure to know
when to build its engine anew. Equal digests mean equal inputs: arrays count by dtype, shape and bytes,
settings by their (dataclass) repr.
"""

from __future__ import annotations

import hashlib

import numpy as np


class Digest:
    def __init__(self):
        self._hash = hashlib.blake2b(digest_size=16)

    def add(self, label: str, value) -> Digest:
        self._hash.update(label.encode())
        if isinstance(value, np.ndarray):
            array = np.ascontiguousarray(value)
            self._hash.update(repr((array.dtype.str, array.shape)).encode())
            self._hash.update(array.tobytes())
        elif isinstance(value, (list, tuple)) and any(isinstance(v, np.ndarray) for v in value):
            for index, item in enumerate(value):
                self.add(f"{label}[{index}]", item)
        else:
            self._hash.update(repr(value).encode())
        return self

    def digest(self) -> bytes:
        return self._hash.digest()

    def hexdigest(self) -> str:
        return self._hash.hexdigest()
