"""A preset fire's hero shot: the flames filling the frame, as artists judge a fire tool (issue 23).

An orthographic camera from the front (-Y) whose frame height is ``FLAME_MARGIN`` × the visible flame's
height (the baked frame's flame grid above twice the material's threshold), centred on it; a dark world, no
floor; Cycles on the CPU. The burning objects stay (one sees the logs through the base).

    .venv/bin/python -m tools.hero_render CAMPFIRE                      # its own resolution, 640 × 360
    .venv/bin/python -m tools.hero_render TORCH --size 1280 720 --samples 64 --resolution 112
    .venv/bin/python -m tools.hero_render CAMPFIRE --size 1280 720 --samples 20 --readme   # the README's
    .venv/bin/python -m tools.hero_render CAMPFIRE --keep out/hero_bakes       # bake once, keep the scene
    .venv/bin/python -m tools.hero_render CAMPFIRE --rerender out/hero_bakes/campfire_r72.blend --samples 16

Writes out/hero_render/<preset>_r<resolution>_<frame>.png (--readme: docs/images/<preset>_hero.png) and
prints the hero measures (tests/support/hero_look.py). ``--keep`` saves the staged, baked scene and its cache
in a folder; ``--rerender`` opens such a scene, gives its domain a new fire material from
content/material.py as it is now, and renders it again: a change to the material (its ramp, its sheet step,
its opacity) is judged on the same bake in seconds, without baking again. Runs inside bpy (``main``
registers the extension).
"""

import argparse
import os
import pathlib
import tempfile

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUT = ROOT / "out" / "hero_render"
README_IMAGES = ROOT / "docs" / "images"
FLAME_MARGIN = 1.15
"""Frame height over the visible flame's height (the issue's hero framing)."""
FRAMES = 36
"""Frames baked before the shot: the fire stands up and has puffed a few times."""


def visible_flame_bounds(domain, frame):
    """(lo, hi) world corners of the frame's visible flame (flame above twice the ramp's start; the 0.2nd and
    99.8th percentiles per axis, so a stray wisp does not stretch the frame)."""
    from blender_fire_addon.bake import folder as bake_folder
    from blender_fire_addon.bake import vdb_io
    from blender_fire_addon.content import material
    from blender_fire_addon.scene import paths

    path = bake_folder.frame_file(paths.absolute_path(domain.fire.domain.bake_directory), frame)
    grid = vdb_io.read_frame(path)["flame"]
    index = np.argwhere(grid.values > 2 * material.FLAME_RANGE[0]) + grid.origin
    local = index @ grid.index_to_world[:3, :3].T + grid.index_to_world[:3, 3]
    m = np.array(domain.matrix_world)
    world = local @ m[:3, :3].T + m[:3, 3]
    return np.percentile(world, 0.2, axis=0), np.percentile(world, 99.8, axis=0)


def hero_stage(scene, domain, frame, *, width=640, height=360, samples=32):
    """Camera, world and Cycles settings for the hero shot of ``domain``'s baked ``frame``. Returns the camera."""
    import bpy
    from mathutils import Vector

    from tools import fire_render

    lo, hi = visible_flame_bounds(domain, frame)
    aspect = width / height
    frame_height = max(FLAME_MARGIN * (hi[2] - lo[2]), 1.05 * (hi[0] - lo[0]) / aspect)
    camera_data = bpy.data.cameras.new("Hero Camera")
    camera_data.type = "ORTHO"
    camera_data.sensor_fit = "HORIZONTAL"
    camera_data.ortho_scale = frame_height * aspect  # the frame's width
    depth = float(hi[1] - lo[1]) + 2.0 * frame_height
    camera_data.clip_start, camera_data.clip_end = 0.01 * frame_height, 10.0 * depth
    camera = bpy.data.objects.new("Hero Camera", camera_data)
    centre = (lo + hi) / 2
    camera.location = Vector((centre[0], lo[1] - depth, centre[2]))
    camera.rotation_euler = (np.pi / 2, 0.0, 0.0)
    scene.collection.objects.link(camera)
    scene.camera = camera

    fire_render.dark_world(scene, strength=0.2)  # darker than the stage's: the flames alone light the picture
    fire_render.use_cycles_on_cpu(scene, samples=samples, width=width, height=height, adaptive_sampling=False)
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_depth = "8"
    scene.view_settings.view_transform = "AgX"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    return camera


