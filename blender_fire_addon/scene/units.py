"""Scene units and metres: the one conversion between what Blender stores and what the engine reads.

The engine works in metres (m, m/s, m/s², watts). Blender stores lengths in its own units and shows them
times the scene's *Unit Scale* (metres per Blender unit; 1 when the unit system is None, as Blender does):
a property with ``unit="LENGTH"``, ``"VELOCITY"`` or ``"ACCELERATION"`` stores scene units (per second, per
second²) and shows metres. So, with ``units = SceneUnits.of(scene)``:

* the scene reader hands the engine metres: points and matrices through ``points_to_metres`` and
  ``matrix_to_metres``, a property group's values through ``in_metres(group)`` (its LENGTH, VELOCITY and
  ACCELERATION properties scaled, the rest as stored);
* what goes back into the scene is turned into scene units: light positions and sizes
  (``length_to_scene``) and light power (``power_to_scene``): a point light's watts light a surface d units
  away as W / d², d in Blender units, so a fire s times smaller in units needs 1 / s² the stored watts to
  light its set as brightly (Blender shows the stored value);
* settings written in metres (the engine's defaults, settings presets) become scene units with
  ``group_to_scene``; a saved preset writes its values back in metres (``content.settings_presets.write_preset``).

Values named per m² or m³ (glimmer and vortex rates) and "at 1 m" (the puffing frequency) are metres by
name and are never converted; nor are temperatures, times, counts and fractions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SCALED_UNITS = frozenset({"LENGTH", "VELOCITY", "ACCELERATION"})
"""The property units Blender shows times the unit scale (and so stores in scene units)."""


def metres_per_unit(scene) -> float:
    """Metres in one Blender unit: the scene's Unit Scale, or 1 when the unit system is None (Blender then
    ignores the scale too)."""
    units = scene.unit_settings
    return 1.0 if units.system == "NONE" else float(units.scale_length)


def is_scaled(group, name: str) -> bool:
    """Whether property ``name`` of ``group`` is stored in scene units (a length, velocity or acceleration)."""
    prop = group.bl_rna.properties[name]
    return prop.type == "FLOAT" and prop.unit in SCALED_UNITS


def _scaled(value, factor: float):
    if isinstance(value, float):
        return value * factor
    return tuple(v * factor for v in value)


class InMetres:
    """Read-only view of a property group with its scene-unit values in metres (``SceneUnits.in_metres``)."""

    __slots__ = ("_group", "_factor")

    def __init__(self, group, factor: float):
        self._group = group
        self._factor = factor

    def __getattr__(self, name):
        value = getattr(self._group, name)
        if self._factor != 1.0 and is_scaled(self._group, name):
            return _scaled(value, self._factor)
        return value


@dataclass(frozen=True)
class SceneUnits:
    metres: float = 1.0
    """Metres per Blender unit."""

    def __post_init__(self):
        if not (np.isfinite(self.metres) and self.metres > 0):
            raise ValueError(f"metres per unit must be a positive number, got {self.metres!r}")

    @classmethod
    def of(cls, scene) -> SceneUnits:
        return cls(metres_per_unit(scene))

    # ------------------------------------------------------------------ into the engine
    def points_to_metres(self, points) -> np.ndarray:
        """(…, 3) world points in scene units → metres."""
        return np.asarray(points, np.float64) * self.metres

    def matrix_to_metres(self, matrix) -> np.ndarray:
        """A 4×4 world matrix (column vectors) whose output is scene units → one whose output is metres
        (its input space, e.g. an object's local space, stays as it was)."""
        m = np.array(matrix, dtype=np.float64)
        m[:3] *= self.metres
        return m

    def to_metres(self, value):
        """A length, velocity or acceleration (a number or a vector) in scene units → metres."""
        return _scaled(float(value) if np.isscalar(value) else value, self.metres)

    def in_metres(self, group) -> InMetres:
        return InMetres(group, self.metres)

    # ------------------------------------------------------------------ back into the scene
    def points_to_scene(self, points) -> np.ndarray:
        return np.asarray(points, np.float64) / self.metres

    def length_to_scene(self, metres: float) -> float:
        return metres / self.metres

    def power_to_scene(self, watts):
        """A point light's watts for a fire measured in metres → the light's stored watts in this scene."""
        return np.asarray(watts, np.float64) / self.metres**2

    # ------------------------------------------------------------------ settings written in metres
    def group_to_scene(self, group, recursive: bool = True):
        """Turn a property group's lengths, velocities and accelerations from metres into scene units (the
        group's values were written in metres: defaults, a settings preset)."""
        _rescale(group, 1.0 / self.metres, recursive)


METRES = SceneUnits(1.0)
"""A scene whose Blender unit is a metre."""


def _rescale(group, factor: float, recursive: bool):
    if factor == 1.0:
        return
    for prop in group.bl_rna.properties:
        name = prop.identifier
        if name == "rna_type" or prop.is_readonly and prop.type != "POINTER":
            continue
        if prop.type == "POINTER":
            value = getattr(group, name)
            if recursive and value is not None and not hasattr(value, "users"):  # a sub-group, not an ID
                _rescale(value, factor, recursive)
        elif prop.type == "FLOAT" and prop.unit in SCALED_UNITS:
            setattr(group, name, _scaled(getattr(group, name), factor))
