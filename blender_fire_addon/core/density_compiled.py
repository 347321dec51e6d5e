"""The density kernel compiled (issue 29): ``density._pairs``' planning (``_plan_slab``) and ``density._evaluate``'s
work (``_evaluate_slab``) for a whole slab, in loops numba compiles.

``core.density`` stays the reference and the fallback: this module imports numba only when a frame is first
voxelized (``slab_kernel``) or a load ahead of it is asked for (``load_in_background``: Blender's interface a second
after it is up, a bake that voxelizes in its own process as it starts), never when the engine is imported, so
Blender's start-up and a Python with numpy alone never load it. The loops are the numpy kernel's arithmetic,
operation for operation in the same float32 and float64 steps (no fastmath: LLVM neither reorders nor fuses them),
and each slab's pairs are evaluated in the order the numpy kernel adds them (``density._compiled_order``), so the
sums are added in the same order: the grids differ from numpy's only where exp, log1p, sin and cos round differently
(this module's float64 series for exp and log, ``_exps`` and ``_logs``, and its float32 polynomials for sin and
cos, ``_sines``, against numpy's float32 functions: an ulp or two), and are the same bit for bit whatever the
threads or the worker processes, as numpy's are; and, with no libm call left in the loops, on every platform.

Which kernel: ``GLIMMER_FIRE_KERNEL`` = ``compiled`` or ``numpy`` forces one; unset, the compiled one when
numba imports and compiles, numpy otherwise. A failed import or compile prints one message and the bake goes on
with numpy (forced ``compiled``, it raises instead, so a test or a farm that asks for it knows).

Compiling takes seconds; numba's cache (``cache=True``) keeps the machine code for later processes. It goes
beside this file (``__pycache__``) when that folder is writable, else in numba's user-wide cache, else in
``CACHE_FALLBACK`` under the system's temporary folder (``_cache_ready``), so an extension installed read-only
still compiles once per machine, not per process. The bake's worker processes (fresh Pythons, not forks:
``bake/pipeline.py``) each load it from there; processes starting together take a lock in that folder while
they compile or load (``_compile_lock``), so the first compiles and the others load what it cached.
"""

from __future__ import annotations

import contextlib
import glob
import importlib.util
import math
import os
import sys
import tempfile
import threading
import time
from dataclasses import dataclass

import numpy as np

KERNEL_VARIABLE = "GLIMMER_FIRE_KERNEL"
"""Environment variable: ``compiled`` or ``numpy`` forces that density kernel (unset or empty: compiled when
numba is there)."""
CACHE_FALLBACK = os.path.join(tempfile.gettempdir(), "glimmer_fire_numba_cache")
"""numba's cache folder when neither the package's folder nor numba's user-wide cache is writable."""

_F32 = np.float32
_ZERO = _F32(0.0)
_ONE = _F32(1.0)
_HALF = _F32(0.5)
_MINUS_HALF = _F32(-0.5)
_MINUS_TWO = _F32(-2.0)
_CLAMP_BIAS = _F32(1 + 2e-6)  # density._CLAMP_BIAS (checked equal by the tests)


def _cody_waite(value, bits=12):
    """``value`` in three float32 parts, the first two of ``bits`` significant bits (so j times them is exact
    for |j| < 2^(24 − bits)), the last the float32 nearest the rest."""
    parts = []
    rest = value
    for _ in range(2):
        mantissa, exponent = math.frexp(rest)
        parts.append(math.ldexp(math.floor(mantissa * 2**bits), exponent - bits))
        rest -= parts[-1]
    return tuple(np.float32(p) for p in (*parts, rest))


_QUARTER_A, _QUARTER_B, _QUARTER_C = _cody_waite(0.5 * math.pi)
"""π/2 in three float32 parts: x − j π/2 in three steps is within float32 rounding of the exact remainder for
|x| < 6000 (j below 2¹², the first two products exact)."""
_TWO_OVER_PI = np.float32(2.0 / math.pi)
_HALF_PI = 0.5 * math.pi
_SINE_TERMS = tuple(np.float32(c) for c in (-1.6666654611e-1, 8.3321608736e-3, -1.9515295891e-4))
_COSINE_TERMS = tuple(np.float32(c) for c in (4.166664568298827e-2, -1.388731625493765e-3, 2.443315711809948e-5))
"""sin r = r + r³ (s₁ + r² (s₂ + r² s₃)) and cos r = 1 − r²/2 + r⁴ (c₁ + r² (c₂ + r² c₃)) on [−π/4, π/4],
float32 minimax coefficients (Cephes' sinf and cosf): with the reduction, within 7.8·10⁻⁸ of sin and cos (float32
spacing below 1: 6·10⁻⁸), and within one float32 step of numpy's float32 np.sin and np.cos (measured on 10⁷
arguments up to ±3000)."""


def _sines_python(values, count, shift=0.0, start=0):
    """sin of ``values[start:start + count]`` + ``shift`` in place (float32 in, out and inside; ``shift`` a whole
    number of quarter turns: π/2 makes them cosines): reduced by the nearest whole quarter turn j (``_QUARTER_A``
    …) to r in [−π/4, π/4], then sin r or cos r by the quadrant j + the shift's, with its sign; straight-line
    arithmetic and selects, so LLVM vectorises the loop in float32 lanes (libm's sinf is a call per value)."""
    s1, s2, s3 = _SINE_TERMS
    c1, c2, c3 = _COSINE_TERMS
    quarters = np.int32(round(shift * (2.0 / math.pi)))
    for n in range(count):
        at = np.uint64(start + n)  # unsigned: the places are then known consecutive (``_WORK``)
        x = values[at]
        j = np.floor(x * _TWO_OVER_PI + _HALF)
        r = x - j * _QUARTER_A
        r = r - j * _QUARTER_B
        r = r - j * _QUARTER_C
        quadrant = (np.int32(j) + quarters) & 3
        r2 = r * r
        p = s3 * r2 + s2
        p = p * r2 + s1
        sine = r + r * r2 * p
        p = c3 * r2 + c2
        p = p * r2 + c1
        cosine = p * (r2 * r2)
        cosine = cosine - r2 * _HALF
        cosine = cosine + _ONE
        value = cosine if quadrant & 1 else sine
        values[at] = -value if quadrant & 2 else value


_LOG_TERMS = tuple(2.0 / (2 * n + 1) for n in range(10))
"""log m = 2 atanh s = Σ 2 s^(2n+1) / (2n + 1), s = (m − 1) / (m + 1): to s¹⁹, within 10⁻¹⁵ of log m for m in
[√½, √2) (|s| ≤ 0.172)."""
_LN2 = math.log(2.0)


def _logs_python(values, bits, count, exponents=None):
    """log of ``values[:count]`` in place (float64, positive and normal): the exponent and the mantissa from
    the bits (``bits`` is ``values`` viewed as int64), the mantissa to [√½, √2), then the series; straight-line
    arithmetic, so LLVM vectorises both loops (libm's log is a call per value). ``exponents``: a float64
    scratch of at least ``count`` (the kernel passes one made once per slab; None: one is made here)."""
    t0, t1, t2, t3, t4, t5, t6, t7, t8, t9 = _LOG_TERMS
    if exponents is None:
        exponents = np.empty(count, np.float64)
    for n in range(count):
        b = bits[n]
        e = (b >> 52) - 1023
        mantissa = (b & 0xFFFFFFFFFFFFF) | 0x3FF0000000000000  # m in [1, 2)
        high = mantissa > 0x3FF6A09E667F3BCD  # m > √2: use m / 2 and e + 1
        bits[n] = mantissa - (0x0010000000000000 if high else 0)
        exponents[n] = np.float64(e + (1 if high else 0))
    for n in range(count):
        m = values[n]
        s = (m - 1.0) / (m + 1.0)
        s2 = s * s
        p = t9
        p = p * s2 + t8
        p = p * s2 + t7
        p = p * s2 + t6
        p = p * s2 + t5
        p = p * s2 + t4
        p = p * s2 + t3
        p = p * s2 + t2
        p = p * s2 + t1
        p = p * s2 + t0
        values[n] = exponents[n] * _LN2 + s * p


