"""The light table (paper §3.4, model-notes §6): point lights that let the fire light the scene.

A box over the fire is cut into ``cells`` (e.g. 2×2×3, or 1×1×1 for one light at the fire's centre). Each
cell holds one light, near the cell's centre with a small per-frame jitter (the paper's "each source stirs
slightly in the center of its cell"). Its power follows the glowing gas in its cell: the young gas's density
as an integral (Σ flame × voxel volume, m³) over the glimmers' thickness (m), which is the area of flame sheet
in the cell (m²), times the watts a square metre of flame sheds (the fire material glows as σ ∝ flame /
thickness, so a cell's glow follows that area), times the artist's Strength. So it does not depend on the
grid's resolution, a dying fire goes dark, and a candle and a bonfire made of glimmers of their own sizes
light their sets alike. Its colour is the blackbody colour of the cell's density-weighted mean temperature.

The box is fixed for a whole bake, so only the jitter moves the lights (a box that followed each frame's
fire moved every light with the fire's edge, and one stray flare rescaled the whole table). It lives in the
grid's space, so a domain that moves carries its lights along. ``light_bounds`` gives the box a bake should
use: where the fire can reach from its emitters — their bounding box, grown by a glimmer's density reach on
every side and by the tallest chain the mean field (buoyancy and wind) straightens, towards where it
leans, clipped to the domain. It is near the flames, so the lights sit among them rather than spread over a
domain sized for room around the fire; turbulence, flow primitives, vortices and detached glimmers carry
some fire beyond it, and that fire lights the outermost cells (no power is lost). Without a box, a table
covers the whole domain.

The table is plain arrays per frame, with the same lights in the same order every frame, for the Blender
side to keyframe.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .density import DensitySettings, reach_on
from .flow import buoyant_speed
from .grid import TILE, TILE_VOXELS, GridSpec, SparseVolume
from .settings import FireSettings
from .validation import FireSettingsError, check_number

WATTS_PER_SQUARE_METRE = 60.0
"""Light a square metre of flame sheet sheds onto the set, W (at Strength 1). Chosen by eye against the fire
material (Brightness 6) under Blender's default view (AgX): the floor near a campfire glows orange, not
salmon-white, and stays dimmer than the fire; the default cube's fire lights the default scene. That is a
photographer's balance, not the material's own emission: rendered from six sides, the volume visibly sheds
5× (campfire, torch) to 20× (candle, burning ring) less, since the flame is shown unclipped while real
flames outshine what they light by far more than a picture shows (tools/fire_light_balance.py measures it)."""


@dataclass(frozen=True)
class LightTableSettings:
    cells: tuple = (2, 2, 3)
    """Lights along x, y, z over the fire's bounds."""
    jitter: float = 0.1
    """Largest per-frame displacement of a light from its cell centre, as a fraction of the cell size."""
    strength: float = 1.0
    """The artist's multiplier of the fire's own light (1: as bright as the fire material glows)."""
    watts_per_square_metre: float = WATTS_PER_SQUARE_METRE
    seed: int = 0
    """Seed of the jitter (its own generator: the simulation's random sequence is left alone)."""

    def __post_init__(self):
        try:
            cells = tuple(self.cells)
        except TypeError:
            raise FireSettingsError(f"cells must be 3 whole numbers >= 1, got {self.cells!r}") from None
        if len(cells) != 3:
            raise FireSettingsError(f"cells must be 3 whole numbers >= 1, got {self.cells!r}")
        cells = tuple(check_number(f"cells {axis}", c, low=1, high=64, integer=True) for axis, c in zip("xyz", cells))
        object.__setattr__(self, "cells", cells)
        object.__setattr__(self, "jitter", check_number("jitter", self.jitter, low=0, high=0.5))
        object.__setattr__(self, "strength", check_number("light strength", self.strength, low=0, high=1e6))
        object.__setattr__(
            self,
            "watts_per_square_metre",
            check_number("watts_per_square_metre", self.watts_per_square_metre, low=0, high=1e9),
        )
        object.__setattr__(self, "seed", check_number("seed", self.seed, low=0, high=2**63 - 1, integer=True))

    @property
    def light_count(self) -> int:
        return int(np.prod(self.cells))


