"""Fire size by Froude similarity: one set of settings for fires of any size (FireSizeSettings).

Buoyant fires of different sizes look alike when their Froude number U²/(g·D) is the same. Gravity (our
buoyancy) does not change with size, so a fire k times larger has lengths × k, speeds × √k and times × √k:
its flames are k times taller, it moves √k times faster and it puffs √k times slower (f ∝ 1/√D, as
measured on real fires). ``scaled_settings`` applies that to every length, speed and time of the settings;
``scale_factor`` finds k from the emitters' size (``footprint``) or from an asked-for flame height.

Heights, though, follow Heskestad's law when the fuel has a heat release (FireSizeSettings.heat_release, 500
kW/m² by default): a fire of one fuel k times wider has flames L(k·D)/L(D) times taller, not k times
(``height_stretch``): its rise is stretched by that ratio over k. The heat release counts the fuel's burning
surface, not only its footprint: a solid burns on its sides as well as its top (``fire_heat_release``,
WALL_SHARE), so a cube's flames stand taller than a plane's of the same footprint.

Emission rates per m² (m³) scale by k^−2.5 (k^−3.5): a fire k times larger holds as many glimmers, each
k times larger, so its cost does not grow with its size. Glimmer thickness scales with the glimmers
themselves (each keeps the k of its birth, ``GlimmerFrame.scale``), so voxelizing needs no setting. Embers
likewise: each is born at the fire's k and keeps it (core/embers.py), so ``scaled_settings`` leaves theirs as
they are.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, replace

import numpy as np

from .settings import FireSettings, FireSizeSettings
from .validation import FireSettingsError, ScaledSettingsError


@dataclass(frozen=True)
class Footprint:
    """Where the fire stands: the emitters' horizontal extent now (horizontal: across ``up``)."""

    centre: np.ndarray  # (3,) world: centre of the footprint's rectangle, at the lowest point's height
    lowest: float  # height of the emitters' lowest point along up (world z when up is +Z)
    diameter: float  # D, metres (see footprint)
    walls: float = 0.0  # m² of the emitters' faces that face sideways (see wall_area)


def footprint(sources, up=(0.0, 0.0, 1.0)) -> Footprint:
    """The fire's footprint from its sources' geometry now, seen along ``up`` (against gravity).

    D is the geometric mean of the sides of the smallest rectangle round the emitters' horizontal outline,
    √(w₁ · w₂): the side of a square, the diameter of a disc. The rectangle turns with the emitters, so D does
    not change when they turn about the up axis or move (a world-axis box made a 1 × 0.2 m plane turned 45°
    a fire 1.7 times as large). Each side counts as at least a quarter of the longer one, so a vertical
    emitter (a wall, a log on end) gets a size from its width instead of none.
    """
    sources = list(sources)
    if not sources:
        raise FireSettingsError("a fire's footprint needs at least one source")
    worlds = [np.asarray(src.world_vertices(), float).reshape(-1, 3) for src in sources]
    points = np.concatenate(worlds)
    key = _points_key(points, up)
    found = _footprint_keyed(points, up, key)
    # The walls of still emitters are the same every step too: kept for the same points, up and triangle arrays
    # (held by the cache, so their ids stay theirs), as a dense mesh's would cost a cross product every step.
    meshes = [getattr(src, "triangles", None) for src in sources]
    walls_key = (key, tuple(id(t) for t in meshes))
    last = _LAST.get("walls")
    if last is not None and last[0] == walls_key:
        walls = last[1]
    else:
        walls = sum(wall_area(w, t, up) for w, t in zip(worlds, meshes) if t is not None and len(t))
        _LAST["walls"] = (walls_key, walls, meshes)
    return replace(found, walls=float(walls))


def wall_area(vertices, triangles, up=(0.0, 0.0, 1.0)) -> float:
    """m² of a mesh's faces that face sideways (its walls), each face counted by the sine of its tilt from the
    horizontal: a wall in full, a floor or a roof not at all (a cube of side a: 4a²; a flat plane: 0; a sphere
    of radius r: π² r²). Unchanged when the mesh turns about ``up`` or moves; tilting it changes it."""
    v = np.asarray(vertices, float).reshape(-1, 3)
    t = np.asarray(triangles, np.int64).reshape(-1, 3)
    if len(t) == 0:
        return 0.0
    up = np.asarray(up, float)
    up = up / np.linalg.norm(up)
    a = v[t[:, 0]]
    doubled = np.cross(v[t[:, 1]] - a, v[t[:, 2]] - a)  # 2 × area along the face's normal
    total = np.linalg.norm(doubled, axis=1)
    along = doubled @ up
    return float(0.5 * np.sqrt(np.maximum(total * total - along * along, 0.0)).sum())