_EXP_TERMS = tuple(1.0 / math.factorial(n) for n in range(11))
"""exp r = Σ rⁿ / n! to r¹⁰: within 3.1·10⁻¹³ of exp r, relatively, for |r| ≤ ½ ln 2 (the first term left out,
r¹¹ / 11!, is below 2.2·10⁻¹³ there, exp r above 0.7): 2·10⁵ times finer than float32's spacing."""
_LN2_HIGH = 6.93147180369123816490e-01  # ln 2 in two parts (fdlibm's): k · _LN2_HIGH is exact for |k| < 2²⁰
_LN2_LOW = 1.90821492927058770002e-10
_INVERSE_LN2 = 1.0 / math.log(2.0)


def _exps_python(values, count, poly, scale, scale_bits):
    """exp of the float32 ``values[:count]`` in place, in float64 inside, rounded once to float32 (so within
    half a float32 ulp but where the float64 result is within 3·10⁻¹³ of halfway: libm's expf is within 0.502 ulp,
    numpy's float32 exp within 1 ulp): x = k ln 2 + r, |r| ≤ ½ ln 2, exp x = 2ᵏ exp r, 2ᵏ made from its bits
    (``scale_bits`` is ``scale`` viewed as int64; ``poly`` and ``scale`` float64 scratch of ``count``).
    Straight-line arithmetic, so LLVM vectorises both loops (libm's expf is a call per value). x is taken
    within [−700, 0] first (the kernel's exponents are ≤ 0: −inf past the box gives exp(−700), 0 in float32;
    NaN stays NaN)."""
    c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10 = _EXP_TERMS
    for n in range(count):
        x = np.float64(values[n])
        x = max(x, -700.0)
        x = min(x, 0.0)
        k = np.floor(x * _INVERSE_LN2 + 0.5)
        r = x - k * _LN2_HIGH
        r = r - k * _LN2_LOW
        p = c10
        p = p * r + c9
        p = p * r + c8
        p = p * r + c7
        p = p * r + c6
        p = p * r + c5
        p = p * r + c4
        p = p * r + c3
        p = p * r + c2
        p = p * r + c1
        p = p * r + c0
        poly[n] = p
        scale_bits[n] = (np.int64(k) + 1023) << 52  # 2ᵏ, k in [−1010, 0]
    for n in range(count):
        values[n] = np.float32(poly[n] * scale[n])


def _split_strength_python(c, wavelength, age):
    """The glimmer's own factors of ``flame_detail.split``'s ramp g, float32, in numpy's steps: (strength,
    turbulent, resolved, kept, and the waves' peaking s) for its octave-0 ``wavelength`` and ``age`` fraction;
    ``c`` the split's constants (float64, as ``density._split_arguments`` makes them). Where one of the first
    four is 0 every 1 + g w of the glimmer is 1."""
    turbulent = (wavelength - np.float32(c[3])) * np.float32(c[4])
    turbulent = min(max(turbulent, _ZERO), _ONE)
    turbulent = turbulent * turbulent * (_F32(3.0) - _F32(2.0) * turbulent)
    resolved = wavelength * np.float32(c[11])  # voxels per split wavelength
    resolved = (resolved - np.float32(c[9])) * np.float32(c[10])
    resolved = min(max(resolved, _ZERO), _ONE)
    resolved = resolved * resolved * (_F32(3.0) - _F32(2.0) * resolved)
    old = (age - np.float32(c[5])) * np.float32(c[6])
    old = min(max(old, _ZERO), _ONE)
    kept = _ONE - old * old * (_F32(3.0) - _F32(2.0) * old)
    old = (age - np.float32(c[18])) * np.float32(c[19])  # flame_detail.split_peak
    old = min(max(old, _ZERO), _ONE)
    peak = np.float32(c[17]) * (_ONE - old * old * (_F32(3.0) - _F32(2.0) * old))
    return np.float32(c[0]), turbulent, resolved, kept, peak


def _split_python(detailed, chain_length, loose, strength, inverse, phase, g, c, k, work, arguments):
    """``flame_detail.split``, Π_j (1 + g w(cos(k_j · p + ψ_j))), at a pair's ``detailed`` hits, into ``work``'s
    ``_FACTOR`` row (float32): their points p = x − γ (closest point) in its ``_SPLIT_X`` … rows (float32, formed
    in float64 as numpy's), their kt (``_KT``) along the chain of ``chain_length`` segments, ``loose`` (a flare),
    ``strength`` the glimmer's factors of g (``_split_strength``), ``inverse`` 2π / octave 0's wavelength,
    ``phase`` the glimmers' phases (the split's rows are the last SPLIT_WAVES, column ``g``), ``c`` the split's
    constants and ``k`` its waves' directions in the grid's space (float32, as ``density._split_arguments`` makes
    them); the cosines' arguments from ``work[arguments]`` on. The same float32 steps as numpy's, in its order,
    but for the cosines: all the pair's at once (``_sines`` shifted by π/2), in loops over the hits that LLVM
    vectorises; numpy's float32 cos rounds within an ulp of them."""
    share_from = np.float32(c[1])
    share_scale = np.float32(c[2])
    power, turbulent, resolved, kept, peak = strength
    for m in range(detailed):
        share = work[np.uint64(_KT + m)] / chain_length
        ramp = (share - share_from) * share_scale
        ramp = min(max(ramp, _ZERO), _ONE)
        ramp = ramp * ramp * (_F32(3.0) - _F32(2.0) * ramp)
        ramp = _ONE if loose else ramp
        ramp = ramp * power
        ramp = ramp * turbulent
        ramp = ramp * resolved
        ramp = ramp * kept
        work[np.uint64(_RAMP + m)] = ramp
    inverse_split = inverse * np.float32(c[7])
    waves = k.shape[0]
    first = phase.shape[0] - waves
    for j in range(waves):
        kx = k[j, 0]
        ky = k[j, 1]
        kz = k[j, 2]
        shift = phase[first + j, g]
        base = arguments + j * detailed
        for m in range(detailed):
            arg = work[np.uint64(_SPLIT_X + m)] * kx
            arg = arg + work[np.uint64(_SPLIT_Y + m)] * ky
            arg = arg + work[np.uint64(_SPLIT_Z + m)] * kz
            arg = arg * inverse_split
            arg = arg + shift
            work[np.uint64(base + m)] = arg
    _sines(work, detailed * waves, _HALF_PI, arguments)  # cos
    h4 = np.float32(c[12])  # the waves' shape w = c + s h (flame_detail.split_shape), Horner's rule
    h3 = np.float32(c[13])
    h2 = np.float32(c[14])
    h1 = np.float32(c[15])
    h0 = np.float32(c[16])
    for m in range(detailed):
        work[np.uint64(_FACTOR + m)] = _ONE
    for j in range(waves):  # a wave at a time, the hits innermost: a loop LLVM vectorises (the same products)
        base = arguments + j * detailed
        for m in range(detailed):
            cosine = work[np.uint64(base + m)]
            arg = cosine * h4
            arg = (arg + h3) * cosine
            arg = (arg + h2) * cosine
            arg = (arg + h1) * cosine
            arg = arg + h0
            arg = arg * peak
            arg = arg + cosine
            arg = arg * work[np.uint64(_RAMP + m)]
            arg = arg + _ONE
            work[np.uint64(_FACTOR + m)] = work[np.uint64(_FACTOR + m)] * arg


