"""Checks of the scene before a bake writes anything (and at every step it reads), each failing with a
``FireProblem`` an artist understands."""

import os

import bpy

from ..core import memory
from .maps import sequence_files
from .problems import FireProblem
from .surfaces import can_burn, faceless_problem, type_problem

MAX_FRAME = 1048574
"""Blender's last frame (``MAXFRAME``): a frame past it can be neither shown nor rendered."""

MAX_LIGHTS = 4096
"""Most point lights a bake makes and keyframes: 4096 lights over 250 frames take about 10 s and 0.6 GB in
Blender 5.2 (``bench/bench_light_rig.py``); the 64 × 64 × 64 the Lights setting allows per axis would need
over 30 GB."""


# (settings group path, min property, max property) pairs that must be ordered.
ORDERED_PAIRS = (
    ("glimmers", "length_min", "length_max"),
    ("glimmers", "interval_min", "interval_max"),
    ("glimmers", "speed_min", "speed_max"),
    ("glimmers", "mass_min", "mass_max"),
    ("vortices", "power_min", "power_max"),
    ("vortices", "radius_min", "radius_max"),
    ("vortices", "lifetime_min", "lifetime_max"),
    ("density", "temperature_old", "temperature_young"),
    ("smoke", "lifetime_min", "lifetime_max"),
)


def _label(group, prop_name) -> str:
    return group.bl_rna.properties[prop_name].name


def check_frame_range(start: int, end: int):
    if end < start:
        raise FireProblem(f"The fire's frame range ends (frame {end}) before it starts (frame {start})")
    if end > MAX_FRAME:
        raise FireProblem(f"Frame {end} is past Blender's last frame ({MAX_FRAME}): end the bake there or earlier")


def check_part_of_range(simulation_start: int, first: int, last: int):
    """A part of a bake (``first`` … ``last``) starts no earlier than the simulation does."""
    if first < simulation_start:
        raise FireProblem(
            f"Frame {first} is before the fire's first frame ({simulation_start}), where its simulation starts"
        )
    if last < first:
        raise FireProblem(f"The frames to bake end (frame {last}) before they start (frame {first})")


def check_setting_ranges(domain_settings):
    for group_name, low_name, high_name in ORDERED_PAIRS:
        group = getattr(domain_settings, group_name)
        low, high = getattr(group, low_name), getattr(group, high_name)
        if low > high:
            raise FireProblem(
                f"{_label(group, low_name)} ({low:g}) is larger than its maximum ({high:g}): "
                f"raise the maximum or lower the minimum"
            )


def scaled_setting_problem(error, domain_settings) -> FireProblem:
    """``error`` (``core.ScaledSettingsError``: a setting leaving its range once scaled to the fire's size) in
    the words of the domain's panels: the setting's label, what it became, and the size that made it so."""
    props = getattr(domain_settings, error.group).bl_rna.properties
    prop = next((n for n in (error.name, f"{error.name}_min") if n in props), None)
    label = props[prop].name if prop else error.name.replace("_", " ")
    size = domain_settings.size
    mode = size.bl_rna.properties["mode"].enum_items[size.mode].name

    def shown(value):
        return " … ".join(f"{x:.3g}" for x in value) if isinstance(value, tuple) else f"{value:.3g}"

    return FireProblem(
        f"{label} ({shown(error.value)}) becomes {shown(error.scaled)} for this fire, {error.scale:.3g} times the "
        f"size its settings describe (Fire Size: {mode}), which the simulation cannot take: change {label}, "
        f"or the Fire Size settings"
    )


def check_flow_primitive(flow_obj, metres_per_unit: float = 1.0):
    f = flow_obj.fire.flow
    if f.kind == "VORTEX" and f.core_radius >= f.radius:
        raise FireProblem(
            f'The vortex "{flow_obj.name}" has a core radius ({f.core_radius * metres_per_unit:g} m) '
            f"that is not smaller than its radius ({f.radius * metres_per_unit:g} m)"
        )


def check_emitter_type(obj):
    """``obj`` is of a type that can burn: one Blender evaluates to a surface (``surfaces.SURFACE_TYPES``), or a
    point cloud whose points burn."""
    if obj.type == "POINTCLOUD" and obj.fire.emitter.emission == "POINTS":
        return
    if not can_burn(obj):
        raise type_problem(obj)


def check_has_faces(obj, triangle_count: int):
    if triangle_count == 0:
        raise faceless_problem(obj)


def check_uv_map(obj, mesh, map_label: str, image):
    """The UV map the emitter's images are read through exists."""
    wanted = obj.fire.emitter.uv_map
    if wanted and mesh.uv_layers.get(wanted) is None:
        raise FireProblem(
            f'"{obj.name}" has no UV map named "{wanted}", which its {map_label} "{image.name}" is read through'
        )
    if not wanted and mesh.uv_layers.active is None:
        raise FireProblem(
            f'"{obj.name}" has no UV map, but its {map_label} "{image.name}" needs one: '
            f"unwrap the mesh (UV > Unwrap) or remove the map"
        )


