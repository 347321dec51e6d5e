"""Simulation states of the live preview, by frame, within a memory budget (no bpy).

The preview keeps the engine's state after each frame it showed, so that going back re-simulates from the
nearest earlier state instead of from the start. When the states outgrow the budget, the cache thins
itself out evenly: it drops the state whose neighbours are closest together, so the frames still cached
stay spread over the timeline and no frame is ever far from a state to re-simulate from.

Arrays that do not change from one state to the next (the vertices of a mesh that does not move) are
stored once and shared, so a still emitter costs its memory once, not once per frame.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np

SHARE_MIN_BYTES = 4096
"""Arrays at least this large are compared with the neighbouring state's and shared when equal; smaller
ones are cheaper to copy than to compare."""


@dataclass
class CachedState:
    state: dict  # Simulation.state_dict(), arrays owned (or shared) by the cache
    digest: bytes  # fingerprint of the scene inputs the frame was simulated with
    exact: bool  # stepped one frame at a time from the start, each frame with its own inputs


class StateCache:
    def __init__(self, max_bytes: int, first_frame: int):
        """``first_frame``: the frame before the simulation's first, whose state (empty) never needs caching;
        it bounds the gap left by evicting the earliest state."""
        self.max_bytes = int(max_bytes)
        self.first_frame = int(first_frame)
        self._entries: dict[int, CachedState] = {}
        self._frames: list[int] = []  # sorted
        self._arrays: dict[int, list] = {}  # id(array) -> [array, reference count]
        self.nbytes = 0

    def __len__(self):
        return len(self._frames)

    def __contains__(self, frame):
        return frame in self._entries

    @property
    def frames(self) -> list[int]:
        return list(self._frames)

    def get(self, frame: int) -> CachedState | None:
        return self._entries.get(frame)

    def nearest_before(self, frame: int) -> int | None:
        """The latest cached frame before ``frame``, or None."""
        i = bisect.bisect_left(self._frames, frame)
        return self._frames[i - 1] if i else None

    def store(self, frame: int, state: dict, *, digest: bytes, exact: bool):
        """Keep a copy of ``state`` for ``frame`` (replacing one stored before), then evict to the budget."""
        if frame in self._entries:
            self._remove(frame)
        neighbour = self._entries.get(self.nearest_before(frame))
        owned = {}
        for key, value in state.items():
            array = np.asarray(value)
            shared = None
            if neighbour is not None and array.nbytes >= SHARE_MIN_BYTES:
                other = neighbour.state.get(key)
                if (
                    other is not None
                    and other.shape == array.shape
                    and other.dtype == array.dtype
                    and np.array_equal(other, array)
                ):
                    shared = other
            if shared is None:
                shared = array.copy()
                shared.flags.writeable = False  # restored states may alias it: a write would corrupt the cache
            owned[key] = shared
            self._reference(shared)
        self._entries[frame] = CachedState(owned, digest, exact)
        bisect.insort(self._frames, frame)
        self._evict(keep=frame)

    def clear(self):
        self._entries.clear()
        self._frames.clear()
        self._arrays.clear()
        self.nbytes = 0

    def set_max_bytes(self, max_bytes: int):
        self.max_bytes = int(max_bytes)
        self._evict(keep=None)

    # ------------------------------------------------------------------ bookkeeping
    def _reference(self, array):
        entry = self._arrays.get(id(array))
        if entry is None:
            self._arrays[id(array)] = [array, 1]
            self.nbytes += array.nbytes
        else:
            entry[1] += 1

    def _release(self, array):
        entry = self._arrays[id(array)]
        entry[1] -= 1
        if entry[1] == 0:
            del self._arrays[id(array)]
            self.nbytes -= array.nbytes

    def _remove(self, frame):
        for array in self._entries.pop(frame).state.values():
            self._release(array)
        del self._frames[bisect.bisect_left(self._frames, frame)]

    def _evict(self, keep):
        """Drop states until the cache fits its budget: each time the one whose removal leaves the smallest
        gap between cached frames (the latest never, while others remain: playback goes on from there),
        approximate states before exact ones at equal gaps. ``keep`` (the state just stored) goes last."""
        while self.nbytes > self.max_bytes and self._frames:
            candidates = [f for f in self._frames if f != keep] if len(self._frames) > 1 else list(self._frames)
            if len(candidates) > 1 and candidates[-1] == self._frames[-1]:
                candidates = candidates[:-1]
            frames = np.array(self._frames)
            index = np.searchsorted(frames, candidates)
            before = np.where(index > 0, frames[np.maximum(index - 1, 0)], self.first_frame)
            after = np.where(
                index + 1 < len(frames), frames[np.minimum(index + 1, len(frames) - 1)], np.iinfo(np.int64).max // 2
            )
            gaps = after - before
            exact = np.array([self._entries[f].exact for f in candidates])
            victim = candidates[int(np.lexsort((candidates, exact, gaps))[0])]
            self._remove(victim)