def _axis_terms_python(centre, outside, seg_mid, slopes, g, s, sq, pr, sq_yz, pr_yz):
    """A brick's per-axis terms for glimmer ``g``'s segment ``s``: |x − m|² (inf past the box) and the
    projection τ, float64 → float32 (``centre`` and ``outside`` the brick's voxel centres and past-the-box terms,
    (3, 4)), and their y + z sums over a (4, 4) face (density._evaluate's steps)."""
    for a in range(3):
        mid = seg_mid[g, s, a]
        slope = slopes[g, s, a]
        for i in range(4):
            o = centre[a, i] - mid
            sq[a, i] = np.float32(o * o + outside[a, i])
            pr[a, i] = np.float32(o * slope)
    for j in range(4):
        for k in range(4):
            sq_yz[j * 4 + k] = sq[1, j] + sq[2, k]
            pr_yz[j * 4 + k] = pr[1, j] + pr[2, k]


def _candidate_python(dd, t_raw, l2):
    """One voxel's (r², t) on one segment from |x − m|² ``dd``, the projection ``t_raw`` and |u|² ``l2``:
    t = τ clamped to [−½, ½], r² = |x − m|² + |u|² t (t − 2 τ), times 1 + ε where t is clamped (it then competes
    at r² · (1 + ε), see density._evaluate); a select, not a branch (times 1 is exact)."""
    t = min(max(t_raw, _MINUS_HALF), _HALF)
    r2 = t_raw * _MINUS_TWO
    r2 = r2 + t
    r2 = r2 * t
    r2 = r2 * l2
    r2 = r2 + dd
    r2 = r2 * (_CLAMP_BIAS if t != t_raw else _ONE)
    return r2, t


def _closest_python(centre, outside, seg_mid, slopes, len2, g, s, sq, pr, sq_yz, pr_yz, best, best_kt, first):
    """Segment ``s`` of glimmer ``g`` against the brick's 64 voxels: its (r², kt) in ``best``/``best_kt`` where it is
    closer than what they hold, or everywhere when it is its run's ``first`` (a constant where this is inlined, so
    the branch folds away: the comparisons are selects and LLVM vectorises the 16 voxels of a brick's row)."""
    _axis_terms(centre, outside, seg_mid, slopes, g, s, sq, pr, sq_yz, pr_yz)
    l2 = len2[g, s]
    kt_segment = np.float32(s + 0.5)
    for i in range(4):
        sx = sq[0, i]
        px = pr[0, i]
        for jk in range(16):
            v = i * 16 + jk
            r2, t = _candidate(sx + sq_yz[jk], px + pr_yz[jk], l2)
            if first:
                best[v] = r2
                best_kt[v] = t + kt_segment
            else:
                closer = r2 < best[v]
                best[v] = r2 if closer else best[v]
                best_kt[v] = (t + kt_segment) if closer else best_kt[v]


_logs = _logs_python  # replaced by its compiled version before _evaluate_slab is compiled (``_compile``)
_exps = _exps_python  # replaced by its compiled version before _evaluate_slab is compiled (``_compile``)
_axis_terms = _axis_terms_python  # replaced by its compiled version before _evaluate_slab is compiled
_candidate = _candidate_python  # replaced by its compiled version before _evaluate_slab is compiled
_closest = _closest_python  # replaced by its compiled version before _evaluate_slab is compiled
_sines = _sines_python  # replaced by its compiled version before _evaluate_slab is compiled (``_compile``)
_split = _split_python  # replaced by its compiled version before _evaluate_slab is compiled (``_compile``)
_split_strength = _split_strength_python  # replaced by its compiled version before _evaluate_slab is compiled


