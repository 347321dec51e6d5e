"""Measures of a fire's close-up look on a rendered picture (issue 23), numpy only: how crisp the flames'
edges are, how many tongues stand out along the top, and how much fine detail the fire shows.

Pictures are (rows, columns) luminance arrays, row 0 at the top, as a picture is read; ``luminance`` makes
one from display sRGB (what the view transform shows, the artist's picture).
"""

from __future__ import annotations

import numpy as np

VISIBLE = 0.05
"""Share of the picture's peak luminance (its 99.5th percentile) above which a pixel counts as flame."""


def luminance(display_rgb) -> np.ndarray:
    """Relative luminance (Rec. 709) of display sRGB values in [0, 1]: the light the screen shows."""
    rgb = np.clip(np.asarray(display_rgb, np.float64)[..., :3], 0.0, 1.0)
    linear = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    return linear @ np.array([0.2126, 0.7152, 0.0722])


def flame_mask(lum, visible: float = VISIBLE) -> np.ndarray:
    """Pixels brighter than ``visible`` × the picture's peak (its 99.5th percentile, so a spark is no peak)."""
    peak = np.percentile(lum, 99.5)
    return lum > visible * peak


FLAME_ROW_PIXELS = 3
"""Adjacent flame pixels a row must hold to count towards the flame's height (``flame_rows``): a wisp one or
two pixels wide rising from a tongue's tip (faint gas above it, just over VISIBLE) is no flame's top."""


def flame_rows(mask, shares=(0.3, 0.45, 0.6)) -> list:
    """Rows at ``shares`` of the visible flame's height above its bottom (the lowest and highest rows holding
    a run of at least FLAME_ROW_PIXELS adjacent flame pixels)."""
    mask = np.asarray(mask, bool)
    run = mask[:, FLAME_ROW_PIXELS - 1 :].copy()
    for shift in range(1, FLAME_ROW_PIXELS):
        run &= mask[:, FLAME_ROW_PIXELS - 1 - shift : mask.shape[1] - shift]
    rows = np.flatnonzero(run.any(axis=1))
    top, bottom = rows.min(), rows.max()
    return [int(round(bottom - s * (bottom - top))) for s in shares]


def _smoothed(values, width: int):
    if width <= 1:
        return values
    kernel = np.ones(width) / width
    return np.convolve(np.pad(values, width, mode="edge"), kernel, mode="same")[width:-width]


def edge_climb(row_lum, peak_percentile: float = 90.0, smoothing: int = 3) -> dict:
    """The 10–90 % climb at both edges of one row of the flame, as shares of the flame's width on the row.

    The row's peak is the ``peak_percentile``-th percentile of its flame pixels (those above 10 % of its
    brightest), so a single bright sheet does not set it; the flame spans from the first to the last pixel
    above 10 % of that peak (its width); each edge climbs from there inwards to the first pixel at 90 %.
    ``smoothing`` (pixels, a box filter) takes the render's sample noise out first."""
    lum = _smoothed(np.asarray(row_lum, np.float64), smoothing)
    lit = lum > 0.1 * lum.max()
    if lit.sum() < 4:
        return {"width": 0, "left": np.nan, "right": np.nan}
    peak = np.percentile(lum[lit], peak_percentile)
    above_low = np.flatnonzero(lum >= 0.1 * peak)
    above_high = np.flatnonzero(lum >= 0.9 * peak)
    first, last = above_low[0], above_low[-1]
    width = last - first + 1
    return {
        "width": int(width),
        "left": float((above_high[0] - first) / width),
        "right": float((last - above_high[-1]) / width),
    }


def _outer_rise(lum, first: int, peak: float, significant: float, flat: float, knee: int):
    """(10 %, 90 %) indices of the rise that starts at ``first`` and runs along ``lum``: up to the first point,
    once the luminance has reached ``significant`` × ``peak``, from which it gains less than ``flat`` ×
    ``peak`` over the next ``knee`` pixels (the edge's top: the curve levels off or dips there), the 10 % and
    90 % taken between the base level before ``first`` and that top."""
    base = float(lum[: first + 1].min())
    top = base
    stop = len(lum)
    for i in range(first, len(lum)):  # one row of a picture: a plain walk is quick here
        top = max(top, float(lum[i]))
        ahead = float(lum[min(i + knee, len(lum) - 1)])
        if top >= significant * peak and ahead - float(lum[i]) < flat * peak:
            stop = i + 1
            break
    run = lum[first:stop]
    top = float(run.max())
    low = first + int(np.argmax(run >= base + 0.1 * (top - base)))
    high = first + int(np.argmax(run >= base + 0.9 * (top - base)))
    return low, high


