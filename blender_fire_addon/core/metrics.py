"""Figures of a voxelized fire, for judging its look against real fires (tests, benchmarks, tools).

* ``flame_top``: the highest voxel whose density exceeds a threshold (0.1: where a fire reads as flame);
* ``flame_width``: the extent of those voxels along a horizontal axis;
* ``density_above``: ∫ D dV above a height (the upper flame's density, whose pulsing is the puffing);
* ``spectral_peak``: the strongest frequency of a series and the share of a band's power near a frequency;
* ``band_amplitude``: how much a series pulses near a frequency, as a fraction of its mean;
* ``sides_reached``: the sides of the box whose outermost voxels hold flame (a fire cut off by its box).
"""

from __future__ import annotations

import numpy as np

from .grid import TILE, SparseVolume


def _voxel_centres_where(volume: SparseVolume, mask) -> np.ndarray:
    """World centres (n, 3) of the stored voxels where ``mask`` (shaped like the tiles) holds."""
    tile, i, j, k = np.nonzero(mask)
    ijk = volume.tile_coords[tile] * TILE + np.stack([i, j, k], axis=-1)
    return volume.grid.voxel_centres(ijk)


def flame_top(volume: SparseVolume, threshold: float = 0.1) -> float:
    """World z of the highest voxel centre with density > ``threshold``; NaN when there is none."""
    above = volume.density > threshold
    if not above.any():
        return float("nan")
    return float(_voxel_centres_where(volume, above)[:, 2].max())


def flame_width(volume: SparseVolume, threshold: float = 0.1, axis: int = 0) -> float:
    """Extent along world ``axis`` of the voxel centres with density > ``threshold`` (0 when none)."""
    above = volume.density > threshold
    if not above.any():
        return 0.0
    values = _voxel_centres_where(volume, above)[:, axis]
    return float(values.max() - values.min())


def density_above(volume: SparseVolume, height: float) -> float:
    """∫ D dV, m³, over the voxels whose centre lies above world z ``height``."""
    if volume.tile_count == 0:
        return 0.0
    # (T, 8)
    z = (
        volume.grid.domain_min[2]
        + (volume.tile_coords[:, 2, None] * TILE + np.arange(TILE) + 0.5) * volume.grid.voxel_size
    )
    per_slice = volume.density.sum(axis=(1, 2), dtype=np.float64)  # (T, 8) along k
    return float(per_slice[z > height].sum()) * volume.grid.voxel_volume


def spectral_peak(series, sample_rate: float, target: float, band=(0.3, 6.0), tolerance: float = 0.25):
    """(frequency of the strongest bin in ``band``, share of the band's power within ±``tolerance`` × target
    of ``target``), Hz, from the periodogram of the mean-removed, Hann-windowed series."""
    x = np.asarray(series, np.float64)
    if x.ndim != 1 or x.size < 8:
        raise ValueError(f"spectral_peak needs a 1-D series of at least 8 samples, got shape {x.shape}")
    x = (x - x.mean()) * np.hanning(x.size)
    power = np.abs(np.fft.rfft(x)) ** 2
    freq = np.fft.rfftfreq(x.size, 1.0 / sample_rate)
    in_band = (freq >= band[0]) & (freq <= band[1])
    total = power[in_band].sum()
    if total <= 0:
        return float("nan"), 0.0
    near = in_band & (np.abs(freq - target) <= tolerance * target)
    return float(freq[in_band][np.argmax(power[in_band])]), float(power[near].sum() / total)


def band_amplitude(series, sample_rate: float, target: float, tolerance: float = 0.25) -> float:
    """rms of the part of ``series`` within ±``tolerance`` × target of ``target`` Hz (its Fourier components
    there, the rest set to zero), over the series' mean: 0.3 is a pulse of about ±0.42 × the mean."""
    x = np.asarray(series, np.float64)
    if x.ndim != 1 or x.size < 8:
        raise ValueError(f"band_amplitude needs a 1-D series of at least 8 samples, got shape {x.shape}")
    mean = x.mean()
    if mean <= 0:
        return 0.0
    spectrum = np.fft.rfft(x - mean)
    freq = np.fft.rfftfreq(x.size, 1.0 / sample_rate)
    spectrum[np.abs(freq - target) > tolerance * target] = 0.0
    return float(np.fft.irfft(spectrum, x.size).std() / mean)


SIDES = ("-X", "+X", "-Y", "+Y", "-Z", "+Z")
"""The box's sides, along the grid's own axes (a turned domain's)."""


def sides_reached(volume: SparseVolume, threshold: float = 0.1) -> frozenset:
    """The sides (of ``SIDES``) of the grid's box whose outermost layer of voxels holds density > ``threshold``
    in ``volume``'s tiles: where the fire goes on past the box and is cut off."""
    reached = set()
    inside = volume.grid.inside_shape
    for axis in range(3):
        for name, index in ((SIDES[2 * axis], 0), (SIDES[2 * axis + 1], inside[axis] - 1)):
            tile, layer = divmod(index, TILE)
            rows = volume.tile_coords[:, axis] == tile
            if rows.any() and (np.take(volume.density[rows], layer, axis=axis + 1) > threshold).any():
                reached.add(name)
    return frozenset(reached)