def _evaluate_slab(
    order,
    rows,
    tile,
    brick,
    first,
    count,
    coords,
    brick_origin,
    voxel_in_tile,
    seg_mid,
    slopes,
    len2,
    seg_start,
    seg_dir,
    n_segments,
    amplitude,
    sigma2,
    profile_scale,
    profile_offset,
    peak_kept,
    narrowing,
    youth,
    youth_loss,
    vel_start,
    vel_delta,
    dmin,
    h,
    limit,
    cutoff,
    filter2,
    detail_on,
    detail_strength,
    detail_floor,
    inverse_floor,
    max_amplitude,
    inverse_wavelength,
    detail_phase,
    detail_weight,
    wave_vectors,
    chain_cycles,
    tip_base,
    tip_growth,
    split_constants,
    split_directions,
    wavelength,
    shell_gain,
    shell_hollow,
    sums,
):
    """Every pair of the slab, in ``order``: the closest segment of its run to each voxel of its brick, the
    glimmer's d there (width profile, prefilter, cutoff, detail), its six weights added into ``sums`` (6, T,
    512; or its first three into (3, T, 512), for a frame without velocity). Returns the contributions (voxels a
    glimmer reached). The arithmetic mirrors ``density._evaluate`` and ``flame_detail.factor``/``fade_in`` step
    by step; the comments name the numpy lines they stand for."""
    contributions = 0
    best = np.empty(64, np.float32)
    best_kt = np.empty(64, np.float32)
    d_all = np.empty(64, np.float32)
    profile_all = np.empty(64, np.float32)
    seg_all = np.empty(64, np.int64)
    along_all = np.empty(64, np.float32)
    young_all = np.empty(64, np.float32)
    exp_scratch = np.empty((2, 64), np.float64)
    exp_scale_bits = exp_scratch[1].view(np.int64)
    centre = np.empty((3, 4), np.float64)
    outside = np.empty((3, 4), np.float64)
    sq = np.empty((3, 4), np.float32)
    pr = np.empty((3, 4), np.float32)
    sq_yz = np.empty(16, np.float32)
    pr_yz = np.empty(16, np.float32)
    hit_voxel = np.empty(64, np.int64)
    hit_d = np.empty(64, np.float32)
    hit_seg = np.empty(64, np.int64)
    hit_along = np.empty(64, np.float32)
    hit_young = np.empty(64, np.float32)
    hit_profile = np.empty(64, np.float32)
    shell_on = shell_hollow > _ZERO
    logs = np.empty(128, np.float64)
    log_bits = logs.view(np.int64)
    log_exponents = np.empty(128, np.float64)
    detail_scratch = _detail_scratch(detail_weight.shape[0], wave_vectors.shape[1], split_directions.shape[0])
    filtered = filter2 > 0.0
    velocity_sums = sums.shape[0] > 3  # three channels only: a frame whose file has no velocity grid
    flat_sums = sums.reshape(-1)
    channel_stride = np.uint64(sums.shape[1] * sums.shape[2])
    brick_voxels = np.ascontiguousarray(voxel_in_tile.T)  # (8, 64): a brick's voxels' places in its tile
    filter2_32 = np.float32(filter2)
    filter4_32 = np.float32(filter2 * filter2)
    q = -narrowing
    for p in range(order.shape[0]):
        pair = order[p]
        g = rows[pair]
        b = brick[pair]
        t_index = tile[pair]
        o0 = coords[t_index, 0] * 8 + brick_origin[b, 0]
        o1 = coords[t_index, 1] * 8 + brick_origin[b, 1]
        o2 = coords[t_index, 2] * 8 + brick_origin[b, 2]
        # The brick's voxel centres per axis and past-the-box terms (inf: no density there): the same for every
        # segment of the run, so taken once per pair (the same float64 steps as numpy's).
        for i in range(4):
            centre[0, i] = dmin[0] + (o0 + i + 0.5) * h
            outside[0, i] = math.inf if o0 + i >= limit[0] else 0.0
            centre[1, i] = dmin[1] + (o1 + i + 0.5) * h
            outside[1, i] = math.inf if o1 + i >= limit[1] else 0.0
            centre[2, i] = dmin[2] + (o2 + i + 0.5) * h
            outside[2, i] = math.inf if o2 + i >= limit[2] else 0.0
        # The run's first segment is the best so far; each later one replaces it where it is closer. The
        # comparisons are selects (no branch), so LLVM vectorises the 16 voxels of a row of the brick.
        _closest(centre, outside, seg_mid, slopes, len2, g, first[pair], sq, pr, sq_yz, pr_yz, best, best_kt, True)
        for level in range(1, count[pair]):
            s = first[pair] + level
            _closest(centre, outside, seg_mid, slopes, len2, g, s, sq, pr, sq_yz, pr_yz, best, best_kt, False)
        # Per voxel: width profile, prefilter, d, its segment and youth, in straight-line float32 arithmetic
        # over all 64 (no branch: LLVM vectorises it); the exponent's exp by ``_exps`` between the two loops.
        segments_here = n_segments[g]
        last_segment = np.float32(segments_here - 1)
        scale = profile_scale[g]
        offset = profile_offset[g]
        s2 = sigma2[g]
        mu = peak_kept[g]
        a = amplitude[g]
        yg = youth[g]
        loss = youth_loss[g]
        for v in range(64):
            kt = best_kt[v]
            r2 = best[v]
            clamped = np.float32(int(kt)) == kt  # the winner clamped to a segment end: undo its 1 + ε
            r2 = r2 / _CLAMP_BIAS if clamped else r2
            r2 = max(r2, _ZERO)
            x = _profile_width2(kt, scale, offset, q, s2)
            if filtered:
                spread = x + filter2_32
                spread = filter4_32 / spread
                spread = spread + x
                share = x / spread
                share = share * (_ONE - mu)
                share = share + mu
            else:
                spread = x
                share = _ONE  # exp(e) · 1 is exp(e): the same d as numpy's unfiltered one
            e = r2 / spread
            d_all[v] = e * _MINUS_HALF
            best[v] = share  # best's r² is spent: it holds the share until d is made
        # (A loop of its own: with more arrays LLVM's checks that they do not overlap are too many to vectorise.)
        for v in range(64):
            kt = best_kt[v]
            seg_f = min(np.float32(int(kt)), last_segment)  # floor: kt ≥ 0
            seg_all[v] = int(seg_f)
            along_all[v] = kt - seg_f
            young_all[v] = yg * (_ONE - loss * kt)
        _exps(d_all, 64, exp_scratch[0], exp_scratch[1], exp_scale_bits)
        for v in range(64):
            profile_all[v] = d_all[v]  # exp(−r²/2S), the glimmer's own profile (the flame's shell)
            d = d_all[v] * best[v]
            d_all[v] = d * a
        # The hits (d ≥ cutoff), in voxel order (numpy's order within a pair): each voxel written in the next
        # free place every time, counted only where d reaches the cutoff (no branch to mispredict).
        hits = 0
        for v in range(64):
            d = d_all[v]
            hit_voxel[hits] = v
            hit_d[hits] = d
            hit_seg[hits] = seg_all[v]
            hit_along[hits] = along_all[v]
            hit_young[hits] = young_all[v]
            hit_profile[hits] = profile_all[v]
            hits += d >= cutoff
        contributions += hits
        if detail_on and hits:  # the split's arguments in one tuple: past 30, CPython calls by *args (not inlined)
            _detail(
                hits, hit_voxel, hit_d, hit_seg, hit_along, best_kt, g, o0, o1, o2, dmin, h, seg_start, seg_dir,
                segments_here, detail_strength, detail_floor, inverse_floor, max_amplitude, inverse_wavelength,
                detail_phase, detail_weight, wave_vectors, chain_cycles, tip_base, tip_growth, detail_scratch,
                (split_constants, split_directions, wavelength, profile_offset[g] > 0, _ONE - youth[g]),
            )  # fmt: skip
        # −log1p(−d) as −log(1 − d) in float64 (1 − d is exact there for a float32 d), both logs of every hit
        # in one vectorised pass: the d's in [0, half), the flame's in [half, 2 half), half a multiple of 16 (the
        # rest log 1) so no value falls to the vector loops' scalar tails.
        half = (hits + 15) & ~15
        for n in range(half):
            d = hit_d[n] if n < hits else _ZERO
            young = hit_young[n] if n < hits else _ZERO
            logs[n] = 1.0 - np.float64(d)
            young_d = d * young
            if shell_on:  # density._evaluate's luminous shell: d · youth · (G − G·K · p), at most d
                profile = hit_profile[n] if n < hits else _ZERO
                young_d = min(young_d * (shell_gain - shell_hollow * profile), d)
            logs[half + n] = 1.0 - np.float64(young_d)
        _logs(logs, log_bits, 2 * half, log_exponents)
        # Into the flat sums by unsigned indices (no wraparound test per access): the tile's first voxel in
        # channel 0, then a channel's stride on.
        tile_base = np.uint64(t_index * 512)
        for n in range(hits):
            at = tile_base + np.uint64(brick_voxels[b, hit_voxel[n]])
            young = hit_young[n]
            w0 = np.float32(-logs[n])
            w1 = np.float32(-logs[half + n])
            flat_sums[at] += w0
            flat_sums[at + channel_stride] += w1
            flat_sums[at + 2 * channel_stride] += w0 * young
        if velocity_sums:
            for n in range(hits):
                at = tile_base + np.uint64(brick_voxels[b, hit_voxel[n]])
                seg = hit_seg[n]
                along = hit_along[n]
                w0 = np.float32(-logs[n])
                for c in range(3):
                    velocity = vel_start[g, seg, c] + along * vel_delta[g, seg, c]
                    flat_sums[at + np.uint64(3 + c) * channel_stride] += w0 * velocity
    return contributions


_HITS = 64
"""A pair's most hits (its brick's voxels): the length of each of ``_detail``'s rows of ``_WORK``."""
_DX, _DY, _DZ, _KT, _D, _TOTAL, _OCTAVE, _SPLIT_X, _SPLIT_Y, _SPLIT_Z, _RAMP, _FACTOR = (
    row * _HITS for row in range(12)
)
_WORK = 12 * _HITS
"""``_detail``'s float32 work array (``_detail_scratch``): per detailed hit, rows of ``_HITS`` at these offsets
(its offset from the chain, kt, d, the sums, the split's point, ramp and factor), then from ``_WORK`` the
wrinkles' sines and the split's cosines. One array, not one per row: numba takes and drops a reference to each
array an inlined function binds (an atomic add each), and with a row each that was most of the detail's cost
per pair (0.13 of its 0.17 s of a core at Tempest 256). Its places are unsigned where an offset is added
(``np.uint64``): a signed one may wrap, and LLVM then neither knows them consecutive nor vectorises the loop."""


