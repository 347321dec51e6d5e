"""Detail below a glimmer's width (issue 23): wrinkles and sheets carried in each glimmer's own frame.

A glimmer's density is a smooth Gaussian tube; real flames are made of thin luminous sheets, folded and
wrinkled. Each glimmer's density is multiplied by

    m(x) = max(0, 1 + detail · (1 + TIP_GROWTH · (2s − 1)) · Σ_o a_o · (1/√W) · Σ_w sin(k_ow · r + 2π c_o · kt − ω_o t))

* r = b + x − p: p the chain's closest point to x, b the chain's first particle (its base). So the pattern
  is across the tongue and moves and sways with it, as if the chain were straightened back onto its base,
  instead of standing in the world while the flame moves through it; and neighbouring glimmers, which
  overlap, see the same pattern where they overlap (their r agree), so it survives their sum and splits
  the fire's sheets, not only single glimmers; kt is where x projects along the chain
  in segments (k + t for segment k), s the same as a share of the chain (0 at the base, 1 at the tip): the
  detail is strongest at the tips, where tongues break into narrower flamelets.
* Octave o has the transverse wavelength λ_o = λ / 2^o, λ = detail_size × the glimmer's thickness; k_ow are
  fixed directions of that length, c_o = CYCLES_PER_SEGMENT · 2^o cycles along the chain (longer along
  the flow than across it: streaks and folds along the tongue).
* φ_ow = k_ow · b − 2π c_o · t / T (computed per glimmer in float64, the voxels add k_ow · (x − p)), with T
  = ``detail_rise`` × √(glimmer scale): the pattern climbs the chain by one segment per T seconds, as the gas
  does (a segment is what the gas travels in a chain step), continuously in time: no popping.
* a_o = 2^−o × resolved_o: octaves the grid cannot hold are left out, faded in from 2 to 4 voxels per
  wavelength (below 2 they would alias into noise that flickers). So a finer grid resolves more octaves:
  *Resolution* buys detail, as Mantaflow's Noise upres does, and the coarse octaves stay as they were.

The mean of m is about 1, so a glimmer's total density, its light and its flame's height stay as they were.
"""

from __future__ import annotations

import math

import numpy as np