def footprint_of_points(points, up=(0.0, 0.0, 1.0)) -> Footprint:
    """``footprint`` of world points (N, 3), metres: the emitters' vertices."""
    points = np.asarray(points, float).reshape(-1, 3)
    return _footprint_keyed(points, up, _points_key(points, up))


def _points_key(points, up) -> bytes:
    return hashlib.blake2b(points.tobytes() + np.asarray(up, float).tobytes(), digest_size=16).digest()


def _footprint_keyed(points, up, key) -> Footprint:
    # Still emitters have the same footprint every step: the last one is kept for the same points and up.
    last = _LAST.get("footprint")
    if last is not None and last[0] == key:
        return last[1]
    up, across = _horizontal_basis(up)
    heights = points @ up
    lowest = float(heights.min())
    flat = points @ across.T  # (N, 2) horizontal coordinates
    angle, sides, middle = smallest_rectangle(flat)
    centre = middle @ across + lowest * up
    found = Footprint(centre=centre, lowest=lowest, diameter=sides_diameter(sides))
    _LAST["footprint"] = (key, found)
    return found


_LAST = {}
"""The last footprint and its key: one assignment, so concurrent callers at worst compute it again."""


def _horizontal_basis(up):
    """The unit up vector and two unit vectors across it (rows of a (2, 3) array)."""
    up = np.asarray(up, float)
    up = up / np.linalg.norm(up)
    helper = np.array([1.0, 0.0, 0.0]) if abs(up[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    first = helper - (helper @ up) * up
    first /= np.linalg.norm(first)
    return up, np.stack([first, np.cross(up, first)])


_COARSE_ANGLES = np.radians(np.arange(0.0, 90.0, 0.5))
_REFINEMENTS = (np.radians(np.linspace(-0.5, 0.5, 201)), np.radians(np.linspace(-0.005, 0.005, 201)))


def smallest_rectangle(flat):
    """(angle, (w₁, w₂), centre) of the smallest-area rectangle round 2-D points (N, 2): its first side's
    angle from the first axis, radians, its sides, and its centre in the points' coordinates. Found over the
    outline's points only, on a half-degree grid of angles refined to 0.005° (the area's error is then of the
    order of 10⁻⁸ of it)."""
    outline = _outline_candidates(flat)

    def widths(angles):
        c, s = np.cos(angles), np.sin(angles)
        a = outline @ np.stack([c, s])  # (M, K) along the first side
        b = outline @ np.stack([-s, c])  # along the second
        return a.min(axis=0), a.max(axis=0), b.min(axis=0), b.max(axis=0)

    def best(angles):
        a_lo, a_hi, b_lo, b_hi = widths(angles)
        return angles[np.argmin((a_hi - a_lo) * (b_hi - b_lo) + 1e-12 * (a_hi - a_lo))]

    angle = best(_COARSE_ANGLES)
    for refinement in _REFINEMENTS:
        angle = best(angle + refinement)
    angle = float(angle % (np.pi / 2))
    a_lo, a_hi, b_lo, b_hi = (float(v[0]) for v in widths(np.array([angle])))
    c, s = np.cos(angle), np.sin(angle)
    middle_a, middle_b = (a_lo + a_hi) / 2, (b_lo + b_hi) / 2
    centre = np.array([middle_a * c - middle_b * s, middle_a * s + middle_b * c])
    return angle, (a_hi - a_lo, b_hi - b_lo), centre


_OCTAGON = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1]], float)


def _outline_candidates(flat):
    """The points that may lie on the outline: those not strictly inside the octagon of the extreme points
    along eight directions (Akl and Toussaint's filter), so a dense mesh costs its outline, not its vertices."""
    flat = np.asarray(flat, float)
    if flat.shape[0] <= 16:
        return flat
    rows = np.ascontiguousarray(flat.T)  # (2, N): reductions along contiguous rows are the fast ones
    corners = flat[np.argmax(_OCTAGON @ rows, axis=1)]  # (8, 2), counter-clockwise
    edges = np.roll(corners, -1, axis=0) - corners
    # edge × (point − corner) for every edge and point, as one product: (−e_y, e_x) · point − corner × edge.
    normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1)  # (8, 2)
    cross = normals @ rows
    cross -= np.einsum("ij,ij->i", normals, corners)[:, None]
    scale = np.abs(flat).max() + 1.0
    degenerate = np.einsum("ij,ij->i", edges, edges) <= (1e-12 * scale) ** 2  # two directions, one extreme point
    cross[degenerate] = np.inf
    inside = np.all(cross > 1e-9 * scale * scale, axis=0)
    return flat[~inside]