def check_image_readable(obj, map_label: str, image):
    """The image's file exists and Blender can read it (an image sequence: its files exist)."""
    if image.source == "MOVIE":
        raise FireProblem(
            f'The {map_label} "{image.name}" of "{obj.name}" is a movie, which Blender cannot hand '
            f"to add-ons frame by frame: render it to an image sequence and use that"
        )
    if image.source == "SEQUENCE":
        if not sequence_files(image):
            path = bpy.path.abspath(image.filepath, library=image.library)
            raise FireProblem(
                f'The {map_label} "{image.name}" of "{obj.name}" cannot be found: no image sequence at "{path}"'
            )
        return
    if image.source == "FILE" and image.packed_file is None:
        path = bpy.path.abspath(image.filepath, library=image.library)
        if not os.path.isfile(path):
            raise FireProblem(f'The {map_label} "{image.name}" of "{obj.name}" cannot be found: no file at "{path}"')
    width, height = image.size
    if width == 0 or height == 0 or image.channels == 0:
        raise FireProblem(
            f'The {map_label} "{image.name}" of "{obj.name}" cannot be read: is it an image file Blender can open?'
        )


def available_memory_bytes():
    """Memory the bake may still use, or None when the system does not say."""
    return memory.available_bytes()


def check_light_count(cells, frames: int, available=None):
    """The bake's lights (``cells``: lights along x, y, z, or a count) over ``frames`` frames are few enough for
    Blender to make and keyframe in seconds, and fit in memory."""
    if isinstance(cells, int):
        count, what = cells, f"{cells:,} point lights"
    else:
        count = 1
        for n in cells:
            count *= int(n)
        what = f"Lights {' × '.join(str(int(n)) for n in cells)} ({count:,} point lights)"
    needed = memory.light_bytes(count, frames)
    if count > MAX_LIGHTS:
        raise FireProblem(
            f"{what} are more than the {MAX_LIGHTS:,} a bake makes (over {frames} frames they would "
            f"need about {needed / 1e9:.1f} GB of memory): lower the Lights in the domain's Lights panel"
        )
    available = available_memory_bytes() if available is None else available
    if available is not None and needed > available:
        raise FireProblem(
            f"{what} keyframed over {frames} frames need about {needed / 1e9:.1f} GB of memory, but "
            f"only {available / 1e9:.1f} GB is free: lower the Lights or bake fewer frames at a time"
        )


def _obstacles_text(obstacles) -> str:
    """The obstacles of ``obstacles`` ((name, faces, bytes) each) in words, the largest first."""
    largest = sorted(obstacles, key=lambda o: -o[2])
    named = ", ".join(f'"{name}" ({faces:,} faces, {size / 1e9:.1f} GB)' for name, faces, size in largest[:3])
    more = f" and {len(largest) - 3} more" if len(largest) > 3 else ""
    return f"the obstacle{'s' if len(largest) > 1 else ''} {named}{more}"


def check_obstacle_memory(obstacles, available=None):
    """Building the obstacles' distance fields (``obstacles``: (name, faces, bytes) each,
    ``core.memory.obstacle_bytes``) must fit in the memory that is free: otherwise none is built."""
    needed = sum(size for _, _, size in obstacles)
    available = available_memory_bytes() if available is None else available
    if available is not None and needed > available:
        named = _obstacles_text(obstacles)
        raise FireProblem(
            f"{named[0].upper()}{named[1:]} {'need' if len(obstacles) > 1 else 'needs'} about "
            f"{needed / 1e9:.1f} GB of memory to build, but only {available / 1e9:.1f} GB is free: use a "
            f"simpler mesh for the Collision (a Decimate, or a low-poly stand-in) or switch its Collision off"
        )


def check_memory(
    resolution: int, grid, tiles: int, grids=None, smoke_divisor=None, available=None, obstacles=(), light_bytes=0
):
    """A frame of the fire (``tiles``: the 8³ tiles it can touch, ``core.memory.touched_tiles``; ``grids`` and
    ``smoke_divisor``: what it holds, ``core.memory.frame_bytes``), with the obstacles' fields (``obstacles``:
    (name, faces, bytes) each) and the lights (``light_bytes``), must fit in the memory that is free: otherwise
    the bake does not start."""
    frame = memory.frame_bytes(grid, tiles, grids, smoke_divisor)
    others = sum(size for _, _, size in obstacles) + int(light_bytes)
    needed = frame + others
    available = available_memory_bytes() if available is None else available
    if available is None or needed <= available:
        return
    shape = " × ".join(str(n) for n in grid.shape)
    frame_text = (
        f"Resolution {resolution} needs up to {frame / 1e9:.1f} GB of memory per frame (the fire can reach "
        f"{tiles} tiles of 8³ voxels of the domain's {shape})"
    )
    # Only what the message can show (0.1 GB or more) is named: "the lights 0.0 GB" would only confuse.
    obstacles = [o for o in obstacles if o[2] >= 0.05e9]
    light_bytes = light_bytes if light_bytes >= 0.05e9 else 0
    if not obstacles and not light_bytes:
        raise FireProblem(f"{frame_text}, but only {available / 1e9:.1f} GB is free: lower the resolution")
    parts, remedies = [], ["lower the resolution"]
    if obstacles:
        parts.append(_obstacles_text(obstacles))
        remedies.append("simplify the obstacles")
    if light_bytes:
        parts.append(f"the lights {light_bytes / 1e9:.1f} GB")
        remedies.append("lower the Lights")
    raise FireProblem(
        f"{frame_text} and {' and '.join(parts)}: {needed / 1e9:.1f} GB in all, but only "
        f"{available / 1e9:.1f} GB is free: {', '.join(remedies[:-1])} or {remedies[-1]}"
    )