@dataclass
class LightTable:
    """One frame's lights, cell (i, j, k) at row (i·ny + j)·nz + k."""

    positions: np.ndarray  # (L, 3) float32 world metres
    powers: np.ndarray  # (L,) float32 watts
    colours: np.ndarray  # (L, 3) float32 linear RGB, brightest channel 1 (black where nothing burns)
    temperatures: np.ndarray  # (L,) float32 Kelvin, density-weighted mean in the cell (0 where empty)
    bounds: tuple  # (min, max) corners of the table's box, in the grid's space (see GridSpec)

    def __len__(self):
        return self.powers.shape[0]

    @property
    def total_power(self) -> float:
        return float(self.powers.sum(dtype=np.float64))


def _jitter_generator(seed: int, frame: int) -> np.random.Generator:
    """A generator of its own per (seed, frame): the same frame always stirs the same way."""
    frame = int(frame)
    return np.random.default_rng(np.random.SeedSequence([seed, 0 if frame >= 0 else 1, abs(frame)]))


def light_bounds(
    emitter_points, fire: FireSettings, density: DensitySettings, grid: GridSpec, scale: float = 1.0
) -> tuple:
    """The box, in the grid's space, a bake's light table should cover from start to end (module docstring).

    ``emitter_points``: (N, 3) world points the emitters cover during the bake, e.g. every source's
    ``world_vertices()`` at the first step (for emitters that travel, the vertices along the way).
    ``fire``: the settings at the bake's start, scaled to the fire's size ``scale`` (``scaled_settings``, k of
    FireSizeSettings: its glimmers are k times as thick). The box is the points' bounding box grown by the density
    reach of the heaviest glimmer on every side, and by the tip of the longest, fastest attached chain in
    the mean field: h · m_max · Σₖ (wind + w(τₖ) up) over its L_max − 1 segments, τₖ = (k + 1) h, w the
    buoyant speed — towards where it points. Clipped to the grid's box (the domain itself when the emitters
    lie outside it).
    """
    points = grid.to_grid(np.asarray(emitter_points, np.float64).reshape(-1, 3))
    domain = (np.asarray(grid.domain_min, np.float64), np.asarray(grid.domain_max, np.float64))
    if points.shape[0] == 0 or not np.all(np.isfinite(points)):
        return domain
    g, f = fire.glimmers, fire.field
    h = g.chain_step
    tau = (np.arange(g.max_length[1] - 1) + 1.0) * h
    chain = (
        h
        * g.speed_multiplier[1]
        * (
            len(tau) * np.asarray(f.wind, np.float64)
            + buoyant_speed(tau, f.buoyancy, f.buoyancy_max_speed).sum() * f.rise_stretch * np.asarray(f.up, np.float64)
        )
    )
    chain = grid.to_grid(chain) - grid.to_grid(np.zeros(3))  # a direction: rotated only
    margin = reach_on(density, grid.voxel_size, mass=g.mass[1], scale=scale)
    lo = np.maximum(points.min(axis=0) - margin + np.minimum(chain, 0.0), domain[0])
    hi = np.minimum(points.max(axis=0) + margin + np.maximum(chain, 0.0), domain[1])
    if np.any(hi <= lo):
        return domain
    return lo, hi


def light_table(
    volume: SparseVolume,
    settings: LightTableSettings | None = None,
    frame: int = 0,
    bounds=None,
    *,
    flame_thickness: float,
) -> LightTable:
    """The light table of one voxelized frame.

    ``flame_thickness``: the glimmers' thickness in metres (``DensitySettings.thickness`` times the fire's scale,
    ``Simulation.scale``): the flame's volume over it is its area.

    ``bounds``: (min, max) box the table covers, in the grid's space (the world, for a world-aligned grid);
    keep it the same over a bake (``light_bounds``), so only the jitter moves the lights. Default: the
    grid's whole box. Light positions are world positions.
    """
    return LightSums(volume.grid, settings, frame, bounds, flame_thickness=flame_thickness).add(volume).table()


