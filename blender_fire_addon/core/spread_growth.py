"""A flame front that speeds up as its flames grow (fire-facts, "Flame spread": spread "accelerates as the
flame lengthens").

Concurrent flame spread runs at the length the flame heats ahead of the burning region over the time the
fuel there takes to ignite, v = δ_f / t_ig (Quintiere, *Fundamentals of Fire Phenomena*, upward spread;
Fernandez-Pello's reviews). A wall's flame grows with the burning region below it (its height in
proportion to the burning length, Quintiere's linear wall-flame model), so the speed grows in proportion to
the distance ``d`` the front has run, until the flame is as tall as it gets:

    v(d) = v₀ · min(1 + d / L, S)        L: Growth Length (the speed has doubled at d = L), S: Max Speed-Up

The whole front speeds up alike (its shape, an ellipse up the slope, is the same at every size), so a
growing front is the constant-speed front on a clock of its own: with ``u`` the time at the set speeds since
the front's seed caught and ``s`` the fastest speed over the surface (up its steepest part, where ``d`` runs
fastest, d = s·u),

    t − t_seed = (L / s) · ln(1 + s·u / L)                        while 1 + s·u / L ≤ S,
               = (L / s) · ln S + (u − u_S) / S, u_S = (S − 1)·L / s    after (the speed capped),

an exponential growth of the burning length, d(t) = L · (e^{s t / L} − 1), as Quintiere's model gives for
flames proportional to the pyrolysis height, until the cap. Every seed (an ignition, a jump, a flare's
catch) starts a fire of its own, small, its clock from when it caught (``SurfaceFront.origin``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FrontGrowth:
    """How a front speeds up: ``max_speedup`` S (> 1), ``growth_length`` L m, ``fastest`` s m/s."""

    max_speedup: float
    growth_length: float
    fastest: float

    @classmethod
    def of(cls, settings, fastest: float) -> FrontGrowth | None:
        """The growth ``settings`` (a SpreadSettings) ask for, None when the speed stays as set."""
        if settings.max_speedup <= 1.0:
            return None
        return cls(float(settings.max_speedup), float(settings.growth_length), float(fastest))

    def elapsed(self, base_elapsed):
        """Seconds the growing front takes where the front at the set speeds takes ``base_elapsed`` (≥ 0)."""
        u = np.maximum(np.asarray(base_elapsed, float), 0.0)
        rate = self.fastest / self.growth_length  # 1/s
        capped_at = (self.max_speedup - 1.0) / rate
        with np.errstate(invalid="ignore"):  # inf in, inf out
            growing = np.log1p(rate * np.minimum(u, capped_at)) / rate
            return growing + np.maximum(u - capped_at, 0.0) / self.max_speedup

    def arrival(self, base, origin):
        """When each vertex catches: its base time (``base``, at the set speeds, inf never) on its seed's clock
        (``origin``: when that seed caught)."""
        base = np.asarray(base, float)
        finite = np.isfinite(base)
        out = np.full(base.shape, np.inf)
        out[finite] = origin[finite] + self.elapsed(base[finite] - origin[finite])
        return out
