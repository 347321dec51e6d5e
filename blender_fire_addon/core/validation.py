"""Parameter checks shared by every settings class: one clear error per bad value."""

from __future__ import annotations

import math

import numpy as np


class FireSettingsError(ValueError):
    """A parameter is outside its allowed range. The message names the parameter and the range."""


class MeshError(FireSettingsError):
    """A source's mesh cannot burn: no vertices, no triangles, no area, or broken indices."""


class NoInsideError(MeshError):
    """A volume source's mesh encloses nothing: it is open, or flat."""


class ScaledSettingsError(FireSettingsError):
    """A setting, valid as given, leaves its range once scaled to the fire's size (fire_size.scaled_settings).
    ``group`` and ``name`` say which (``FireSettings.<group>.<name>``), ``value`` what it was, ``scaled`` what it
    became, ``scale`` the fire's k."""

    def __init__(self, message: str, group: str, name: str, value, scaled, scale: float):
        super().__init__(message)
        self.group, self.name, self.value, self.scaled, self.scale = group, name, value, scaled, scale


class StateError(FireSettingsError):
    """A saved simulation state does not fit the simulation it is loaded into."""


def state_array(state: dict, key: str, dtype, shape: tuple, sizes: dict) -> np.ndarray:
    """``state[key]`` as a new array of ``dtype`` (bool, an integer or a float type) whose shape is ``shape``:
    an int is a fixed length, a str names a length shared by several arrays (the first array with it sets it,
    in ``sizes``). Floats must be finite. Raises StateError naming the array."""
    if key not in state:
        raise StateError(f"the saved state has no {key}")
    try:
        array = np.asarray(state[key])
    except (TypeError, ValueError) as exc:
        raise StateError(f"{key} in the saved state is not an array: {exc}") from None
    wanted = tuple(sizes.get(n, n) if isinstance(n, str) else n for n in shape)
    if array.ndim != len(shape) or any(isinstance(w, int) and n != w for n, w in zip(array.shape, wanted)):
        raise StateError(
            f"{key} in the saved state has shape {array.shape}, expected ({', '.join(str(w) for w in wanted)})"
        )
    for n, name in zip(array.shape, shape):
        if isinstance(name, str):
            sizes.setdefault(name, n)
    kind = np.dtype(dtype).kind
    allowed = {"b": "b", "i": "iu", "u": "iu", "f": "fiu"}[kind]
    if array.dtype.kind not in allowed:
        raise StateError(f"{key} in the saved state holds {array.dtype} values, expected {np.dtype(dtype)}")
    if kind == "f" and not np.all(np.isfinite(array)):
        raise StateError(f"{key} in the saved state holds values that are not finite")
    return np.array(array, dtype=dtype)


def check_mesh(vertices, triangles, name: str, error: type[FireSettingsError] = FireSettingsError):
    """(V, 3) float64 vertices and (T, 3) int64 triangles, or ``error`` naming what is wrong."""
    v = np.asarray(vertices, dtype=float)
    t = np.asarray(triangles)
    if v.ndim != 2 or v.shape[1] != 3 or v.shape[0] == 0:
        raise error(f"{name} vertices must be a non-empty (N, 3) array, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise error(f"{name} vertices hold NaN or infinite coordinates")
    if t.ndim != 2 or t.shape[1] != 3 or t.shape[0] == 0:
        raise error(f"{name} must have at least one triangle ((T, 3) indices), got shape {t.shape}")
    if not np.issubdtype(t.dtype, np.integer):
        raise error(f"{name} triangles must be integer vertex indices")
    if t.min() < 0 or t.max() >= v.shape[0]:
        raise error(f"{name} triangle indices must be in [0, {v.shape[0] - 1}]")
    return v, t.astype(np.int64)


def _is_finite_number(value) -> bool:
    try:
        return math.isfinite(float(value))
    except (TypeError, ValueError):
        return False


def check_number(name: str, value, *, low=None, high=None, low_open=False, integer=False) -> float:
    """Return ``value`` as float (or int) if it is finite and inside [low, high] (or (low, high])."""
    if integer:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            if not (_is_finite_number(value) and float(value).is_integer()):
                raise FireSettingsError(
                    f"{name} must be a whole number{_range_text(low, high, low_open)}, got {value!r}"
                )
        value = int(value)
    elif not _is_finite_number(value):
        raise FireSettingsError(f"{name} must be a finite number{_range_text(low, high, low_open)}, got {value!r}")
    else:
        value = float(value)
    if low is not None and (value < low or (low_open and value == low)):
        raise FireSettingsError(f"{name} must be{_range_text(low, high, low_open)}, got {value!r}")
    if high is not None and value > high:
        raise FireSettingsError(f"{name} must be{_range_text(low, high, low_open)}, got {value!r}")
    return value


def check_range(name: str, pair, *, low=None, high=None, low_open=False, integer=False) -> tuple:
    """A (min, max) pair: both ends valid numbers and min <= max."""
    try:
        lo, hi = pair
    except (TypeError, ValueError):
        raise FireSettingsError(f"{name} must be a (min, max) pair, got {pair!r}") from None
    lo = check_number(f"{name} min", lo, low=low, high=high, low_open=low_open, integer=integer)
    hi = check_number(f"{name} max", hi, low=low, high=high, low_open=low_open, integer=integer)
    if lo > hi:
        raise FireSettingsError(f"{name} min must not exceed its max, got ({lo!r}, {hi!r})")
    return (lo, hi)


def check_vector(name: str, value, size: int = 3) -> tuple:
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise FireSettingsError(f"{name} must be {size} finite numbers, got {value!r}") from None
    if arr.size != size or not np.all(np.isfinite(arr)):
        raise FireSettingsError(f"{name} must be {size} finite numbers, got {value!r}")
    return tuple(float(v) for v in arr)


def check_choice(name: str, value, choices) -> str:
    if value not in choices:
        raise FireSettingsError(f"{name} must be one of {', '.join(map(str, choices))}, got {value!r}")
    return value


def _range_text(low, high, low_open) -> str:
    if low is None and high is None:
        return ""
    if high is None:
        return f" {'>' if low_open else '>='} {low}"
    if low is None:
        return f" <= {high}"
    return f" in {'(' if low_open else '['}{low}, {high}]"
