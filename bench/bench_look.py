"""What each fire looks like, in numbers: flame height and width, live glimmers, seconds per frame, puffing.

Scenes, built as an artist would and baked with ``bpy.ops.fire.bake`` at their default resolution:

* ``cube``: Blender's default scene (``read_factory_settings()``), its cube, Quick Fire;
* ``plane``: a 1 m plane, Quick Fire (``plane:0.25``, ``plane:4`` for other sizes);
* the preset fires by key (``CANDLE``, ``TORCH``, ``CAMPFIRE``, ``BURNING_RING``, ``MOVING_TORCH``, ``TEMPEST``).

Per baked frame, from the VDB files: the top of the region where density > 0.1, above the emitters' top and
above their lowest point; its width along X; the lowest voxel with any density, against the emitters'
lowest point (over all frames); and from the state files the live glimmer count. The figures are
medians over the frames after ``--settle`` seconds. ``seconds`` is the bake's own timer per frame (scene
reading, engine, files); ``engine``: the engine's share. With ``--spectrum``, the share of the 0.3–6 Hz power
of the upper flame's density (above half the median flame top) within ±25 % of the puffing frequency, f/√D
(f the domain's Frequency at 1 m, 1.5 by default).

    .venv/bin/python bench/bench_look.py cube plane CANDLE --seconds 3
    .venv/bin/python bench/bench_look.py cube --render out/look      # also a Cycles still of the last frame
"""

import argparse
import os
import pathlib
import statistics
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_look_user_"))

import bpy  # noqa: E402
import numpy as np  # noqa: E402
from mathutils import Vector  # noqa: E402

import blender_fire_addon  # noqa: E402
from blender_fire_addon.bake import folder as bake_folder  # noqa: E402
from blender_fire_addon.bake import vdb_io  # noqa: E402
from blender_fire_addon.content import preset_scenes  # noqa: E402
from blender_fire_addon.core import Footprint, bounds_diameter, scale_factor  # noqa: E402
from blender_fire_addon.core.metrics import spectral_peak  # noqa: E402
from blender_fire_addon.scene import domains, engine_settings, paths  # noqa: E402

PRESETS = [p.key for p in preset_scenes.PRESET_FIRES]


def build(name):
    """Build scene ``name``; returns its domain."""
    if name == "cube":
        bpy.ops.wm.read_factory_settings()
        cube = bpy.data.objects["Cube"]
        for ob in bpy.context.selected_objects:
            ob.select_set(False)
        cube.select_set(True)
        bpy.context.view_layer.objects.active = cube
        bpy.ops.fire.quick_fire()
        return bpy.context.active_object
    bpy.ops.wm.read_factory_settings(use_empty=True)
    if name.startswith("plane"):
        size = float(name.split(":")[1]) if ":" in name else 1.0
        bpy.ops.mesh.primitive_plane_add(size=size)
        bpy.ops.fire.quick_fire()
        return bpy.context.active_object
    bpy.ops.fire.add_preset_fire(preset=name)
    return bpy.context.active_object


def emitter_bounds(scene, domain):
    corners = [ob.matrix_world @ Vector(c) for ob in domains.emitters_of(scene, domain) for c in ob.bound_box]
    lo = np.array([min(c[a] for c in corners) for a in range(3)])
    hi = np.array([max(c[a] for c in corners) for a in range(3)])
    return lo, hi


def frame_figures(path, domain):
    """(flame top z, width along x, upper-flame density by height bins) of one baked frame, world metres."""
    frame = vdb_io.read_frame(path)
    grid = frame["density"]
    if grid.values.size == 0:
        return None
    m = np.array(domain.matrix_world) @ grid.index_to_world
    index = np.argwhere(grid.values > 0.1)
    if index.size == 0:
        return None
    ijk = index + grid.origin
    world = ijk @ m[:3, :3].T + m[:3, 3]
    all_index = np.argwhere(grid.values > 0)
    all_world = (all_index + grid.origin) @ m[:3, :3].T + m[:3, 3]
    return (
        world[:, 2].max(),
        np.ptp(world[:, 0]),
        (all_world[:, 2], grid.values[grid.values > 0]),
        all_world[:, 2].min(),
    )


def apply_changes(domain, changes):
    """``path=value`` strings (``density.thickness=0.1``, ``emitter.glimmer_rate=600``) onto the domain's
    settings, or onto every emitter's with the ``emitter.`` prefix."""
    targets = {"emitter": [ob.fire.emitter for ob in domains.emitters_of(bpy.context.scene, domain)]}
    for change in changes:
        path, value = change.split("=", 1)
        value = eval(value, {})  # a benchmark's own command line
        *groups, prop = path.split(".")
        if groups and groups[0] == "emitter":
            owners = targets["emitter"]
            groups = groups[1:]
        else:
            owners = [domain.fire.domain]
        for owner in owners:
            for group in groups:
                owner = getattr(owner, group)
            setattr(owner, prop, value)


