"""When an Ignition Empty lights its emitters, from its Lit switch and its Lit At time, either of them
keyframed: the first of the bake's step times at which Lit is on and the time has reached Lit At (as Lit At
is then). The keyframes are evaluated over the bake's whole range as it starts, so the flame front is known
before the first step, the same in every farm part, every resume and the live preview.

    Lit At 2 s, not animated                → lit at 2 s exactly (as before it could be keyframed)
    Lit keyframed off → on at frame 48      → lit at frame 48's step
    Lit At keyframed 10 s → 1 s by frame 24 → lit at the step where the falling Lit At meets the time

Simulation time 0 is the frame before the bake's first (``bake.session``): step k is at k·dt, frame
first − 1 + k / steps per frame. A driver on either value is refused with a message (its value is known
only as each frame is evaluated, too late for the front).
"""

import numpy as np

from .animation import driven_paths, fcurves_of
from .problems import FireProblem

LIT_PATH = "fire.ignition.use_lit"
LIT_AT_PATH = "fire.ignition.lit_time"


def step_frames(scene, domain_settings) -> np.ndarray:
    """The scene frame (float) of every simulation step of the bake, step 0 (its start) included."""
    first, last = domain_settings.frame_range(scene)
    n = domain_settings.steps_per_frame
    steps = np.arange((last - first + 1) * n + 1)
    return first - 1 + steps / n


def _values(obj, path, frames, static) -> np.ndarray:
    curve = next((c for c in fcurves_of(obj) if c.data_path == path), None)
    if curve is None:
        return np.full(len(frames), float(static))
    return np.array([curve.evaluate(float(f)) for f in frames])


def ignition_lit_time(obj, scene, domain_settings, step_seconds: float) -> float | None:
    """When ``obj`` (an Ignition Empty) lights, in simulation seconds; None when it does not within the bake.
    Raises FireProblem for a driver on Lit or Lit At."""
    driven = driven_paths(obj) & {LIT_PATH, LIT_AT_PATH}
    if driven:
        raise FireProblem(
            f'The ignition "{obj.name}" has a driver on Lit or Lit At: the bake needs when it lights before it '
            f"starts. Keyframe them instead"
        )
    ignition = obj.fire.ignition
    frames = step_frames(scene, domain_settings)
    on = _values(obj, LIT_PATH, frames, ignition.use_lit) >= 0.5
    lit_at = _values(obj, LIT_AT_PATH, frames, ignition.lit_time)
    times = np.arange(len(frames)) * step_seconds
    # Reached: Lit At is at or before the step's time (a rounding's share of a step early counts).
    lit = np.flatnonzero(on & (lit_at <= times + 1e-6 * step_seconds))
    if lit.size == 0:
        return None
    k = int(lit[0])
    if k == 0:
        return float(lit_at[0])  # lit from the start, or before it (a negative Lit At: already spreading)
    if on[k - 1]:
        # Lit At was met between two steps: at its own time, not the step's (exact for a still Lit At).
        return float(min(max(lit_at[k], times[k - 1]), times[k]))
    return float(times[k])  # switched on at this step
