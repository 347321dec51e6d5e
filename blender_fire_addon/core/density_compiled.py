"""The density kernel compiled (issue 29): ``density._evaluate``'s work for a whole slab, in loops numba compiles.

``core.density`` stays the reference and the fallback: this module imports numba only when a frame is first
voxelized (``slab_kernel``), never when the engine is imported, so Blender's start-up and a Python with numpy
alone never load it. The loops are the numpy kernel's arithmetic, operation for operation in the same float32
and float64 steps (no fastmath: LLVM neither reorders nor fuses them), and each slab's pairs are evaluated in
the order the numpy kernel adds them (``density._compiled_order``), so the sums are added in the same order:
the grids differ from numpy's only where the two libraries' exp, log1p and sin round differently (an ulp or
two), and are the same bit for bit whatever the threads or the worker processes, as numpy's are.

Which kernel: ``GLIMMER_FIRE_KERNEL`` = ``compiled`` or ``numpy`` forces one; unset, the compiled one when
numba imports and compiles, numpy otherwise. A failed import or compile prints one message and the bake goes on
with numpy (forced ``compiled``, it raises instead, so a test or a farm that asks for it knows).

Compiling takes seconds; numba's cache (``cache=True``) keeps the machine code for later processes. It goes
beside this file (``__pycache__``) when that folder is writable, else in numba's user-wide cache, else in
``CACHE_FALLBACK`` under the system's temporary folder (``_cache_ready``), so an extension installed read-only
still compiles once per machine, not per process. The bake's worker processes load it from there: the bake
compiles it before it starts them (``bake/pipeline.py``).
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
import threading
import time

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


_TWO_PI = 2.0 * math.pi
_SINE_TERMS = tuple((-1.0) ** n / math.factorial(2 * n + 1) for n in range(1, 10))
"""sin r = r (1 + r² (c₁ + r² (c₂ + …))), Taylor's coefficients to r¹⁹: within 3·10⁻⁸ of sin on [−π, π] (in
float64; the result is rounded to float32, whose spacing near 1 is 6·10⁻⁸)."""


def _sines_python(values, count):
    """sin of ``values[:count]`` in place (float32 in and out, float64 inside): reduced to [−π, π] by whole
    turns, then the polynomial; straight-line arithmetic, so LLVM vectorises the loop (libm's sinf is a call
    per value, four times slower here)."""
    c1, c2, c3, c4, c5, c6, c7, c8, c9 = _SINE_TERMS
    for n in range(count):
        x = np.float64(values[n])
        r = x - np.floor(x * (1.0 / _TWO_PI) + 0.5) * _TWO_PI
        r2 = r * r
        p = c9
        p = p * r2 + c8
        p = p * r2 + c7
        p = p * r2 + c6
        p = p * r2 + c5
        p = p * r2 + c4
        p = p * r2 + c3
        p = p * r2 + c2
        p = p * r2 + c1
        values[n] = np.float32(r + r * r2 * p)


_sines = _sines_python  # replaced by its compiled version before _evaluate_slab is compiled (``_compile``)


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
    sums,
):
    """Every pair of the slab, in ``order``: the closest segment of its run to each voxel of its brick, the
    glimmer's d there (width profile, prefilter, cutoff, detail), its six weights added into ``sums`` (6, T,
    512). Returns the contributions (voxels a glimmer reached). The arithmetic mirrors ``density._evaluate``
    and ``flame_detail.factor``/``fade_in`` step by step; the comments name the numpy lines they stand for."""
    contributions = 0
    best = np.empty(64, np.float32)
    best_kt = np.empty(64, np.float32)
    sq = np.empty((3, 4), np.float32)
    pr = np.empty((3, 4), np.float32)
    sq_yz = np.empty(16, np.float32)
    pr_yz = np.empty(16, np.float32)
    hit_voxel = np.empty(64, np.int64)
    hit_d = np.empty(64, np.float32)
    hit_seg = np.empty(64, np.int64)
    hit_along = np.empty(64, np.float32)
    detailed_hit = np.empty(64, np.int64)
    used_octave = np.empty(detail_weight.shape[0], np.int64)
    sines = np.empty(64 * detail_weight.shape[0] * wave_vectors.shape[1], np.float32)
    octaves = detail_weight.shape[0]
    waves = wave_vectors.shape[1]
    filtered = filter2 > 0.0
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
        for level in range(count[pair]):
            s = first[pair] + level
            for i in range(4):  # per axis: |x − m|² (inf past the box) and the projection τ, float64 → float32
                o = dmin[0] + (o0 + i + 0.5) * h - seg_mid[g, s, 0]
                sq[0, i] = np.float32(o * o + (math.inf if o0 + i >= limit[0] else 0.0))
                pr[0, i] = np.float32(o * slopes[g, s, 0])
                o = dmin[1] + (o1 + i + 0.5) * h - seg_mid[g, s, 1]
                sq[1, i] = np.float32(o * o + (math.inf if o1 + i >= limit[1] else 0.0))
                pr[1, i] = np.float32(o * slopes[g, s, 1])
                o = dmin[2] + (o2 + i + 0.5) * h - seg_mid[g, s, 2]
                sq[2, i] = np.float32(o * o + (math.inf if o2 + i >= limit[2] else 0.0))
                pr[2, i] = np.float32(o * slopes[g, s, 2])
            for j in range(4):
                for k in range(4):
                    sq_yz[j * 4 + k] = sq[1, j] + sq[2, k]
                    pr_yz[j * 4 + k] = pr[1, j] + pr[2, k]
            l2 = len2[g, s]
            kt_segment = np.float32(s + 0.5)
            for i in range(4):
                sx = sq[0, i]
                px = pr[0, i]
                for jk in range(16):
                    v = i * 16 + jk
                    dd = sx + sq_yz[jk]
                    t_raw = px + pr_yz[jk]
                    t = min(max(t_raw, _MINUS_HALF), _HALF)
                    r2 = t_raw * _MINUS_TWO
                    r2 = r2 + t
                    r2 = r2 * t
                    r2 = r2 * l2
                    r2 = r2 + dd
                    if t != t_raw:  # clamped: competes at r² · (1 + ε) (see density._evaluate)
                        r2 = r2 * _CLAMP_BIAS
                    if level == 0:
                        best[v] = r2
                        best_kt[v] = t + kt_segment
                    elif r2 < best[v]:
                        best[v] = r2
                        best_kt[v] = t + kt_segment
        # Per voxel: width profile, prefilter, cutoff: the hits, in voxel order (numpy's order within a pair).
        segments_here = n_segments[g]
        scale = profile_scale[g]
        offset = profile_offset[g]
        s2 = sigma2[g]
        mu = peak_kept[g]
        a = amplitude[g]
        hits = 0
        for v in range(64):
            kt = best_kt[v]
            r2 = best[v]
            if np.float32(int(kt)) == kt:  # the winner clamped to a segment end: undo its 1 + ε
                r2 = r2 / _CLAMP_BIAS
            r2 = max(r2, _ZERO)
            w = abs(kt * scale - offset)
            w = w * q
            w = w + _ONE
            x = w * w
            x = x * s2
            if filtered:
                spread = x + filter2_32
                spread = filter4_32 / spread
                spread = spread + x
                share = x / spread
                share = share * (_ONE - mu)
                share = share + mu
                e = r2 / spread
                e = e * _MINUS_HALF
                d = math.exp(e) * share
            else:
                e = r2 / x
                e = e * _MINUS_HALF
                d = math.exp(e)
            d = d * a
            if d >= cutoff:
                hit_voxel[hits] = v
                hit_d[hits] = d
                seg_f = min(np.float32(int(kt)), np.float32(segments_here - 1))  # floor: kt ≥ 0
                hit_seg[hits] = int(seg_f)
                hit_along[hits] = kt - seg_f
                hits += 1
        contributions += hits
        if detail_on and hits:
            # flame_detail.factor where d reaches its floor: the waves' arguments first (float32, as numpy),
            # then their sines in one loop LLVM vectorises (``_sines``), then each voxel's factor.
            used = 0
            for o in range(octaves):
                if detail_weight[o, g] != 0:  # octaves this glimmer's grid does not resolve add nothing
                    used_octave[used] = o
                    used += 1
            per_voxel = used * waves
            inverse = inverse_wavelength[g]
            detailed = 0
            for n in range(hits):
                if hit_d[n] < detail_floor:
                    continue
                v = hit_voxel[n]
                seg = hit_seg[n]
                along = hit_along[n]
                kt = best_kt[v]
                vj = (v >> 2) & 3
                ox = np.float32(dmin[0] + (o0 + (v >> 4) + 0.5) * h - seg_start[g, seg, 0] - along * seg_dir[g, seg, 0])
                oy = np.float32(dmin[1] + (o1 + vj + 0.5) * h - seg_start[g, seg, 1] - along * seg_dir[g, seg, 1])
                oz = np.float32(dmin[2] + (o2 + (v & 3) + 0.5) * h - seg_start[g, seg, 2] - along * seg_dir[g, seg, 2])
                base = detailed * per_voxel
                for u in range(used):
                    o = used_octave[u]
                    up_chain = chain_cycles[o] * kt
                    for wave in range(waves):
                        arg = ox * wave_vectors[o, wave, 0]
                        arg = arg + oy * wave_vectors[o, wave, 1]
                        arg = arg + oz * wave_vectors[o, wave, 2]
                        arg = arg * inverse
                        arg = arg + up_chain
                        arg = arg + detail_phase[o * waves + wave, g]
                        sines[base + u * waves + wave] = arg
                detailed_hit[detailed] = n
                detailed += 1
            _sines(sines, detailed * per_voxel)
            chain_length = np.float32(segments_here)
            for m in range(detailed):
                n = detailed_hit[m]
                d = hit_d[n]
                total = _ZERO
                base = m * per_voxel
                for u in range(used):
                    octave = _ZERO
                    for wave in range(waves):
                        octave = octave + sines[base + u * waves + wave]
                    total = total + octave * detail_weight[used_octave[u], g]
                chain_share = best_kt[hit_voxel[n]] / chain_length
                total = total * (tip_base + tip_growth * chain_share)
                total = total * detail_strength
                total = total + _ONE
                total = max(total, _ZERO)
                blend = d * inverse_floor - _ONE  # flame_detail.fade_in
                blend = min(max(blend, _ZERO), _ONE)
                fade = total - _ONE
                fade = fade * blend
                fade = fade + _ONE
                hit_d[n] = min(d * fade, max_amplitude)
        yg = youth[g]
        loss = youth_loss[g]
        for n in range(hits):
            v = hit_voxel[n]
            d = hit_d[n]
            seg = hit_seg[n]
            along = hit_along[n]
            young = yg * (_ONE - loss * best_kt[v])
            # −log1p(−d) as −log(1 − d) in float64: 1 − d is exact there for a float32 d, and log is three
            # times as fast as log1pf (the same value to float32 rounding).
            w0 = np.float32(-math.log(1.0 - np.float64(d)))
            w1 = np.float32(-math.log(1.0 - np.float64(d * young)))
            at = voxel_in_tile[v, b]
            sums[0, t_index, at] += w0
            sums[1, t_index, at] += w1
            sums[2, t_index, at] += w0 * young
            for c in range(3):
                velocity = vel_start[g, seg, c] + along * vel_delta[g, seg, c]
                sums[3 + c, t_index, at] += w0 * velocity
    return contributions


_lock = threading.Lock()
_state = {"chosen": None, "kernel": None, "message": None, "seconds": None, "from_cache": None, "cache_dir": None}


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


def _compile():
    import numba

    global _sines
    cache_dir = _cache_ready(numba)
    started = time.perf_counter()
    with _compile_lock(cache_dir):  # one process compiles, the others then load what it cached
        _sines = numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")(_sines_python)
        compiled = numba.njit(cache=True, nogil=True, error_model="numpy", boundscheck=False)(_evaluate_slab)
        _warm(compiled)
    _state["from_cache"] = bool(sum(compiled.stats.cache_hits.values()))
    return compiled, time.perf_counter() - started, cache_dir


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


def _warm(compiled):
    """Compile (or load from the cache) the one signature ``density`` calls it with, on an empty slab."""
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
        e(1, f32), f32(0), f32(0),
        e((6, 0, 512), f32),
    )  # fmt: skip


def _wanted() -> str:
    text = os.environ.get(KERNEL_VARIABLE, "").strip().lower()
    if text in ("", "compiled", "numpy"):
        return text
    raise ValueError(f"{KERNEL_VARIABLE} must be 'compiled' or 'numpy', got {text!r}")


def slab_kernel():
    """The compiled slab kernel, or None for numpy (see the module's docstring). Decided once per process and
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