def bounds_diameter(lo, hi) -> float:
    """D of a fire whose emitters fill the box lo … hi (see ``footprint``), metres."""
    return sides_diameter(np.asarray(hi, float)[:2] - np.asarray(lo, float)[:2])


def sides_diameter(sides) -> float:
    """D of a footprint whose rectangle has these two sides (see ``footprint``), metres."""
    sides = np.asarray(sides, float)
    sides = np.maximum(sides, 0.25 * sides.max())
    return max(float(np.sqrt(sides[0] * sides[1])), 1e-6)


def expected_flame_height(size: FireSizeSettings, diameter: float, walls: float = 0.0) -> float:
    """The mean flame height the settings give a fire ``diameter`` across whose emitters have ``walls`` m² of
    faces facing sideways (``wall_area``), metres (for sizing a domain)."""
    fire = Footprint(centre=np.zeros(3), lowest=0.0, diameter=diameter, walls=walls)
    k = scale_factor(size, fire)
    return size.reference_flame_height * k * height_stretch(size, k, walls)


RISE_RESPONSE = 0.75
"""How the visible flame top (density > 0.1) follows a stretch s of the fire's rise: about as s^0.75, since the
same gas spread higher is thinner and fades below the threshold sooner. Measured on the default fire (32 voxels,
seed 5, tops relative to the 1 m fire's; Heskestad's ratios at 500 kW/m² are 0.383 and 2.39): stretching by e
itself gave 0.32 at 0.25 m and 2.59 at 4 m; by e^(1/0.75), 0.383 and 2.29 (a voxel of the 32 under 2.39; 0.76
gives 0.367 and 2.39, a voxel under at 0.25 m; Froude alone: 0.25 and 4). 0.57 before issue 27's prefilter,
which keeps a thin glimmer's peak to its tip (density.peak_kept): the tops then fell more with the stretch."""
MAX_RISE_STRETCH = 50.0
"""Largest rise stretch (a fire of the default fuel a millimetre across would ask for about 80)."""

HESKESTAD_MIN_RATIO = 0.1
"""Least L/D taken from Heskestad's law: beyond about 100 m at 500 kW/m² its L would go to 0 and below."""

WALL_SHARE = 0.2
"""What a m² of the fuel's walls (faces that face sideways, ``wall_area``) releases, as a share of the heat
release per m² of its footprint: 100 kW/m² at the default 500, the low end of wood's 100–200 kW per m² of
exposed surface (a pool or a bed of fuel burns 500–1000 per m² of its footprint, a solid's sides less: the
flame leans off them). Chosen so that a solid stands its flames taller than a plane of its footprint by what
its sides add: Blender's default 2 m cube 3.2 MW in all, flames 1.25 times Froude's from its base; a 1 m plane
0.39 MW, 1.54 m, the reference fire."""


def fire_heat_release(heat_release: float, diameter, walls=0.0):
    """Q, kW, of a fire ``diameter`` m across (its footprint taken as a disc, π D²/4, as Heskestad's pools)
    with ``walls`` m² of faces facing sideways, of a fuel releasing ``heat_release`` kW per m² of footprint:
    Q = heat_release · (π D²/4 + WALL_SHARE · walls)."""
    d = np.asarray(diameter, float)
    return heat_release * (np.pi * d * d / 4.0 + WALL_SHARE * np.asarray(walls, float))


def heskestad_height(diameter, heat_release: float, walls=0.0):
    """Mean flame height of a fire ``diameter`` m across burning ``heat_release`` kW per m² of its footprint
    (and WALL_SHARE of it per m² of its ``walls``), metres: L = 0.235 Q^(2/5) − 1.02 D, Q = fire_heat_release
    kW (Heskestad 1983), at least HESKESTAD_MIN_RATIO · D."""
    d = np.asarray(diameter, float)
    q = fire_heat_release(heat_release, d, walls)
    return np.maximum(0.235 * q**0.4 - 1.02 * d, HESKESTAD_MIN_RATIO * d)


def height_stretch(size: FireSizeSettings, k: float, walls: float = 0.0) -> float:
    """e: the fire's flame height over what Froude similarity alone gives it, L(D, walls)/L(D_ref)/k for a fire
    that follows its fuel with a heat release (D = k · D_ref, ``walls`` m² of its emitters' sideways faces, L
    Heskestad's; the reference fire is flat: a plane D_ref across); 1 otherwise (a Flame Height asked for, the
    settings as set, or heat release 0)."""
    if size.mode != "FUEL" or size.heat_release == 0 or (k == 1.0 and walls == 0.0):
        return 1.0
    reference = size.reference_diameter
    height = heskestad_height(k * reference, size.heat_release, walls)
    return float(height / heskestad_height(reference, size.heat_release)) / k