def measure(name, seconds, settle, spectrum, render_dir, changes=(), zoom=1.0, sequence=1):
    domain = build(name)
    apply_changes(domain, changes)
    scene = bpy.context.scene
    settings = domain.fire.domain
    fps = scene.render.fps / scene.render.fps_base
    frames = int(round(seconds * fps))
    settings.use_scene_frame_range = False
    settings.frame_start, settings.frame_end = 1, frames
    cache = pathlib.Path(tempfile.mkdtemp(prefix="glimmer_look_cache_"))
    settings.cache_directory = str(cache)
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
    folder = paths.absolute_path(settings.bake_directory)
    marker = bake_folder.read_marker(folder)
    lo, hi = emitter_bounds(scene, domain)
    tops, widths, counts, uppers, lowest = [], [], [], [], []
    first = int(settle * fps) + 1
    for f in range(first, frames + 1):
        figures = frame_figures(bake_folder.frame_file(folder, f), domain)
        state = bake_folder.read_npz(bake_folder.state_file(folder, f))
        counts.append(len(state["glimmers/age"]))
        if figures is None:
            tops.append(np.nan)
            widths.append(0.0)
            uppers.append(None)
            continue
        tops.append(figures[0])
        widths.append(figures[1])
        uppers.append(figures[2])
        lowest.append(figures[3])
    top = float(np.nanmedian(tops)) if np.any(np.isfinite(tops)) else float("nan")
    row = {
        "scene": name,
        "resolution": settings.resolution,
        "above_top": top - hi[2],
        "above_base": top - lo[2],
        "width": statistics.median(widths),
        "lowest": min(lowest) - lo[2] if lowest else float("nan"),
        "glimmers": statistics.median(counts),
        "seconds": marker["seconds"]["total"] / frames,
        "engine": marker["seconds"]["engine"] / frames,
    }
    if spectrum:
        size = engine_settings.fire_settings(settings, 0.01, []).size
        k = scale_factor(size, Footprint(np.zeros(3), 0.0, bounds_diameter(lo, hi)))
        diameter = k * size.reference_diameter
        half = (lo[2] + top) / 2
        series = np.array([0.0 if u is None else float(u[1][u[0] > half].sum()) for u in uppers])
        row["puff_hz"] = settings.puffing.frequency / np.sqrt(diameter)
        row["peak_hz"], row["peak_share"] = spectral_peak(series, fps, row["puff_hz"])
    if render_dir is not None:
        render_still(scene, domain, name, frames, pathlib.Path(render_dir), zoom, sequence)
    return row


def frame_flames(scene, domain, camera):
    """Point ``camera`` (looking along +Y) at the emitters and 1.6 expected flame heights above them."""
    import math

    lo, hi = emitter_bounds(scene, domain)
    size = engine_settings.fire_settings(domain.fire.domain, 0.01, []).size
    k = scale_factor(size, Footprint(np.zeros(3), 0.0, bounds_diameter(lo, hi)))
    flames = size.reference_flame_height * k
    bottom, top = lo[2] - 0.05 * flames, hi[2] + 1.6 * flames
    half_height = (top - bottom) / 2
    half_width = max((hi[0] - lo[0]) / 2 + 0.3 * flames, half_height * 4 / 3) / (4 / 3)
    distance = half_width * 4 / 3 / math.tan(math.atan(18 / 50)) * 1.1
    target = Vector(((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (bottom + top) / 2))
    elevation = math.radians(8)
    camera.location = target + Vector((0, -distance * math.cos(elevation), distance * math.sin(elevation)))
    camera.rotation_euler = (math.pi / 2 - elevation, 0, 0)


def render_still(scene, domain, name, frame, out, zoom=1.0, sequence=1):
    from tools import fire_render

    out.mkdir(parents=True, exist_ok=True)
    if name == "cube":  # Blender's default scene as it is: its camera, its light, its grey world
        scene.render.engine = "CYCLES"
        scene.cycles.device = "CPU"
        scene.cycles.samples = 16
        scene.cycles.use_denoising = False
        if hasattr(scene.cycles, "volume_biased"):
            scene.cycles.volume_biased = True
        scene.render.resolution_x, scene.render.resolution_y = 240, 180
        scene.render.resolution_percentage = 100
    else:
        camera = fire_render.stage(scene, domain, width=240, height=180, samples=16, zoom=zoom)
        if zoom < 0:  # frame the emitters and the flames above them instead of the whole domain
            frame_flames(scene, domain, camera)
    stem = name.replace(":", "_")
    if sequence <= 1:
        fire_render.render_frame(scene, frame, out / f"{stem}.png")
        return
    for n in range(sequence):  # the last ``sequence`` frames, every second one
        f = frame - 2 * (sequence - 1 - n)
        fire_render.render_frame(scene, f, out / f"{stem}_{f:04d}.png")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="*", default=["cube", "plane", *PRESETS])
    parser.add_argument("--seconds", type=float, default=3.0, help="length of each bake")
    parser.add_argument("--settle", type=float, default=1.0, help="seconds left out at the start")
    parser.add_argument("--spectrum", action="store_true")
    parser.add_argument("--render", default=None, help="folder for a Cycles still of each scene's last frame")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="PATH=VALUE",
        help="change a domain setting (density.thickness=0.1) or every emitter's "
        "(emitter.glimmer_rate=600) before baking",
    )
    parser.add_argument("--sequence", type=int, default=1, help="render this many frames (every second one)")
    parser.add_argument(
        "--zoom", type=float, default=1.0, help="closer camera for the staged scenes (negative: frame the flames)"
    )
    args = parser.parse_args()
    blender_fire_addon.register()
    rows = []
    for name in args.scenes:
        rows.append(
            measure(name, args.seconds, args.settle, args.spectrum, args.render, args.set, args.zoom, args.sequence)
        )
        r = rows[-1]
        extra = (
            f"  puff {r['puff_hz']:.2f} Hz: peak {r['peak_hz']:.2f} Hz, {r['peak_share']:.0%} within ±25 %"
            if "puff_hz" in r
            else ""
        )
        print(
            f"{r['scene']:>14} res {r['resolution']:>3}  above top {r['above_top']:6.3f} m  above base "
            f"{r['above_base']:6.3f} m  width {r['width']:6.3f} m  glimmers {r['glimmers']:7.0f}  "
            f"lowest {r['lowest']:+.3f} m  {r['seconds']:.3f} s/frame (engine {r['engine']:.3f}){extra}",
            flush=True,
        )
    sys.stdout.flush()
    os._exit(0)


if __name__ == "__main__":
    main()