def bake_preset(key, cache, *, frames=FRAMES, resolution=None):
    """The preset fire as Add > Fire builds it, baked at ``resolution`` (or its own) into ``cache``."""
    import bpy

    from tools import fire_render

    domain = fire_render.preset_fire(key, frames, cache, resolution)
    if bpy.ops.fire.bake(domain=domain.name) != {"FINISHED"}:
        raise RuntimeError(f"the {key} bake failed")
    return domain


def render_hero(scene, domain, frame, path, **stage):
    """Stage and render the hero shot of ``frame`` to ``path``; its display pixels (rows, columns, 3), row
    0 at the top."""
    import bpy

    from tools.images import read_png

    hero_stage(scene, domain, frame, **stage)
    scene.frame_set(frame)
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    return read_png(path)


def rerender_with_current_material(blend, path, *, width, height, samples):
    """Open the hero scene saved by ``--keep`` (``blend``), give its fire domain a new fire material (as
    content/material.py builds it now), render its hero frame to ``path`` without the embers (as test_hero_look
    measures it); its display pixels."""
    import bpy

    from blender_fire_addon.content import material
    from tools.images import read_png

    bpy.ops.wm.open_mainfile(filepath=str(blend))
    scene = bpy.context.scene
    domains = [ob for ob in scene.objects if ob.type == "VOLUME" and material.domain_material(ob) is not None]
    if len(domains) != 1:
        raise RuntimeError(f"{blend} holds {len(domains)} fire domains, not one (save it with --keep)")
    domains[0].data.materials[0] = material.new_fire_material()
    for ob in scene.objects:  # sparks are no flame: out of the measured picture, as in test_hero_look
        if ob.name.endswith("Embers"):
            ob.hide_render = True
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.cycles.samples = samples
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    return read_png(path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("preset")
    parser.add_argument("--frames", type=int, default=FRAMES)
    parser.add_argument("--size", type=int, nargs=2, default=(640, 360))
    parser.add_argument("--samples", type=int, default=32)
    parser.add_argument("--resolution", type=int, nargs="+", help="resolutions (default: the preset's)")
    parser.add_argument("--out", type=pathlib.Path, default=OUT)
    parser.add_argument(
        "--readme", action="store_true", help="write the README's close-up, docs/images/<preset>_hero.png"
    )
    parser.add_argument("--keep", type=pathlib.Path, help="save the baked, staged scene and its cache here")
    parser.add_argument("--rerender", type=pathlib.Path, help="a scene saved by --keep: render it again")
    args = parser.parse_args()
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_fire_hero_user_"))
    import bpy

    from tests.support import hero_look
    from tools.blender_script import add_on_registered

    args.out.mkdir(parents=True, exist_ok=True)
    with add_on_registered():
        if args.rerender is not None:
            path = args.out / f"{args.rerender.stem}_rerendered.png"
            pixels = rerender_with_current_material(
                args.rerender, path, width=args.size[0], height=args.size[1], samples=args.samples
            )
            print(f"wrote {path}", flush=True)
            print(hero_look.measure(hero_look.luminance(pixels)), flush=True)
            return
        with tempfile.TemporaryDirectory() as scratch:
            if args.keep is not None:
                args.keep.mkdir(parents=True, exist_ok=True)
                scratch = str(args.keep.resolve())
            for resolution in args.resolution or [None]:
                domain = bake_preset(
                    args.preset, pathlib.Path(scratch) / str(resolution), frames=args.frames, resolution=resolution
                )
                resolution = domain.fire.domain.resolution
                if not args.readme:  # sparks are no flame: out of the measured picture, as in test_hero_look
                    for ob in bpy.context.scene.objects:
                        if ob.name.endswith("Embers"):
                            ob.hide_render = True
                path = args.out / f"{args.preset.lower()}_r{resolution}_{args.frames:04d}.png"
                if args.readme:
                    path = README_IMAGES / f"{args.preset.lower()}_hero.png"
                pixels = render_hero(
                    bpy.context.scene,
                    domain,
                    args.frames,
                    path,
                    width=args.size[0],
                    height=args.size[1],
                    samples=args.samples,
                )
                print(f"wrote {path}", flush=True)
                print(hero_look.measure(hero_look.luminance(pixels)), flush=True)
                if args.keep is not None:
                    kept = args.keep.resolve() / f"{args.preset.lower()}_r{resolution}.blend"
                    bpy.ops.wm.save_as_mainfile(filepath=str(kept), copy=True)
                    print(f"kept {kept}", flush=True)


if __name__ == "__main__":
    from tools.blender_script import exit_skipping_teardown

    np.seterr(all="ignore")
    main()
    exit_skipping_teardown()