class LightSums:
    """The light table of a frame built piece by piece: ``add`` each SparseVolume of the frame (e.g. the
    slabs of ``voxelize_slabs``, as they are written), then ``table``. Arguments as for ``light_table``."""

    def __init__(
        self,
        grid: GridSpec,
        settings: LightTableSettings | None = None,
        frame: int = 0,
        bounds=None,
        *,
        flame_thickness: float,
    ):
        s = settings or LightTableSettings()
        self.flame_thickness = check_number("flame_thickness", flame_thickness, low=0, high=1e4, low_open=True)
        if not isinstance(s, LightTableSettings):
            raise FireSettingsError(f"settings must be a LightTableSettings, got {type(s).__name__}")
        if bounds is None:
            bounds = (np.asarray(grid.domain_min), np.asarray(grid.domain_max))
        lo = np.asarray(bounds[0], np.float64)
        hi = np.asarray(bounds[1], np.float64)
        if lo.shape != (3,) or hi.shape != (3,) or not np.all(np.isfinite(lo) & np.isfinite(hi) & (hi >= lo)):
            raise FireSettingsError(f"bounds must be (min, max) 3-vectors with max >= min, got {bounds!r}")
        self.grid, self.settings, self.frame, self.lo, self.hi = grid, s, frame, lo, hi
        self.cell_size = (hi - lo) / np.asarray(s.cells)
        self.mass = np.zeros(s.light_count)
        self.heat = np.zeros(s.light_count)
        self.glowing = np.zeros(s.light_count)

    def add(self, volume: SparseVolume) -> LightSums:
        """Sum density, flame and density × temperature per cell over every stored voxel (empty ones add 0). The
        cell of a voxel is separable per axis: (T, 8) cell numbers per axis, broadcast over each tile."""
        cells = np.asarray(self.settings.cells)
        grid = self.grid
        local = np.arange(TILE)
        axis_cells = []
        for a in range(3):
            centre = grid.domain_min[a] + (volume.tile_coords[:, a, None] * TILE + local + 0.5) * grid.voxel_size
            step = self.cell_size[a] if self.cell_size[a] > 0 else 1.0
            axis_cells.append(np.clip(np.floor((centre - self.lo[a]) / step), 0, cells[a] - 1).astype(np.int64))
        count = self.settings.light_count
        tiles = volume.tile_count
        density = volume.density.reshape(tiles, TILE_VOXELS)
        flame = volume.flame.reshape(tiles, TILE_VOXELS)
        heat = density * volume.temperature.reshape(tiles, TILE_VOXELS)
        # Most tiles lie in one cell (the cells are a few, the tiles many): each such tile's sums (float64) go to
        # its cell at once, and only the tiles that straddle cells are summed voxel by voxel. At resolution 1024
        # this takes a third of the time of summing every voxel into its cell (the sums agree to float64 rounding).
        whole = np.all([c[:, 0] == c[:, -1] for c in axis_cells], axis=0)  # cells only grow along an axis
        cell = (axis_cells[0][:, 0] * cells[1] + axis_cells[1][:, 0]) * cells[2] + axis_cells[2][:, 0]
        parts = {"mass": density, "glowing": flame, "heat": heat}
        sums = {name: np.zeros(count) for name in parts}  # (bincount of nothing is int64: += keeps float64)
        if whole.any():
            for name, values in parts.items():
                sums[name] += np.bincount(cell[whole], values[whole].sum(axis=1, dtype=np.float64), count)
        split = np.flatnonzero(~whole)
        if split.size:
            a, b, c = (axis_cells[axis][split] for axis in range(3))
            index = ((a[:, :, None, None] * cells[1] + b[:, None, :, None]) * cells[2] + c[:, None, None, :]).reshape(
                -1
            )
            for name, values in parts.items():
                sums[name] += np.bincount(index, values[split].reshape(-1), count)
        self.mass += sums["mass"] * grid.voxel_volume
        self.glowing += sums["glowing"] * grid.voxel_volume
        self.heat += sums["heat"] * grid.voxel_volume
        return self

    def table(self) -> LightTable:
        s, mass = self.settings, self.mass
        count = s.light_count
        lit = mass > 0
        mean_temperature = np.where(lit, self.heat / np.where(lit, mass, 1.0), 0.0)
        grid_index = np.stack(np.unravel_index(np.arange(count), tuple(s.cells)), axis=-1)
        offsets = _jitter_generator(s.seed, self.frame).uniform(-1.0, 1.0, (count, 3)) * s.jitter
        positions = self.grid.to_world(self.lo + (grid_index + 0.5 + offsets) * self.cell_size)
        return LightTable(
            positions=positions.astype(np.float32),
            powers=(self.glowing / self.flame_thickness * s.watts_per_square_metre * s.strength).astype(np.float32),
            colours=blackbody_rgb(mean_temperature).astype(np.float32),
            temperatures=mean_temperature.astype(np.float32),
            bounds=(self.lo, self.hi),
        )