def scale_factor(size: FireSizeSettings, fire_footprint: Footprint | None) -> float:
    """k: how many times larger than the reference fire this fire is."""
    if size.mode == "FIXED":
        return 1.0
    if size.mode == "FLAME_HEIGHT":
        return size.flame_height / size.reference_flame_height
    if fire_footprint is None:
        return 1.0
    return fire_footprint.diameter / size.reference_diameter


def fire_diameter(settings: FireSettings, k: float) -> float:
    """The size D of the fire the scaled settings describe, metres: k × the reference diameter."""
    return k * settings.size.reference_diameter


def scaled_settings(settings: FireSettings, k: float, walls: float = 0.0) -> FireSettings:
    """The settings of a fire k times the reference fire's size (Froude similarity, module docstring), whose
    emitters have ``walls`` m² of faces facing sideways (``Footprint.walls``: they add to its heat release).

    Unchanged: counts and fractions, buoyancy (an acceleration), wind and flow primitives (the scene's
    own), the simulation step, the seed. Emission rates are scaled where they are used (births per step), and
    the embers' settings by each ember at its birth (core/embers.py).
    """
    # Heskestad's flame height (height_stretch e): the fire's own motion along up stretched (FieldSettings.rise_
    # stretch), so chains, flares and puffing rings reach higher or lower in the same time, while widths and times
    # stay as Froude's; by e^(1/RISE_RESPONSE), as the visible top follows the stretch less than in proportion.
    # A rise stretched up (a small fire, a solid's) stretches the puffing rings' swirl with it, so that they still
    # pinch its faster gas (unstretched, a 0.25 m fire's upper-flame pulse fell to 0.23–0.26 of its mean, under
    # tests/core/test_puffing.py's 0.25); a shortened one (a large fire) keeps them as strong: weakened with it,
    # a 4 m fire's flames fell to 0.81 of Heskestad's (RISE_RESPONSE was measured with them as strong).
    stretch = min(height_stretch(settings.size, k, walls) ** (1.0 / RISE_RESPONSE), MAX_RISE_STRETCH)
    if k == 1.0 and stretch == 1.0:
        return settings
    length, speed, time = k, np.sqrt(k), np.sqrt(k)
    g, f, v, p, sm = settings.glimmers, settings.field, settings.vortices, settings.puffing, settings.smoke
    changes = {
        "glimmers": {
            "length_interval": tuple(x * time for x in g.length_interval),
            "chain_step": g.chain_step * time,
            "flare_drag_time": g.flare_drag_time * time,
        },
        "field": {
            "rise_stretch": f.rise_stretch * stretch,
            "buoyancy_max_speed": f.buoyancy_max_speed * speed,
            "noise_amplitude": f.noise_amplitude * speed,
            "noise_scale": f.noise_scale * length,
            "noise_rate": f.noise_rate / time,
        },
        "vortices": {
            "strength": v.strength * speed,
            "radius": tuple(x * length for x in v.radius),
            "lifetime": tuple(x * time for x in v.lifetime),
            "wander_rate": v.wander_rate / time,
        },
        "puffing": {"strength": p.strength * speed * max(stretch, 1.0)},
        "smoke": {
            "size": sm.size * length,
            "lifetime": tuple(x * time for x in sm.lifetime),
            "cooling_time": sm.cooling_time * time,
        },
    }
    return replace(settings, **{group: _scaled_group(settings, group, values, k) for group, values in changes.items()})


def _scaled_group(settings: FireSettings, group: str, values: dict, k: float):
    """``settings.<group>`` with ``values``; when one leaves its range, it is found and named."""
    original = getattr(settings, group)
    try:
        return replace(original, **values)
    except FireSettingsError:
        pass
    for name, scaled in values.items():
        try:
            replace(original, **{name: scaled})
        except FireSettingsError as exc:
            value = getattr(original, name)
            raise ScaledSettingsError(
                f"{group}.{name} {_shown(value)} becomes {_shown(scaled)} for a fire {k:.3g} times the size its "
                f"settings describe, outside its range ({exc})",
                group,
                name,
                value,
                scaled,
                k,
            ) from None
    return replace(original, **values)  # only together out of range (a scaled pair): raises as it is


def _shown(value) -> str:
    return f"({', '.join(f'{x:.3g}' for x in value)})" if isinstance(value, tuple) else f"{value:.3g}"


def rate_scale(k: float, dimension: int) -> float:
    """Factor on a rate per m² (dimension 2) or m³ (3) and second in a fire k times the reference."""
    return float(k) ** -(dimension + 0.5)
