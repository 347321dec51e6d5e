"""Can the scene's camera see the fire? A candle added at the 3D cursor of Blender's default scene is a few
pixels in its camera, and a camera framing it from 10 cm renders it black, its Clip Start (0.1 m) cutting the
flame off: both look like a broken fire. ``camera_warnings`` says so in the artist's words.

The fire is judged by the box its flames will fill: its emitters' bounds, raised by the flame height its settings
give a fire that size (Fire Size, times the Flame Height control), so the warning holds before a bake too.
"""

import numpy as np
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector

from ..core import FireSizeSettings, bounds_diameter, expected_flame_height
from .domains import emitters_of
from .units import SceneUnits
from .words import report

SMALLEST_PIXELS = 24
"""A fire less than this many pixels tall and wide in the render is too small to judge: a warning says so."""


def fire_box(scene, domain):
    """World (lo, hi) corners, in scene units, of where the domain's fire burns: its emitters' bounds raised by
    its expected flame height; None when it has no emitters."""
    emitters = emitters_of(scene, domain)
    if not emitters:
        return None
    corners = [ob.matrix_world @ Vector(c) for ob in emitters for c in ob.bound_box]
    lo = Vector([min(c[a] for c in corners) for a in range(3)])
    hi = Vector([max(c[a] for c in corners) for a in range(3)])
    units = SceneUnits.of(scene)
    size = units.in_metres(domain.fire.domain.size)
    settings = FireSizeSettings(
        mode=size.mode,
        reference_diameter=size.reference_diameter,
        reference_flame_height=size.reference_flame_height,
        flame_height=size.flame_height,
        heat_release=size.heat_release,
    )
    # The emitters' sides, from their boxes (cheap enough for a panel): a solid's sides add to its heat release.
    walls = sum(
        _box_walls(units.points_to_metres([ob.matrix_world @ Vector(c) for c in ob.bound_box])) for ob in emitters
    )
    flames = expected_flame_height(settings, bounds_diameter(units.to_metres(lo), units.to_metres(hi)), walls)
    hi.z += units.length_to_scene(flames * domain.fire.domain.artist.flame_height)
    return lo, hi


def _box_walls(corners) -> float:
    """m² of the side walls of the world box round ``corners`` (N, 3), metres: 2 (w + d) h."""
    corners = np.asarray(corners, float)
    w, d, h = corners.max(axis=0) - corners.min(axis=0)
    return float(2.0 * (w + d) * h)


def camera_warnings(scene, domain, words=report) -> list:
    """What keeps the scene's active camera from showing the domain's fire, as messages (none when it shows),
    put in words by ``words`` (``scene.words.report`` for an operator's report, ``iface`` for a panel)."""
    camera = scene.camera
    box = fire_box(scene, domain)
    if camera is None or camera.type != "CAMERA" or box is None:
        return []
    lo, hi = box
    corners = [Vector((x, y, z)) for x in (lo.x, hi.x) for y in (lo.y, hi.y) for z in (lo.z, hi.z)]
    seen = [world_to_camera_view(scene, camera, c) for c in corners]  # (x, y) in the frame's 0…1, z the depth
    units = SceneUnits.of(scene)
    clip_start, clip_end = camera.data.clip_start, camera.data.clip_end
    nearest, farthest = min(p.z for p in seen), max(p.z for p in seen)
    if farthest <= 0:
        return [words('The fire is behind the camera "{camera}"', camera=camera.name)]
    warnings = []
    if nearest < clip_start:
        warnings.append(
            words(
                'Part of the fire is nearer the camera "{camera}" than its Clip Start ({clip} m): it renders cut '
                "off or black. Lower Clip Start (Camera › Lens) or move the camera back",
                camera=camera.name,
                clip=f"{units.to_metres(clip_start):.3g}",
            )
        )
    if nearest > clip_end:
        warnings.append(
            words(
                'The fire is beyond the Clip End of the camera "{camera}": raise it (Camera › Lens)', camera=camera.name
            )
        )
    in_front = [p for p in seen if p.z > 0]
    xs, ys = [p.x for p in in_front], [p.y for p in in_front]
    if max(xs) < 0 or min(xs) > 1 or max(ys) < 0 or min(ys) > 1:
        warnings.append(words('The fire is outside the view of the camera "{camera}"', camera=camera.name))
        return warnings
    render = scene.render
    scale = render.resolution_percentage / 100
    width = (max(xs) - min(xs)) * render.resolution_x * scale
    height = (max(ys) - min(ys)) * render.resolution_y * scale
    if max(width, height) < SMALLEST_PIXELS:
        warnings.append(
            words(
                'The fire is only about {pixels} pixels across in the camera "{camera}": move the camera closer or '
                "zoom in (Focal Length) to see it",
                pixels=f"{max(width, height):.0f}",
                camera=camera.name,
            )
        )
    return warnings
