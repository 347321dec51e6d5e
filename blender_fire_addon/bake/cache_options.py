"""What a bake writes to disk besides what it must: precision, grids and state files (no bpy).

The domain's *Cache* settings become one ``CacheOptions``; the bake's worker asks it which grids to write and
whether a frame keeps its state file. OpenVDB's compression is not among the options: the ``openvdb`` module
Blender bundles writes every grid Blosc-compressed (active values only) and its ``write`` takes no
compression setting, so only what goes into the file can be chosen. It compresses each leaf node (8³ voxels)
alone and gains next to nothing on a fog's half floats, whose low bytes are noise; the Compact precision
rounds the flame so that those bytes are zero, and Blosc removes them.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..core.grid import GRID_NAMES
from ..scene.problems import FireProblem

REQUIRED_GRID = "flame"
"""The young, glowing gas: always written (the fire material makes it emit)."""
OPTIONAL_GRIDS = ("density", "temperature", "velocity")
"""Grids the artist may leave out, by the engine's names (``vdb_io.FILE_GRID_NAMES``: the engine's ``density``, all
of the fire's gas, is the file's ``heat``). Smoke is written whenever the fire smokes."""

PRECISION_COMPACT, PRECISION_HALF, PRECISION_FULL = "COMPACT", "HALF", "FULL"
PRECISIONS = (PRECISION_COMPACT, PRECISION_HALF, PRECISION_FULL)
COMPACT_FLAME_BITS = 3
"""Significant bits of the flame's values at the Compact precision: steps of a quarter of the value's octave
(≤ 11 % off a value), which leaves the half floats' low byte zero and so halves the flame grid's bytes on disk.
Rendered in Cycles beside Half, the difference is below the noise of a change of seed where a voxel covers a
pixel or two (bench/bench_cache_size.py --renders); a close-up where one covers several shows a faint texture
in the brightest gas."""

DEFAULT_CLIP = 0.02
"""The flame at which the fire material's colour ramp starts (``content.material.FLAME_RANGE``). The voxels under
it, a fringe a voxel or two deep round the flames, only glow dark red and dim what is behind them a little:
rendered in Cycles beside a bake at 0.01, the difference is below the noise of a change of seed, at the stage's
framing and three times closer alike (bench/bench_cache_size.py --renders), and the files are a tenth smaller."""

STATE_EVERY_FRAME, STATE_EVERY_N, STATE_LAST = "EVERY_FRAME", "EVERY_N", "LAST"
STATE_MODES = (STATE_EVERY_FRAME, STATE_EVERY_N, STATE_LAST)


@dataclass(frozen=True)
class CacheOptions:
    half_float: bool = True
    """Float grids stored as 16-bit halves (Mantaflow's default precision too): half the bytes."""
    flame_bits: int | None = COMPACT_FLAME_BITS
    """Significant bits the flame grid's values keep (``vdb_io.round_to_bits``); None: all the precision holds."""
    grids: tuple = ("flame", "temperature", "velocity")
    """The grids written (engine names), in the engine's order; ``flame`` always among them."""
    clip: float = DEFAULT_CLIP
    """Voxels whose density is below it are left out of every grid (empty space, as Mantaflow's Clip), and
    voxels whose flame is below it out of the flame grid."""
    state_mode: str = STATE_LAST
    state_interval: int = 10
    """With ``STATE_EVERY_N``: frames ``first + N − 1``, ``first + 2N − 1``, … keep their state."""

    def __post_init__(self):
        unknown = [name for name in self.grids if name not in GRID_NAMES]
        if unknown:
            raise FireProblem(f"Unknown cache grid {unknown[0]!r}: the grids are {', '.join(GRID_NAMES)}")
        if REQUIRED_GRID not in self.grids:
            raise FireProblem("The cache must hold the flame grid: the fire's material reads it")
        if self.flame_bits is not None and not 1 <= self.flame_bits <= 23:
            raise FireProblem(f"The flame's significant bits must be between 1 and 23, got {self.flame_bits}")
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
    def of_domain(cls, settings, motion_blur: bool = False, temperature: bool = False) -> CacheOptions:
        """The options a domain's settings (``Object.fire.domain``) ask for; besides the grids ticked, the
        velocity grid when the scene renders with ``motion_blur`` (the biggest grid: three values a voxel, and
        only motion blur reads it) and the temperature grid when the domain's material reads it
        (``temperature``: ``content.material.reads_temperature``, e.g. a candle's blue base). Neither is written
        by default: nothing reads them in a new fire material."""
        optional = (
            {name.lower() for name in settings.cache_grids}
            | ({"velocity"} if motion_blur else set())
            | ({"temperature"} if temperature else set())
        )
        precision = settings.cache_precision
        if precision not in PRECISIONS:
            raise FireProblem(f"Unknown cache precision {precision!r}: one of {', '.join(PRECISIONS)}")
        return cls.with_grids(
            optional,
            half_float=precision != PRECISION_FULL,
            flame_bits=COMPACT_FLAME_BITS if precision == PRECISION_COMPACT else None,
            clip=float(settings.cache_clip),
            state_mode=settings.state_files,
            state_interval=int(settings.state_interval),
        )

    def keeps_state(self, frame: int, first_frame: int, last_frame: int) -> bool:
        """Whether ``frame``'s state file stays on disk once the bake has gone past it. The newest frame's
        state is always written (a cancelled bake resumes from it); with ``STATE_LAST`` it is removed when the
        next frame's is written, with ``STATE_EVERY_N`` unless the frame is on the interval or the last one."""
        if self.state_mode == STATE_EVERY_FRAME or frame >= last_frame:
            return True
        if self.state_mode == STATE_EVERY_N:
            return (frame - first_frame + 1) % self.state_interval == 0
        return False
