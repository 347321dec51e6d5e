"""What a bake writes to disk besides what it must: precision, grids and state files (no bpy).

The domain's *Cache* settings become one ``CacheOptions``; the bake's worker asks it which grids to write and
whether a frame keeps its state file. OpenVDB's compression is not among the options: the ``openvdb`` module
Blender bundles writes every grid Blosc-compressed (active values only) and its ``write`` takes no
compression setting, so only what goes into the file can be chosen.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..core.density import GRID_NAMES
from ..scene.problems import FireProblem

REQUIRED_GRID = "flame"
"""The young, glowing gas: always written (the fire material makes it emit)."""
OPTIONAL_GRIDS = ("density", "temperature", "velocity")
"""Grids the artist may leave out, by the engine's names (``vdb_io.FILE_GRID_NAMES``: the engine's ``density``, all
of the fire's gas, is the file's ``heat``). Smoke is written whenever the fire smokes."""

STATE_EVERY_FRAME, STATE_EVERY_N, STATE_LAST = "EVERY_FRAME", "EVERY_N", "LAST"
STATE_MODES = (STATE_EVERY_FRAME, STATE_EVERY_N, STATE_LAST)


@dataclass(frozen=True)
class CacheOptions:
    half_float: bool = True
    """Float grids stored as 16-bit halves (Mantaflow's default precision too): half the bytes."""
    grids: tuple = ("flame", "temperature", "velocity")
    """The grids written (engine names), in the engine's order; ``flame`` always among them."""
    clip: float = 0.01
    """Voxels whose density is below it are left out of every grid (empty space, as Mantaflow's Clip). The
    default is a quarter of the fire material's threshold (0.04), below which nothing renders."""
    state_mode: str = STATE_LAST
    state_interval: int = 10
    """With ``STATE_EVERY_N``: frames ``first + N − 1``, ``first + 2N − 1``, … keep their state."""

    def __post_init__(self):
        unknown = [name for name in self.grids if name not in GRID_NAMES]
        if unknown:
            raise FireProblem(f"Unknown cache grid {unknown[0]!r}: the grids are {', '.join(GRID_NAMES)}")
        if REQUIRED_GRID not in self.grids:
            raise FireProblem("The cache must hold the flame grid: the fire's material reads it")
        if not 0.0 <= self.clip < 1.0:
            raise FireProblem(f"Cache Clip must be between 0 and 1, got {self.clip:g}")
        if self.state_mode not in STATE_MODES:
            raise FireProblem(f"Unknown state file mode {self.state_mode!r}: one of {', '.join(STATE_MODES)}")
        if self.state_interval < 1:
            raise FireProblem(f"State files every N frames needs N ≥ 1, got {self.state_interval}")

    @classmethod
    def with_grids(cls, optional, **fields) -> CacheOptions:
        """Options writing the flame and the ``optional`` grids (any of ``OPTIONAL_GRIDS``), in file order."""
        chosen = set(optional) | {REQUIRED_GRID}
        return cls(grids=tuple(name for name in GRID_NAMES if name in chosen), **fields)

    @classmethod
    def of_domain(cls, settings, motion_blur: bool = False) -> CacheOptions:
        """The options a domain's settings (``Object.fire.domain``) ask for; the velocity grid also when the
        scene renders with ``motion_blur`` (the velocity grid is the biggest: three values a voxel, and only
        motion blur reads it, so it is not written by default)."""
        optional = {name.lower() for name in settings.cache_grids} | ({"velocity"} if motion_blur else set())
        return cls.with_grids(optional,
                              half_float=settings.cache_precision == "HALF", clip=float(settings.cache_clip),
                              state_mode=settings.state_files, state_interval=int(settings.state_interval))

    def keeps_state(self, frame: int, first_frame: int, last_frame: int) -> bool:
        """Whether ``frame``'s state file stays on disk once the bake has gone past it. The newest frame's
        state is always written (a cancelled bake resumes from it); with ``STATE_LAST`` it is removed when the
        next frame's is written, with ``STATE_EVERY_N`` unless the frame is on the interval or the last one."""
        if self.state_mode == STATE_EVERY_FRAME or frame >= last_frame:
            return True
        if self.state_mode == STATE_EVERY_N:
            return (frame - first_frame + 1) % self.state_interval == 0
        return False