def _detail_python(
    hits, hit_voxel, hit_d, hit_seg, hit_along, best_kt, g, o0, o1, o2, dmin, h, seg_start, seg_dir,
    segments_here, detail_strength, detail_floor, inverse_floor, max_amplitude, inverse_wavelength,
    detail_phase, detail_weight, wave_vectors, chain_cycles, tip_base, tip_growth, scratch,
    split,
):  # fmt: skip
    """flame_detail.factor times flame_detail.split, and fade_in, for one pair's hits (``hit_d[:hits]``
    multiplied in place), where d reaches the detail's floor; ``scratch`` is ``_detail_scratch``'s; ``split``
    the split's constants, its waves' directions and the glimmers' octave-0 wavelengths (as
    ``density._split_arguments`` makes them), whether the glimmer is a flare and its age fraction (float32).
    The per-voxel detail factor, in one place."""
    work, places = scratch
    split_constants, split_directions, wavelength, loose, age = split
    octaves = detail_weight.shape[0]
    waves = wave_vectors.shape[1]
    strength = _split_strength(split_constants, wavelength[g], age)
    # The glimmer's split is off (each of its 1 + g cos is 1) where one of its ramp's own factors is 0.
    splitting = strength[0] != _ZERO and strength[1] != _ZERO and strength[2] != _ZERO and strength[3] != _ZERO
    follow = split_constants[8]
    # Each hit's offset from the chain first (and the split's point); then per wave (its constants read once per
    # pair) the arguments of all those hits (float32, as numpy), their sines (``_sines``) and the sums, in loops
    # over the hits that LLVM vectorises; then the split (``_split``), the fade, and the hits' d. ``places``:
    # the detailed hits' places among the hits, then the octaves in use.
    used = 0
    for o in range(octaves):
        if detail_weight[o, g] != 0:  # octaves this glimmer's grid does not resolve add nothing
            places[_HITS + used] = o
            used += 1
    per_voxel = used * waves
    inverse = inverse_wavelength[g]
    detailed = 0
    for n in range(hits):  # the hits the detail reaches, without a branch: their places, then their offsets
        places[detailed] = n
        detailed += 1 if hit_d[n] >= detail_floor else 0
    for m in range(detailed):
        n = places[m]
        v = hit_voxel[n]
        seg = hit_seg[n]
        along = hit_along[n]
        x = dmin[0] + (o0 + (v >> 4) + 0.5) * h  # the voxel's centre
        y = dmin[1] + (o1 + ((v >> 2) & 3) + 0.5) * h
        z = dmin[2] + (o2 + (v & 3) + 0.5) * h
        sx = seg_start[g, seg, 0]
        sy = seg_start[g, seg, 1]
        sz = seg_start[g, seg, 2]
        ux = seg_dir[g, seg, 0]
        uy = seg_dir[g, seg, 1]
        uz = seg_dir[g, seg, 2]
        work[_DX + m] = np.float32(x - sx - along * ux)
        work[_DY + m] = np.float32(y - sy - along * uy)
        work[_DZ + m] = np.float32(z - sz - along * uz)
        if splitting:  # x − γ p, the split's point (flame_detail.split)
            work[_SPLIT_X + m] = np.float32(x - follow * (sx + along * ux))
            work[_SPLIT_Y + m] = np.float32(y - follow * (sy + along * uy))
            work[_SPLIT_Z + m] = np.float32(z - follow * (sz + along * uz))
        work[_KT + m] = best_kt[v]
        work[_D + m] = hit_d[n]
    for u in range(used):
        o = places[_HITS + u]
        cycles = chain_cycles[o]
        for wave in range(waves):
            kx = wave_vectors[o, wave, 0]
            ky = wave_vectors[o, wave, 1]
            kz = wave_vectors[o, wave, 2]
            phase = detail_phase[o * waves + wave, g]
            base = _WORK + (u * waves + wave) * detailed
            for m in range(detailed):
                arg = work[np.uint64(_DX + m)] * kx
                arg = arg + work[np.uint64(_DY + m)] * ky
                arg = arg + work[np.uint64(_DZ + m)] * kz
                arg = arg * inverse
                arg = arg + cycles * work[np.uint64(_KT + m)]
                arg = arg + phase
                work[np.uint64(base + m)] = arg
    _sines(work, detailed * per_voxel, 0.0, _WORK)
    chain_length = np.float32(segments_here)
    for m in range(detailed):
        work[np.uint64(_TOTAL + m)] = _ZERO
    for u in range(used):  # the hits innermost, so LLVM vectorises the loops (the same sums, in numpy's order)
        weight = detail_weight[places[_HITS + u], g]
        for m in range(detailed):
            work[np.uint64(_OCTAVE + m)] = _ZERO
        for wave in range(waves):
            base = _WORK + (u * waves + wave) * detailed
            for m in range(detailed):
                work[np.uint64(_OCTAVE + m)] = work[np.uint64(_OCTAVE + m)] + work[np.uint64(base + m)]
        for m in range(detailed):
            work[np.uint64(_TOTAL + m)] = work[np.uint64(_TOTAL + m)] + work[np.uint64(_OCTAVE + m)] * weight
    if splitting:  # flame_detail.split, the tongues' upper parts into licks (its cosines after the sines)
        _split(
            detailed, chain_length, loose, strength, inverse, detail_phase, g, split_constants, split_directions,
            work, _WORK + detailed * per_voxel,
        )  # fmt: skip
    else:
        for m in range(detailed):
            work[np.uint64(_FACTOR + m)] = _ONE
    for m in range(detailed):
        d = work[np.uint64(_D + m)]
        total = work[np.uint64(_TOTAL + m)]
        chain_share = work[np.uint64(_KT + m)] / chain_length
        total = total * (tip_base + tip_growth * chain_share)
        total = total * detail_strength
        total = total + _ONE
        total = max(total, _ZERO)
        total = total * work[np.uint64(_FACTOR + m)]
        blend = d * inverse_floor - _ONE  # flame_detail.fade_in
        blend = min(max(blend, _ZERO), _ONE)
        fade = total - _ONE
        fade = fade * blend
        fade = fade + _ONE
        work[np.uint64(_TOTAL + m)] = min(d * fade, max_amplitude)
    for m in range(detailed):
        hit_d[places[m]] = work[_TOTAL + m]


def _detail_scratch_python(octaves, waves, split_waves):
    """The arrays ``_detail`` works in, made once per slab: its float32 rows and sines (``_WORK``), and its int64
    places (the detailed hits', then the octaves in use)."""
    return (
        np.empty(_WORK + _HITS * (octaves * waves + split_waves), np.float32),
        np.empty(_HITS + octaves, np.int64),
    )


def _profile_width2_python(kt, scale, offset, q, sigma2):
    """The width profile's x = (w σ)² at kt along the chain (float32, density._evaluate's steps)."""
    w = abs(kt * scale - offset)
    w = w * q
    w = w + _ONE
    x = w * w
    return x * sigma2


def _segment_python(seg_start, seg_dir, inverse_length2, g, k):
    """Glimmer ``g``'s segment ``k`` as ``_offset`` takes it: (start x, y, z, direction x, y, z, 1 / length²),
    read once into locals before a loop over points (LLVM keeps them in registers there)."""
    return (
        seg_start[g, k, 0],
        seg_start[g, k, 1],
        seg_start[g, k, 2],
        seg_dir[g, k, 0],
        seg_dir[g, k, 1],
        seg_dir[g, k, 2],
        inverse_length2[g, k],
    )


def _offset_python(px, py, pz, sx, sy, sz, ux, uy, uz, inverse_length2):
    """density._bounds' first steps for one point and one segment: (square, l1) of the offset v from the
    segment's closest point, |v|² and |v|₁, in its float64 steps."""
    ox = px - sx
    oy = py - sy
    oz = pz - sz
    along = ox * ux
    along = along + oy * uy
    along = along + oz * uz
    along = along * inverse_length2
    along = min(max(along, 0.0), 1.0)
    ox = ox - along * ux
    oy = oy - along * uy
    oz = oz - along * uz
    l1 = abs(ox)
    l1 = l1 + abs(oy)
    l1 = l1 + abs(oz)
    square = ox * ox
    square = square + oy * oy
    square = square + oz * oz
    return square, l1


def _near_far_python(square, l1, half):
    """density._bounds' (near, far) from ``_offset``'s (square, l1), in its float64 steps."""
    far = math.sqrt(square + (2.0 * half) * l1 + 3.0 * half * half)
    distance = math.sqrt(square)
    slope = l1 / distance
    if not slope <= _SQRT3:  # np.fmin(l1 / D, √3): also 0 / 0 and x / 0
        slope = _SQRT3
    return distance - half * slope, far


def _beyond_square_python(reach, half):
    """The squared distance to a segment beyond which the cube of half side ``half`` around a point is surely
    beyond ``reach`` of it: with the point's squared distance ``square`` above it (``not square > bound`` is
    "may reach"), its near bound D − half·min(|v|₁/D, √3) ≥ D − half·√3 is then above ``reach`` (a margin of
    10⁻⁹ over float rounding), so the exact bound (two square roots) need not be taken to know. Infinite for an
    infinite reach, NaN for a NaN one: no square is beyond it (the exact test decides). Per segment, so the
    planner takes it once for a row of tiles or a tile's 8 bricks."""
    return ((reach + half * _SQRT3) * (1.0 + 1e-9)) ** 2