def edge_rise(row_lum, smoothing: int = 3, significant: float = 0.5, flat: float = 0.05, knee: float = 0.05) -> dict:
    """The 10–90 % rise of each outer edge of one row to the level that edge itself climbs to (an edge spread
    measure), as shares of the flame's width on the row (the same width as ``edge_climb``'s).

    ``edge_climb`` climbs to 90 % of the row's peak, so a crisp edge in front of a dimmer shoulder (a side
    tongue, a gradient across the body) counts as soft there; here the rise ends at the edge's own top: once
    at ``significant`` × the row's peak or above, the first point from which the luminance gains less than
    ``flat`` × the peak over the next ``knee`` × the flame's width (it levels off or dips). Tops below
    ``significant`` × the peak stay inside the rise, so a dim shoulder still counts as soft. A diagnosis
    beside ``edge_climb`` (what part of the softness is the edge's, what part the brightness across the
    fire's), not the issue's criterion."""
    lum = _smoothed(np.asarray(row_lum, np.float64), smoothing)
    lit = lum > 0.1 * lum.max()
    if lit.sum() < 4:
        return {"width": 0, "left": np.nan, "right": np.nan}
    peak = np.percentile(lum[lit], 90.0)
    above_low = np.flatnonzero(lum >= 0.1 * peak)
    first, last = int(above_low[0]), int(above_low[-1])
    width = last - first + 1
    pixels = max(2, int(round(knee * width)))
    left = _outer_rise(lum, first, peak, significant, flat, pixels)
    right = _outer_rise(lum[::-1], len(lum) - 1 - last, peak, significant, flat, pixels)
    return {
        "width": int(width),
        "left": float((left[1] - left[0]) / width),
        "right": float((right[1] - right[0]) / width),
    }


def top_profile(mask) -> np.ndarray:
    """Per column, the height (pixels above the picture's bottom) of the highest flame pixel; 0 where none."""
    rows = mask.shape[0]
    any_flame = mask.any(axis=0)
    highest = np.argmax(mask, axis=0)  # first True from the top
    return np.where(any_flame, rows - highest, 0).astype(np.float64)


def tongues(mask, min_prominence: float = 0.06, smoothing: int = 3) -> list:
    """Columns of the tongues standing out along the flame's top: peaks of its top profile (``top_profile``)
    that rise at least ``min_prominence`` × the flame's height above the dip on each side before a higher
    peak (topographic prominence, as a gap between two tongues has to be seen)."""
    profile = _smoothed(top_profile(mask), smoothing)
    height = profile.max()
    if height <= 0:
        return []
    need = min_prominence * height
    inner = profile[1:-1]
    candidates = np.flatnonzero((inner > profile[:-2]) & (inner >= profile[2:])) + 1
    peaks = []
    for c in candidates:  # a picture's few hundred columns: a loop is plain and quick here
        left = profile[: c + 1][::-1]
        right = profile[c:]
        dips = []
        for side in (left, right):
            higher = np.flatnonzero(side > profile[c])
            stretch = side[: higher[0]] if higher.size else side
            # A side with no higher peak falls to the flame's edge (the profile's lowest, outside it 0).
            dips.append(stretch.min())
        if profile[c] - max(dips) >= need:
            peaks.append(int(c))
    return peaks


def band_power(lum, mask, low: float, high: float) -> float:
    """Share of the flame's luminance variance (power) at spatial wavelengths between ``low`` and ``high``
    × the flame's visible height: fine detail, against the broad shape of the flames. Computed on the box
    round the flame pixels (mean removed, a Hann window), so render noise (a pixel or two) falls below the
    band when ``low`` × height spans several pixels."""
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    box = np.asarray(lum, np.float64)[rows.min() : rows.max() + 1, cols.min() : cols.max() + 1]
    height = box.shape[0]
    window = np.outer(np.hanning(box.shape[0]), np.hanning(box.shape[1]))
    spectrum = np.abs(np.fft.fft2((box - box.mean()) * window)) ** 2
    fy = np.fft.fftfreq(box.shape[0])[:, None]
    fx = np.fft.fftfreq(box.shape[1])[None, :]
    with np.errstate(divide="ignore"):
        wavelength = 1.0 / np.hypot(fy, fx)  # pixels
    band = (wavelength >= low * height) & (wavelength <= high * height)
    total = spectrum.sum() - spectrum[0, 0]
    return float(spectrum[band].sum() / total) if total > 0 else 0.0


def edge_density(lum, mask, levels=(0.2, 0.4, 0.6)) -> float:
    """Edge length per unit of flame area: pixels where the luminance crosses one of ``levels`` × the
    picture's peak between a pixel and its right or lower neighbour, per flame pixel. A blur crosses each
    level once per side; flames with licks, gaps and sheets cross it again and again."""
    lum = np.asarray(lum, np.float64)
    peak = np.percentile(lum[mask], 99.5)
    crossings = 0
    for level in levels:
        above = lum > level * peak
        crossings += np.count_nonzero(above[:, 1:] != above[:, :-1]) + np.count_nonzero(above[1:] != above[:-1])
    return crossings / max(1, int(mask.sum()))


def measure(lum, shares=(0.3, 0.45, 0.6)) -> dict:
    """Every measure of one picture: edges on the rows at ``shares`` of the flame's height (the climb to the
    row's peak, ``edge_climb``, and each edge's own rise, ``edge_rise``), the tongues along its top, fine
    detail (band power at 2–8 % of the flame's height, edge density)."""
    mask = flame_mask(lum)
    rows = flame_rows(mask, shares)
    return {
        "rows": rows,
        "edges": [edge_climb(lum[r]) for r in rows],
        "edge_rises": [edge_rise(lum[r]) for r in rows],
        "tongues": tongues(mask),
        "detail_power": band_power(lum, mask, 0.02, 0.08),
        "edge_density": edge_density(lum, mask),
    }