OCTAVES = 4
"""Most octaves of detail (the finest need a fine grid; each costs two sines per evaluated voxel)."""
WAVES = 2
"""Waves per octave."""
TIP_GROWTH = 0.5
"""The detail's strength grows along the chain from 1 − TIP_GROWTH at the base to 1 + TIP_GROWTH at the tip."""
CYCLES_PER_SEGMENT = 0.2
"""Along-chain cycles of octave 0 per chain segment."""
FLOOR = 0.02
"""A glimmer's density below which it gets no detail (``fade_in``): saves evaluating it on its faint tail."""
SPLIT = 1.0
"""Strength of the split of the tongues' upper parts into separate licks (at Detail ≥ 1; less below)."""
SPLIT_FROM = 0.2
"""Share of the chain from which the split sets in (smoothly, full at the tip)."""
SPLIT_LAMINAR = (0.07, 0.12)
"""Octave-0 detail wavelengths (metres, ``detail_size`` × thickness × scale) over which the split fades in
(a smoothstep): small flames are laminar or transitional and stay whole (a candle's, 6 mm, and a torch's,
0.066 m at its fire scale 0.29, do not split at all), larger ones are turbulent and break into licks (a
campfire's, 0.16 m, fully; at the presets' thickness the fade spans fires of about 0.3–0.5 m). Split from
0.02 m up, the Torch's upper flame swelled and shrank as its narrow column moved through the licks, and its
puffing lost the spectral share tests/blender/test_baked_puffing.py asks for (48 %, main 58 %)."""
SPLIT_OLD = (0.4, 0.8)
"""Age fractions over which a glimmer's split fades out again (a smoothstep): old, thin gas high above the
flames stays a whole, dim veil; split, its faint remains were gathered into columns bright enough to show
as stray wisps and specks above the fire (which moved the hero framing's measured rows)."""
SPLIT_FOLLOW = 0.5
"""How much of a chain's sideways sway (p − b, its closest point from its base) the split's pattern follows:
1 all of it, as the wrinkles do; 0 none, the licks then stand in the world and only drift (SPLIT_DRIFT). The
chains that overlap at a flame's top have swayed differently; a pattern that followed each one all the way
disagreed between them, and their sum filled the gaps back in (the Campfire's top stayed two broad lobes in
the hero framing, 3–4 tongues; half: 5–8, tests/blender/test_hero_look.py)."""
SPLIT_SIZE = 0.6
"""Wavelength of the split across the flow, in octave-0 wavelengths (``detail_size`` × thickness)."""
SPLIT_RESOLVED = (2.0, 3.0)
"""Voxels per split wavelength over which the split fades in (a smoothstep), as the wrinkles' octaves do
(``octave_weights``): on a grid too coarse for it, its lattice aliased into a slow beat across the voxels that
moved with them (Quick Fire at 32, 0.96 voxels a wavelength: a turned domain held 10 % less density,
tests/blender/test_bake.py). The Campfire at its resolution, 3.5, splits fully."""
SPLIT_ANGLES = (math.radians(0.0), math.radians(90.0))
"""Horizontal directions of the split's waves (from the world's x axis): a square lattice of columns of gas.
From the front or the side one of the waves stands across the view, so the gaps between columns run through
the whole fire and its top breaks into licks; from a diagonal only their product's cross term survives the
view's depth (half the contrast, at 1/√2 of the wavelength). Waves at ±30° gave that half contrast from the
front, and fewer tongues there."""
SPLIT_PEAKING = 2
"""n, the shape of each of the split's waves: 1 + g w(c) for c = cos(k · x + ψ), w = (1 − s) c + s ((1 + c)^n
/ M_n − 1), M_n the mean of (1 + cos)^n (``split_shape``), s = SPLIT_PEAK (fading out with age,
SPLIT_PEAK_OLD). s = 0 is the plain cosine; n = 2, s = 1 makes the licks denser (1 + g · 5/3 at their middle)
and thinner, and the gaps between them emptier and wider (w stays near −1 over more of the period), with the
same mean and never below 0: across a tongue's edge the density falls over fewer voxels, so its luminance
climbs faster (issue 23: the hero framing's edges)."""
SPLIT_PEAK = 1.0
"""s, how much of the peaked shape the split's waves take (SPLIT_PEAKING), for young gas."""
SPLIT_PEAK_OLD = (0.3, 0.6)
"""Age fractions over which the waves' peaking fades out (a smoothstep) to the plain cosine: old, thin gas
above the flames gathered into denser columns showed as brighter wisps, which raised the visible top and the
hero framing's measured rows into the broken licks."""
SPLIT_DRIFT = 25.0
"""Rises (``detail_rise``, seconds per chain segment) the split's pattern takes to drift one wavelength
sideways: the licks wander slowly, continuously, as a campfire's tongues do."""


def _directions():
    """(OCTAVES, WAVES, 3) unit vectors, fixed: spread over the sphere (a golden-angle spiral)."""
    count = OCTAVES * WAVES
    i = np.arange(count) + 0.5
    z = 1.0 - 2.0 * i / count
    angle = math.pi * (3.0 - math.sqrt(5.0)) * i
    ring = np.sqrt(1.0 - z * z)
    return np.stack([ring * np.cos(angle), ring * np.sin(angle), z], axis=-1).reshape(OCTAVES, WAVES, 3)