_SQRT3 = math.sqrt(3.0)
_detail_scratch = _detail_scratch_python  # replaced by its compiled version before _evaluate_slab is compiled
_detail = _detail_python  # replaced by its compiled version before _evaluate_slab is compiled
_profile_width2 = _profile_width2_python  # replaced by its compiled version before _evaluate_slab is compiled
_segment = _segment_python  # replaced by its compiled version before _plan_slab is compiled
_offset = _offset_python  # replaced by its compiled version before _plan_slab is compiled
_near_far = _near_far_python  # replaced by its compiled version before _plan_slab is compiled
_beyond_square = _beyond_square_python  # replaced by its compiled version before _plan_slab is compiled


def _plan_slab(
    glimmers,
    box_origin,
    box_shape,
    slab_start,
    slab_stop,
    n_segments,
    seg_start,
    seg_dir,
    inverse_length2,
    reach,
    dmin,
    h,
    brick_origin,
    out_rows,
    out_tile,
    out_brick,
    out_first,
    out_count,
):
    """density._pairs' tile and brick stages for the slab's glimmers ``glimmers`` (in _tiles' order): the
    (glimmer, tile, brick, first segment, run) pairs into the ``out_`` arrays, in the order ``_pairs`` returns
    them. Returns how many there are: when that is more than the arrays hold, only the first fit (the caller
    makes arrays of that size and asks again)."""
    tile_half = 0.5 * (8 - 1) * h
    brick_half = 0.5 * (4 - 1) * h
    segments = seg_start.shape[1]
    near = np.empty(segments, np.float64)
    far = np.empty(segments, np.float64)
    brick_x = np.empty(8, np.float64)  # the tile's bricks' centres
    brick_y = np.empty(8, np.float64)
    brick_z = np.empty(8, np.float64)
    brick_square = np.empty(segments * 8, np.float64)  # per segment of the run, its 8 bricks'
    brick_l1 = np.empty(segments * 8, np.float64)
    brick_near = np.empty(segments * 8, np.float64)
    brick_far = np.empty(segments * 8, np.float64)
    brick_far_min = np.empty(8, np.float64)  # per brick, the least far bound over the tile's run
    brick_reachable = np.empty(8, np.bool_)  # per brick, some segment of the tile's run may reach it
    row_square = np.empty(segments * 64, np.float64)  # per segment, a row of tiles' (grown for longer rows)
    row_l1 = np.empty(segments * 64, np.float64)
    row_close = np.empty(64, np.bool_)
    made = 0
    capacity = out_rows.shape[0]
    for n in range(glimmers.shape[0]):
        g = glimmers[n]
        lo0 = max(box_origin[g, 0] >> 3, slab_start)
        hi0 = min((box_origin[g, 0] + box_shape[g, 0] - 1) >> 3, slab_stop - 1)
        lo1 = box_origin[g, 1] >> 3
        hi1 = (box_origin[g, 1] + box_shape[g, 1] - 1) >> 3
        lo2 = box_origin[g, 2] >> 3
        hi2 = (box_origin[g, 2] + box_shape[g, 2] - 1) >> 3
        count = n_segments[g]
        row = hi2 - lo2 + 1  # a row of the box's tiles along axis 2: their offsets in one straight loop
        if row > row_close.shape[0] or row * segments > row_square.shape[0]:
            row_square = np.empty(row * segments, np.float64)
            row_l1 = np.empty(row * segments, np.float64)
            row_close = np.empty(row, np.bool_)
        for t0 in range(lo0, hi0 + 1):
            c0 = dmin[0] + (t0 * 8 + 4.0) * h
            for t1 in range(lo1, hi1 + 1):
                c1 = dmin[1] + (t1 * 8 + 4.0) * h
                # Per segment, the row's tile centres' offsets (contiguous, LLVM vectorises the loop), then
                # per tile whether some segment may reach it (``_beyond_square``, once per segment;
                # else the tile is not kept: no square root). The same float64 steps per tile and segment.
                for k in range(count):
                    sx, sy, sz, ux, uy, uz, il2 = _segment(seg_start, seg_dir, inverse_length2, g, k)
                    base = k * row
                    for i in range(row):
                        c2 = dmin[2] + ((lo2 + i) * 8 + 4.0) * h
                        square, l1 = _offset(c0, c1, c2, sx, sy, sz, ux, uy, uz, il2)
                        row_square[base + i] = square
                        row_l1[base + i] = l1
                for i in range(row):
                    row_close[i] = False
                for k in range(count):
                    beyond = _beyond_square(reach[g, k], tile_half)
                    base = k * row
                    for i in range(row):
                        row_close[i] |= not row_square[base + i] > beyond
                for i in range(row):
                    if not row_close[i]:
                        continue
                    t2 = lo2 + i
                    kept = False
                    far_min = math.inf
                    for k in range(count):
                        a, b = _near_far(row_square[k * row + i], row_l1[k * row + i], tile_half)
                        if math.isinf(reach[g, k]):
                            a = math.inf
                            b = math.inf
                        near[k] = a
                        far[k] = b
                        if a <= reach[g, k]:
                            kept = True
                        far_min = min(far_min, b)
                    if not kept:
                        continue
                    limit = far_min * (1 + 1e-6) + 1e-9 * h
                    first = -1
                    last = -1
                    for k in range(count):
                        if near[k] <= limit:
                            if first < 0:
                                first = k
                            last = k
                    # The tile's bricks, against the tile's run: per segment of the run its 8 bricks' offsets,
                    # then all their bounds in one straight-line loop over contiguous arrays (LLVM vectorises
                    # it: the square roots and the division 8 at a time, where one brick at a time they were
                    # scalar; a brick no segment comes close to gets bounds it does not use), then each
                    # brick's run. The same float64 steps per brick and segment as before: the same pairs.
                    corner0 = dmin[0] + t0 * (8 * h)
                    corner1 = dmin[1] + t1 * (8 * h)
                    corner2 = dmin[2] + t2 * (8 * h)
                    for brick in range(8):
                        brick_x[brick] = corner0 + (brick_origin[brick, 0] + 2.0) * h
                        brick_y[brick] = corner1 + (brick_origin[brick, 1] + 2.0) * h
                        brick_z[brick] = corner2 + (brick_origin[brick, 2] + 2.0) * h
                    for k in range(first, last + 1):
                        sx, sy, sz, ux, uy, uz, il2 = _segment(seg_start, seg_dir, inverse_length2, g, k)
                        base = (k - first) * 8
                        for brick in range(8):
                            square, l1 = _offset(
                                brick_x[brick], brick_y[brick], brick_z[brick], sx, sy, sz, ux, uy, uz, il2
                            )
                            brick_square[base + brick] = square
                            brick_l1[base + brick] = l1
                    for j in range((last + 1 - first) * 8):
                        a, b = _near_far(brick_square[j], brick_l1[j], brick_half)
                        brick_near[j] = a
                        brick_far[j] = b
                    # Per brick, over the tile's run: whether some segment may reach it (``_beyond_square``,
                    # once per segment) and its least far bound, the 8 bricks side by side.
                    for brick in range(8):
                        brick_reachable[brick] = False
                        brick_far_min[brick] = math.inf
                    for k in range(first, last + 1):
                        beyond = _beyond_square(reach[g, k], brick_half)
                        base = (k - first) * 8
                        for brick in range(8):
                            brick_reachable[brick] |= not brick_square[base + brick] > beyond
                            brick_far_min[brick] = min(brick_far_min[brick], brick_far[base + brick])
                    for brick in range(8):
                        if not brick_reachable[brick]:  # no segment of the tile's run comes close to it
                            continue
                        brick_limit = brick_far_min[brick] * (1 + 1e-6) + 1e-9 * h
                        # The brick's run is from its first to its last segment within the limit; it is kept
                        # when one of them can reach it. Forwards to the first that can (none: not kept), then
                        # backwards from the tile run's end to its last: the same run, fewer steps.
                        run_first = -1
                        reached = -1
                        for k in range(first, last + 1):
                            a = brick_near[(k - first) * 8 + brick]
                            if a <= brick_limit:
                                if run_first < 0:
                                    run_first = k
                                if a <= reach[g, k]:
                                    reached = k
                                    break
                        if reached < 0:
                            continue
                        run_last = reached
                        for k in range(last, reached, -1):
                            if brick_near[(k - first) * 8 + brick] <= brick_limit:
                                run_last = k
                                break
                        if made < capacity:
                            out_rows[made] = g
                            out_tile[made, 0] = t0
                            out_tile[made, 1] = t1
                            out_tile[made, 2] = t2
                            out_brick[made] = brick
                            out_first[made] = run_first
                            out_count[made] = run_last - run_first + 1
                        made += 1
    return made


