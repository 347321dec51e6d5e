"""The size a bake burned at, and the size it is shown at (no bpy: the command-line bake and the tests use it).

A bake's files are in its domain's space (bake/vdb_io.py, bake/ember_points.py): the domain's world matrix in
metres at the bake, B, turns them into metres; its light tables are in world metres. Loaded into a scene whose
unit scale differs from the bake's (or onto a domain scaled since), the domain's matrix in metres is now C ≠ B:
shown as they are, the files would make a fire of another size in metres than the one that burned, while the
lights, turned into the scene's units, would stand elsewhere.

So the bake's marker records its size (``record``: the scene's metres per unit, B, and the fire's k), and
loading shows it at the size in metres it burned at: the domain's Volume and Embers ``shown_scale`` times
their files' size about the domain's origin, s = ∛(|det B₃| / |det C₃|) (the domain's volume in m³ then over
now: a uniform factor, so the fire keeps its upright shape in the domain's frame), and the lights where they
light that fire (``light_positions``). A marker without a usable record of the size is not shown
(``BakedSize.of_marker`` is None).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SAME_SIZE = 1e-6
"""Relative difference below which a bake is shown at its files' size (rounding in the matrices)."""


def record(metres_per_unit: float, domain_matrix, fire_scale: float) -> dict:
    """The marker's fields for a bake made at ``metres_per_unit`` (the scene's unit scale) on a domain whose world
    matrix in metres is ``domain_matrix`` (4×4: the files' space), of a fire ``fire_scale`` times the
    reference (FireSizeSettings)."""
    return {
        "metres_per_unit": float(metres_per_unit),
        "domain_matrix": np.asarray(domain_matrix, np.float64).reshape(4, 4).tolist(),
        "fire_scale": float(fire_scale),
    }


def _positive(value) -> float | None:
    return (
        float(value)
        if isinstance(value, (int, float)) and not isinstance(value, bool) and np.isfinite(value) and value > 0
        else None
    )


def _affine(value) -> np.ndarray | None:
    try:
        m = np.asarray(value, np.float64)
    except (TypeError, ValueError):
        return None
    if (
        m.shape != (4, 4)
        or not np.all(np.isfinite(m))
        or not np.allclose(m[3], (0, 0, 0, 1))
        or abs(np.linalg.det(m[:3, :3])) < 1e-300
    ):
        return None
    return m


@dataclass(frozen=True)
class BakedSize:
    """What a bake's marker says of its size (``record``)."""

    metres_per_unit: float
    domain_matrix: np.ndarray  # (4, 4) the domain's world matrix in metres at the bake
    fire_scale: float

    @classmethod
    def of_marker(cls, marker: dict) -> BakedSize | None:
        """The size ``marker`` records; None when it records none, or one that cannot be used (a damaged marker)."""
        marker = marker or {}
        fields = (
            _positive(marker.get("metres_per_unit")),
            _affine(marker.get("domain_matrix")),
            _positive(marker.get("fire_scale")),
        )
        return None if any(field is None for field in fields) else cls(*fields)

    def shown_scale(self, domain_matrix_now) -> float:
        """How many times its files' size the bake is shown on a domain whose world matrix in metres is now
        ``domain_matrix_now``, to keep the size in metres it burned at (module docstring)."""
        now = np.asarray(domain_matrix_now, np.float64)
        scale = float(np.cbrt(abs(np.linalg.det(self.domain_matrix[:3, :3])) / abs(np.linalg.det(now[:3, :3]))))
        return 1.0 if abs(scale - 1.0) < SAME_SIZE else scale

    def light_positions(self, positions, domain_matrix_now, shown_scale: float) -> np.ndarray:
        """Light positions (…, 3), world metres as the bake wrote them → world metres now, where they light the
        fire shown ``shown_scale`` times its files' size on the domain whose matrix in metres is now
        ``domain_matrix_now``: into the domain's space at the bake, scaled about its origin, out through its
        matrix now (as they were when nothing changed)."""
        positions = np.asarray(positions, np.float64)
        now = np.asarray(domain_matrix_now, np.float64)
        if shown_scale == 1.0 and np.allclose(now, self.domain_matrix, rtol=1e-12, atol=1e-12):
            return positions
        then = np.linalg.inv(self.domain_matrix)
        local = (positions @ then[:3, :3].T + then[:3, 3]) * shown_scale
        return local @ now[:3, :3].T + now[:3, 3]