def split_shape(n=None) -> tuple[float, ...]:
    """The peaked shape's difference from the plain cosine, (1 + c)^n / M_n − 1 − c (``SPLIT_PEAKING``), as a
    quartic's coefficients (c⁴, c³, c², c, 1) for Horner's rule, ((((h₄ c + h₃) c + h₂) c + h₁) c + h₀): the
    waves' shape is w = c + s h. Its mean over a period is 0 and h(−1) = 0 (the gaps' middle stays empty at g =
    1); n = 1 is all zeros."""
    n = SPLIT_PEAKING if n is None else n
    if not 1 <= n <= 4:
        raise ValueError(f"split peaking {n}: from 1 to 4")
    binomial = [math.comb(n, k) for k in range(n + 1)]  # (1 + c)^n = Σ C(n, k) c^k
    mean = sum(b * math.comb(k, k // 2) / 2**k for k, b in enumerate(binomial) if k % 2 == 0)  # ⟨cos^k⟩
    difference = [b / mean for b in binomial] + [0.0] * (4 - n)  # c⁰ … c⁴
    difference[0] -= 1.0
    difference[1] -= 1.0
    return tuple(difference[::-1])


def split_peak(age, dtype=np.float64):
    """s of the split's waves (SPLIT_PEAK, faded out over SPLIT_PEAK_OLD of the ``age`` fraction; None: all)."""
    if age is None:
        return dtype(SPLIT_PEAK)
    old = np.clip(
        (np.asarray(age, dtype) - dtype(SPLIT_PEAK_OLD[0])) * dtype(1.0 / (SPLIT_PEAK_OLD[1] - SPLIT_PEAK_OLD[0])),
        0.0,
        1.0,
    )
    return dtype(SPLIT_PEAK) * (dtype(1.0) - old * old * (dtype(3.0) - dtype(2.0) * old))


DIRECTIONS = _directions()
SPLIT_DIRECTIONS = np.array([[math.cos(a), math.sin(a), 0.0] for a in SPLIT_ANGLES])
"""(SPLIT_WAVES, 3) unit vectors of the split's waves, in the world."""
SPLIT_WAVES = len(SPLIT_ANGLES)


def split_frame(grid_to_world=None) -> tuple[np.ndarray, np.ndarray]:
    """The split's waves in a grid's own space: (SPLIT_WAVES, 3) directions v_j = Rᵀ u_j and (SPLIT_WAVES,)
    offsets u_j · t metres, for ``grid_to_world`` (4×4, rotation R and translation t; None: the world). The
    lattice stands in the world: u_j · (X − γ (P − B)) for world points X = R x + t (P, B likewise) is
    v_j · (x − γ (p − b)) + u_j · t, so a turned or moved domain shows the same licks where the fire burns
    (the wrinkles follow each chain and need no such care; the split is only half tied to its chain)."""
    if grid_to_world is None:
        return SPLIT_DIRECTIONS, np.zeros(SPLIT_WAVES)
    m = np.asarray(grid_to_world, np.float64)
    return SPLIT_DIRECTIONS @ m[:3, :3], SPLIT_DIRECTIONS @ m[:3, 3]


def glimmer_phases(base, wavelength, scale, time: float, rise: float, grid_to_world=None) -> np.ndarray:
    """(G, OCTAVES · WAVES + SPLIT_WAVES) float64 phases φ_ow in [0, 2π) of glimmers whose chains start at
    ``base`` (G, 3, in the grid's own space), of octave-0 ``wavelength`` (G,) metres and fire ``scale`` (G,), at
    ``time``: k_ow · base − 2π c_o t / T; then the split's waves, |k| (γ v_j · base + u_j · t) − 2π t /
    (SPLIT_DRIFT T) + π/2, γ = SPLIT_FOLLOW, v_j and u_j · t ``split_frame``'s for ``grid_to_world`` (the π/2:
    the world's origin, where fires are often centred, on neither a lick nor a gap)."""
    base = np.asarray(base, np.float64)
    wavelength = np.asarray(wavelength, np.float64)
    period = rise * np.sqrt(np.maximum(np.asarray(scale, np.float64), 1e-6))  # s per segment (Froude: √ size)
    phases = np.empty((len(wavelength), OCTAVES * WAVES + SPLIT_WAVES))
    for o in range(OCTAVES):
        climb = (CYCLES_PER_SEGMENT * 2**o) * time / period  # cycles climbed so far
        for w in range(WAVES):
            cycles = (base @ (DIRECTIONS[o, w] * 2**o)) / wavelength - climb  # float64, then mod 1
            phases[:, o * WAVES + w] = 2.0 * math.pi * np.mod(cycles, 1.0)
    drift = time / (SPLIT_DRIFT * period)
    directions, shift = split_frame(grid_to_world)
    for j in range(SPLIT_WAVES):  # the split's waves follow SPLIT_FOLLOW of the chain's sway (``split``)
        cycles = (SPLIT_FOLLOW * (base @ directions[j]) + shift[j]) / (SPLIT_SIZE * wavelength) - drift + 0.25
        phases[:, OCTAVES * WAVES + j] = 2.0 * math.pi * np.mod(cycles, 1.0)
    return phases


def octave_weights(wavelength, voxel_size: float) -> np.ndarray:
    """(OCTAVES, …) a_o for glimmers of detail ``wavelength`` (metres, octave 0): 2^−o, faded in from 2 to 4
    voxels per wavelength of the octave."""
    wavelength = np.asarray(wavelength)
    per_octave = wavelength[None] / (voxel_size * 2.0 ** np.arange(OCTAVES).reshape((-1,) + (1,) * wavelength.ndim))
    resolved = np.clip(per_octave * 0.5 - 1.0, 0.0, 1.0)
    resolved = resolved * resolved * (3.0 - 2.0 * resolved)  # smoothstep: no kink as a grid gets finer
    return resolved * 0.5 ** np.arange(OCTAVES).reshape((-1,) + (1,) * wavelength.ndim)


def factor(offset, kt, along, wavelength, phases, weights, detail: float, dtype=np.float64) -> np.ndarray:
    """m at points: ``offset`` (3, N) x − p from the chain's closest point (metres), ``kt`` (N,) along the chain
    in segments, ``along`` (N,) the same as a share of the chain (0 base … 1 tip), ``wavelength`` (N,) the
    glimmer's octave-0 wavelength, ``phases`` (OCTAVES · WAVES, N) its φ_ow (rows of skipped octaves unread),
    ``weights`` (OCTAVES, N) its a_o (``octave_weights``; an octave that is 0 everywhere is skipped)."""
    total = np.zeros(np.shape(kt), dtype)
    arg = np.empty(np.shape(kt), dtype)
    inverse_wavelength = (2.0 * math.pi / np.asarray(wavelength)).astype(dtype)
    for o in range(OCTAVES):
        if weights[o] is None or not np.any(weights[o]):
            continue
        up_chain = (2.0 * math.pi * CYCLES_PER_SEGMENT * 2**o) * np.asarray(kt, dtype)
        octave = np.zeros(np.shape(kt), dtype)
        for w in range(WAVES):
            kx, ky, kz = DIRECTIONS[o, w] * 2**o
            np.multiply(offset[0], dtype(kx), out=arg)
            arg += offset[1] * dtype(ky)
            arg += offset[2] * dtype(kz)
            arg *= inverse_wavelength
            arg += up_chain
            arg += phases[o * WAVES + w]
            np.sin(arg, out=arg)
            octave += arg
        octave *= np.asarray(weights[o], dtype)
        total += octave
    # Stronger towards the tip (TIP_GROWTH), where tongues break into flamelets; the same on average.
    total *= dtype(1.0 - TIP_GROWTH) + dtype(2.0 * TIP_GROWTH) * np.asarray(along, dtype)
    total *= dtype(detail / math.sqrt(WAVES))
    total += dtype(1.0)
    np.maximum(total, dtype(0.0), out=total)
    return total


def fade_in(d, factor_values, dtype=np.float64):
    """1 + (m − 1) · clip(d / FLOOR − 1, 0, 1): no detail where a glimmer's density d is under FLOOR (its faint
    outskirts, most of its voxels, which no render tells apart), all of it from 2 · FLOOR, continuous between."""
    blend = np.asarray(d, dtype) * dtype(1.0 / FLOOR) - dtype(1.0)
    np.clip(blend, dtype(0.0), dtype(1.0), out=blend)
    factor_values = factor_values - dtype(1.0)
    factor_values *= blend
    factor_values += dtype(1.0)
    return factor_values


def split(
    point,
    along,
    wavelength,
    phases,
    detail: float,
    dtype=np.float64,
    loose=None,
    age=None,
    directions=None,
    voxel_size=None,
) -> np.ndarray:
    """The split of the tongues' upper parts into licks, Π_j (1 + g w(cos(k_j · (x − γ (p − b)) + ψ_j))), γ =
    SPLIT_FOLLOW, at points given as ``point`` (3, N) x − γ p (metres, x the point, p its chain's closest point,
    b the chain's base, in the grid's own space), ``along`` (N,) the share of the chain (0 base … 1 tip),
    ``wavelength`` (N,) octave 0's, ``phases`` as ``factor``'s rows (the split's are the last SPLIT_WAVES:
    |k| (γ v_j · b + u_j · t) − 2π t / (SPLIT_DRIFT T) + π/2, ``glimmer_phases``), ``loose`` (N,) True where the
    glimmer is detached (a flare: split all along, not only towards its tip), ``age`` (N,) the glimmer's age
    fraction, ``directions`` (SPLIT_WAVES, 3) the waves' v_j in the grid's space (``split_frame``; None: the
    world's, SPLIT_DIRECTIONS), ``voxel_size`` the grid's (None: no fade for resolution). k_j = |k| v_j: the
    waves are horizontal in the world.
    |k_j| = 2π / (SPLIT_SIZE · wavelength); g = SPLIT · min(1, detail) · smoothstep(SPLIT_FROM … 1 of ``along``)
    · smoothstep(SPLIT_LAMINAR of ``wavelength``) · smoothstep(SPLIT_RESOLVED of SPLIT_SIZE · ``wavelength`` /
    ``voxel_size``) · (1 − smoothstep(SPLIT_OLD of ``age``)); w the waves' peaked shape (SPLIT_PEAKING,
    ``split_peak``). It multiplies ``factor`` (and fades in with it, ``fade_in``). Its mean is 1 (its two waves
    are perpendicular, and w's mean is 0) and it is never below 0 (w ≥ −1), so it keeps the fire's density
    without a clip. ``density_compiled._split_python`` is the same arithmetic for one voxel."""
    total = np.ones(np.shape(along), dtype)
    arg = np.empty(np.shape(along), dtype)
    inverse_wavelength = (2.0 * math.pi / np.asarray(wavelength)).astype(dtype)
    ramp = np.clip((np.asarray(along, dtype) - dtype(SPLIT_FROM)) * dtype(1.0 / (1.0 - SPLIT_FROM)), 0.0, 1.0)
    ramp = ramp * ramp * (dtype(3.0) - dtype(2.0) * ramp)
    if loose is not None:
        ramp = np.where(loose, dtype(1.0), ramp)
    ramp *= dtype(SPLIT * min(1.0, detail))
    turbulent = np.clip(
        (np.asarray(wavelength, dtype) - dtype(SPLIT_LAMINAR[0])) * dtype(1.0 / (SPLIT_LAMINAR[1] - SPLIT_LAMINAR[0])),
        0.0,
        1.0,
    )
    ramp *= turbulent * turbulent * (dtype(3.0) - dtype(2.0) * turbulent)
    if voxel_size is not None:
        per = np.asarray(wavelength, dtype) * dtype(SPLIT_SIZE / voxel_size)  # voxels per split wavelength
        resolved = np.clip(
            (per - dtype(SPLIT_RESOLVED[0])) * dtype(1.0 / (SPLIT_RESOLVED[1] - SPLIT_RESOLVED[0])), 0.0, 1.0
        )
        ramp *= resolved * resolved * (dtype(3.0) - dtype(2.0) * resolved)
    if age is not None:
        old = np.clip(
            (np.asarray(age, dtype) - dtype(SPLIT_OLD[0])) * dtype(1.0 / (SPLIT_OLD[1] - SPLIT_OLD[0])), 0.0, 1.0
        )
        ramp *= dtype(1.0) - old * old * (dtype(3.0) - dtype(2.0) * old)
    inverse_split = inverse_wavelength * dtype(1.0 / SPLIT_SIZE)
    *shape, shape_constant = (dtype(h) for h in split_shape())
    peak = split_peak(age, dtype)
    for j in range(SPLIT_WAVES):
        kx, ky, kz = SPLIT_DIRECTIONS[j] if directions is None else directions[j]
        np.multiply(point[0], dtype(kx), out=arg)
        arg += point[1] * dtype(ky)
        arg += point[2] * dtype(kz)
        arg *= inverse_split
        arg += phases[OCTAVES * WAVES + j]
        np.cos(arg, out=arg)
        shaped = arg * shape[0]
        for coefficient in shape[1:]:  # w(cos), Horner's rule (split_shape)
            shaped += coefficient
            shaped *= arg
        shaped += shape_constant
        shaped *= peak
        shaped += arg  # w = c + s h
        shaped *= ramp
        shaped += dtype(1.0)
        total *= shaped
    return total
