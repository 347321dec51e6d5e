"""An emitter's jet as the engine takes it (``core.jets.Jet``), read at every step: its animatable speeds, its
vector turned into the world's axes when it is in the object's (by the object's rotation now, not its scale),
in metres per second. Main thread only."""

import numpy as np

from ..core import FireSettingsError
from ..core.jets import Jet
from .meshes import matrix_array
from .problems import FireProblem, problem_from
from .units import SceneUnits


def emitter_jet(obj, units: SceneUnits) -> Jet | None:
    """The emitter's jet now, or None when it has none. Raises FireProblem."""
    settings = units.in_metres(obj.fire.emitter.jet)
    normal, motion = settings.normal_speed, settings.motion_factor
    velocity = np.array(settings.velocity, np.float64)
    if normal == 0 and motion == 0 and not velocity.any():
        return None
    if normal != 0 and obj.fire.emitter.emission == "VOLUME":
        raise FireProblem(
            f'"{obj.name}" blows its jet along its surface normal, but burns inside its volume, which has none: '
            f"set Emit From to Surface, or the jet's Along Normal to 0 and give it a Velocity instead"
        )
    if obj.fire.emitter.jet.space == "OBJECT" and velocity.any():
        turn = matrix_array(obj.matrix_world)[:3, :3]
        scale = np.linalg.norm(turn, axis=0)
        velocity = (turn / np.where(scale > 0, scale, 1.0)) @ velocity  # the rotation alone
    try:
        return Jet(normal_speed=normal, motion_factor=motion, velocity=tuple(velocity))
    except FireSettingsError as exc:
        raise problem_from(exc, f'The jet of "{obj.name}"') from None