def _tile_numbers(tiles, most, tile, coords):
    """np.unique's numbering of the pairs' ``tiles`` (P, 3) (``density._tile_pairs``), by marks on their dense
    box of tiles: each pair's compact tile number into ``tile``, the numbered tiles' coordinates into ``coords``
    (in (i, j, k) order, as np.unique sorts their keys). Returns how many tiles there are; −1 (nothing made)
    when the box holds more than ``most`` tiles."""
    pairs = tiles.shape[0]
    if pairs == 0:
        return 0
    lowest = np.empty(3, np.int64)
    span = np.empty(3, np.int64)
    for a in range(3):
        low = tiles[0, a]
        high = tiles[0, a]
        for p in range(pairs):
            low = min(low, tiles[p, a])
            high = max(high, tiles[p, a])
        lowest[a] = low
        span[a] = high - low + 1
    if span[0] * span[1] * span[2] > most:
        return -1
    marks = np.zeros(span[0] * span[1] * span[2], np.int32)
    plane = span[1] * span[2]
    for p in range(pairs):
        marks[((tiles[p, 0] - lowest[0]) * span[1] + tiles[p, 1] - lowest[1]) * span[2] + tiles[p, 2] - lowest[2]] = 1
    made = 0
    for cell in range(marks.shape[0]):
        if marks[cell]:
            marks[cell] = made
            coords[made, 0] = lowest[0] + cell // plane
            coords[made, 1] = lowest[1] + (cell // span[2]) % span[1]
            coords[made, 2] = lowest[2] + cell % span[2]
            made += 1
    for p in range(pairs):
        cell = ((tiles[p, 0] - lowest[0]) * span[1] + tiles[p, 1] - lowest[1]) * span[2] + tiles[p, 2] - lowest[2]
        tile[p] = marks[cell]
    return made


def _pair_order(tile, count, tile_count, per_chunk, longest, order):
    """``density._compiled_order``'s permutation of the pairs into ``order``, by two counting sorts (no
    comparison sort): by tile (stable: np.argsort's ``stable``), then each chunk of ``per_chunk`` of that order
    by its runs (``count``, 1 … ``longest``), longest first, stable (np.lexsort's)."""
    pairs = tile.shape[0]
    start = np.zeros(tile_count + 1, np.int64)
    for p in range(pairs):
        start[tile[p] + 1] += 1
    for t in range(tile_count):
        start[t + 1] += start[t]
    by_tile = np.empty(pairs, np.int64)
    for p in range(pairs):
        by_tile[start[tile[p]]] = p
        start[tile[p]] += 1
    place = np.empty(longest + 1, np.int64)
    for first in range(0, pairs, per_chunk):
        last = min(first + per_chunk, pairs)
        place[:] = 0
        for i in range(first, last):  # key longest − run: ascending is longest first
            place[longest - count[by_tile[i]]] += 1
        at = first
        for key in range(longest + 1):
            size = place[key]
            place[key] = at
            at += size
        for i in range(first, last):
            key = longest - count[by_tile[i]]
            order[place[key]] = by_tile[i]
            place[key] += 1


_lock = threading.Lock()
_state = {"chosen": None, "kernel": None, "message": None, "seconds": None, "from_cache": None, "cache_dir": None}
_background: threading.Thread | None = None  # the thread ``load_in_background`` started, once per process
_background_lock = threading.Lock()


def _cache_ready(numba) -> str:
    """Where numba's cache for this module goes: numba's own choice (NUMBA_CACHE_DIR, else beside this file,
    else its user-wide cache) when one is writable, else CACHE_FALLBACK (set through numba.config)."""
    from numba.core import caching

    for locator in (caching.UserProvidedCacheLocator, caching.InTreeCacheLocator, caching.UserWideCacheLocator):
        found = locator.from_function(_evaluate_slab, __file__)  # None unless its folder is writable
        if found is not None:
            return found.get_cache_path()
    os.makedirs(CACHE_FALLBACK, exist_ok=True)
    numba.config.CACHE_DIR = CACHE_FALLBACK
    return CACHE_FALLBACK


@dataclass(frozen=True)
class Kernels:
    """The compiled functions ``density`` calls (``_evaluate_slab``, ``_plan_slab``, ``_tile_numbers`` and
    ``_pair_order``, compiled)."""

    evaluate: object
    plan: object
    tile_numbers: object
    pair_order: object


def _compile():
    import numba

    global _sines, _logs, _profile_width2, _detail, _detail_scratch, _split, _split_strength  # the kernel's
    global _exps, _axis_terms, _candidate, _closest  # the kernel's too
    global _segment, _offset, _near_far, _beyond_square  # the planner's
    cache_dir = _cache_ready(numba)
    started = time.perf_counter()
    # One process compiles, the others then load what it cached; with the cache already there, each loads at once
    # (the bake's workers start together: waiting on each other's load cost the second one about 0.2 s).
    with _compile_lock(cache_dir) if _cache_cold(cache_dir) else contextlib.nullcontext():
        options = {"cache": True, "nogil": True, "error_model": "numpy", "boundscheck": False}
        _sines = numba.njit(inline="always", **options)(_sines_python)
        _logs = numba.njit(inline="always", **options)(_logs_python)
        _exps = numba.njit(inline="always", **options)(_exps_python)
        _axis_terms = numba.njit(inline="always", **options)(_axis_terms_python)
        _candidate = numba.njit(inline="always", **options)(_candidate_python)
        _closest = numba.njit(inline="always", **options)(_closest_python)
        _segment = numba.njit(inline="always", **options)(_segment_python)
        _offset = numba.njit(inline="always", **options)(_offset_python)
        _near_far = numba.njit(inline="always", **options)(_near_far_python)
        _beyond_square = numba.njit(inline="always", **options)(_beyond_square_python)
        _split = numba.njit(inline="always", **options)(_split_python)
        _split_strength = numba.njit(inline="always", **options)(_split_strength_python)
        _profile_width2 = numba.njit(inline="always", **options)(_profile_width2_python)
        _detail = numba.njit(inline="always", **options)(_detail_python)
        _detail_scratch = numba.njit(inline="always", **options)(_detail_scratch_python)
        compiled = numba.njit(**options)(_evaluate_slab)
        planner = numba.njit(**options)(_plan_slab)
        tile_numbers = numba.njit(**options)(_tile_numbers)
        pair_order = numba.njit(**options)(_pair_order)
        for dispatcher in (compiled, planner, tile_numbers, pair_order):
            _load_without_refresh(dispatcher)
        _warm(compiled, planner, tile_numbers, pair_order)
    kernels = (compiled, planner, tile_numbers, pair_order)
    _state["from_cache"] = all(sum(f.stats.cache_hits.values()) for f in kernels)
    return Kernels(*kernels), time.perf_counter() - started, cache_dir


def _load_without_refresh(dispatcher):
    """Load ``dispatcher``'s machine code from numba's cache without first refreshing numba's typing and target
    contexts, which imports and installs every registry numba has (numpy's functions, linalg, random, typed
    containers, jitclass…: 0.15–0.2 s of a session's first bake, measured, of the kernel's 0.4–0.5 s load): only
    compiling uses them, and numba's compiler refreshes the contexts itself (``CompilerBase``), so a signature the
    cache does not hold still compiles as before. Loading needs numba's runtime (NRT) set up, which the refresh
    also did: that is kept. The same machine code either way, so the same grids bit for bit. Where this numba's
    cache has not the parts it relies on (``_load_overload``, ``_guard_against_spurious_io_errors``: numba 0.68,
    pinned in tools/bundled-wheels.txt), the cache is left as numba made it."""
    cache = getattr(dispatcher, "_cache", None)
    if not (hasattr(cache, "_load_overload") and hasattr(cache, "_guard_against_spurious_io_errors")):
        return
    from numba.core.runtime import rtsys

    def load_overload(sig, target_context):
        rtsys.initialize(target_context)
        with cache._guard_against_spurious_io_errors():
            return cache._load_overload(sig, target_context)
        return None  # the guard swallowed an error reading the cache: numba compiles instead

    cache.load_overload = load_overload


def _cache_cold(cache_dir: str) -> bool:
    """True unless numba's cache in ``cache_dir`` holds an index of both kernels newer than this file (numba
    drops an index older than its source). A wrong guess costs time only: two processes may compile at once."""
    stem = os.path.splitext(os.path.basename(__file__))[0]
    try:
        source = os.stat(__file__).st_mtime
        for function in (_evaluate_slab, _plan_slab):
            indexes = glob.glob(os.path.join(glob.escape(cache_dir), f"{stem}.{function.__name__}-*.nbi"))
            if not any(os.stat(index).st_mtime >= source for index in indexes):
                return True
    except OSError:
        return True
    return False


@contextlib.contextmanager
def _compile_lock(cache_dir: str):
    """An exclusive lock on a file in the cache folder while this process compiles or loads the kernel: the
    bake's worker processes (and farm tasks sharing a machine) start together, and without it each would
    compile it (2 s) before the first had cached it. Where the lock cannot be taken, each goes on alone."""
    try:
        handle = open(os.path.join(cache_dir, "glimmer_fire_compile.lock"), "a+b")
    except OSError:
        yield
        return
    try:
        try:
            if os.name == "nt":
                import msvcrt

                msvcrt.locking(handle.fileno(), msvcrt.LK_LOCK, 1)
            else:
                import fcntl

                fcntl.flock(handle.fileno(), fcntl.LOCK_EX)
        except OSError:
            pass
        yield
    finally:
        handle.close()  # closing releases the lock


def _warm(compiled, planner, tile_numbers, pair_order):
    """Compile (or load from the cache) the one signature ``density`` calls each with, on an empty slab."""
    i32, i64, f32, f64 = np.int32, np.int64, np.float32, np.float64
    e = np.empty
    compiled(
        e(0, i64), e(0, i32), e(0, i32), e(0, np.uint8), e(0, i32), e(0, i32), e((0, 3), i64),
        e((8, 3), i64), e((64, 8), i64),
        e((0, 1, 3), f64), e((0, 1, 3), f64), e((0, 1), f32), e((0, 1, 3), f64), e((0, 1, 3), f64),
        e(0, i64), e(0, f32), e(0, f32), e(0, f32), e(0, f32), e(0, f32), f32(0), e(0, f32), e(0, f32),
        e((0, 1, 3), f32), e((0, 1, 3), f32),
        e(3, f64), 1.0, e(3, i64), f32(0), 0.0,
        False, f32(0), f32(0), f32(0), f32(0), e(0, f32), e((1, 0), f32), e((1, 0), f32), e((1, 1, 3), f32),
        e(1, f32), f32(0), f32(0), e(12, f64), e((2, 3), f32), e(0, f32), f32(1), f32(0),
        e((6, 0, 512), f32),
    )  # fmt: skip
    planner(
        e(0, i64), e((0, 3), i64), e((0, 3), i64), 0, 0, e(0, i64), e((0, 1, 3), f64), e((0, 1, 3), f64),
        e((0, 1), f64), e((0, 1), f64), e(3, f64), 1.0, e((8, 3), i64),
        e(0, i32), e((0, 3), i64), e(0, np.uint8), e(0, i32), e(0, i32),
    )  # fmt: skip
    tile_numbers(e((0, 3), i64), 1, e(0, i32), e((0, 3), i64))
    pair_order(e(0, i32), e(0, i32), 0, 1, 1, e(0, i64))


def _wanted() -> str:
    text = os.environ.get(KERNEL_VARIABLE, "").strip().lower()
    if text in ("", "compiled", "numpy"):
        return text
    raise ValueError(f"{KERNEL_VARIABLE} must be 'compiled' or 'numpy', got {text!r}")


def slab_kernel() -> Kernels | None:
    """The compiled slab kernels, or None for numpy (see the module's docstring). Decided once per process and
    remembered; thread-safe (the first caller compiles, the others wait)."""
    wanted = _wanted()
    if wanted == "numpy":
        return None
    with _lock:
        if _state["chosen"] == "numpy" and wanted == "compiled":
            raise RuntimeError(f"{KERNEL_VARIABLE}=compiled, but the compiled kernel failed: {_state['message']}")
        if _state["chosen"] is None:
            try:
                kernel, seconds, cache_dir = _compile()
                _state.update(chosen="compiled", kernel=kernel, seconds=seconds, cache_dir=cache_dir)
            except Exception as exc:  # noqa: BLE001 - any failure of numba means numpy, said once
                if wanted == "compiled":
                    raise RuntimeError(f"{KERNEL_VARIABLE}=compiled, but the compiled density kernel failed") from exc
                message = (
                    f"Glimmer Fire: the compiled density kernel is not available ({type(exc).__name__}: {exc}); "
                    "voxelizing with numpy (the same grids, slower)"
                )
                print(message, file=sys.stderr, flush=True)
                _state.update(chosen="numpy", kernel=None, message=message)
        return _state["kernel"]


def load_in_background() -> bool:
    """Start loading the compiled kernel (numba's import and its cache, about half a second of a core; the first
    time on a machine, its compile) in a daemon thread of this process, so that the first frame a bake voxelizes
    here does not wait for it: True when a thread started. Nothing when the kernel is chosen already, numpy is
    forced or numba is not installed. A frame voxelized meanwhile waits for the load (``slab_kernel``'s lock), so
    every frame still uses the one kernel the process chose, whenever it is made."""
    global _background
    with _background_lock:  # not ``_lock``: a load under way must not hold up the caller
        if _background is not None or _state["chosen"] is not None:
            return False
        try:
            if _wanted() == "numpy" or importlib.util.find_spec("numba") is None:
                return False
        except ValueError:  # a bad GLIMMER_FIRE_KERNEL: the bake's own call says so
            return False
        _background = threading.Thread(target=_load_quietly, name="glimmer-fire-kernel-load", daemon=True)
        _background.start()
    return True


def _load_quietly():
    try:
        slab_kernel()
    except Exception:  # noqa: BLE001 - GLIMMER_FIRE_KERNEL=compiled and it failed: the bake's own call raises it
        pass


def expected_kernel() -> str:
    """'compiled' or 'numpy': the kernel a process with this environment voxelizes with, known without importing
    numba (the bake's memory estimate asks it in Blender's process for its workers): the one chosen if this
    process has chosen, else numpy where forced or where numba is not installed, else compiled."""
    if _wanted() == "numpy":
        return "numpy"
    if _state["chosen"] is not None:
        return _state["chosen"]
    return "compiled" if importlib.util.find_spec("numba") is not None else "numpy"


def kernel_name() -> str:
    """'compiled' or 'numpy': the kernel this process voxelizes with (choosing it, and compiling, if not yet)."""
    return "numpy" if slab_kernel() is None else "compiled"


def load_seconds():
    """Seconds the compile (or the load from numba's cache, waits for another process's compile included) took
    in this process; None before or without it."""
    return _state["seconds"]


def cache_folder():
    """The folder numba caches the kernel in for this process (None before it is loaded, or without numba)."""
    return _state["cache_dir"]


def loaded_from_cache():
    """True when this process loaded the kernel from numba's cache, False when it compiled it, None when it has
    not (yet) loaded it."""
    return _state["from_cache"]