# ---------------------------------------------------------------------------------------------- colour
_WAVELENGTHS_NM = np.arange(380.0, 781.0, 5.0)


def _lobe(wavelength, mean, sigma_below, sigma_above):
    sigma = np.where(wavelength < mean, sigma_below, sigma_above)
    return np.exp(-0.5 * ((wavelength - mean) / sigma) ** 2)


def _cie_1931(wavelength):
    """CIE 1931 2° colour matching functions, multi-lobe fit of Wyman, Sloan & Shirley (JCGT 2013)."""
    w = wavelength
    x = 1.056 * _lobe(w, 599.8, 37.9, 31.0) + 0.362 * _lobe(w, 442.0, 16.0, 26.7) - 0.065 * _lobe(w, 501.1, 20.4, 26.2)
    y = 0.821 * _lobe(w, 568.8, 46.9, 40.5) + 0.286 * _lobe(w, 530.9, 16.3, 31.1)
    z = 1.217 * _lobe(w, 437.0, 11.8, 36.0) + 0.681 * _lobe(w, 459.0, 26.0, 13.8)
    return np.stack([x, y, z], axis=-1)


_XYZ_TO_LINEAR_SRGB = np.array(
    [[3.2404542, -1.5371385, -0.4985314], [-0.9692660, 1.8760108, 0.0415560], [0.0556434, -0.2040259, 1.0572252]]
)
_CMF = _cie_1931(_WAVELENGTHS_NM)  # (W, 3)


def blackbody_rgb(kelvin) -> np.ndarray:
    """Linear Rec.709 RGB of a black body at ``kelvin`` (any shape → shape + (3,)), brightest channel 1;
    black for temperatures <= 0. Planck's law integrated against the CIE 1931 observer."""
    t = np.asarray(kelvin, np.float64)
    hot = t > 0
    safe = np.where(hot, t, 1.0)[..., None]
    wavelength_m = _WAVELENGTHS_NM * 1e-9
    c2 = 1.438776877e-2  # second radiation constant h·c/k, m·K
    with np.errstate(over="ignore"):
        radiance = wavelength_m**-5 / np.expm1(c2 / (wavelength_m * safe))  # (…, W), unnormalised
    xyz = radiance @ _CMF
    rgb = np.clip(xyz @ _XYZ_TO_LINEAR_SRGB.T, 0.0, None)
    peak = rgb.max(axis=-1, keepdims=True)
    rgb = np.where(peak > 0, rgb / np.where(peak > 0, peak, 1.0), 0.0)
    return np.where(hot[..., None], rgb, 0.0)
