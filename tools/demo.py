"""The demo: a campfire made with the extension's preset, baked headless with the fire_bake command, and
rendered in Cycles — stills and an animated preview you can open.

    .venv/bin/python -m tools.demo [OUTDIR]        (default out/demo; `bash tools/demo.sh` runs this)

Run from the repository root.

What it does, as an artist would from a terminal:
 1. builds the Campfire preset fire (Add > Fire > Campfire), with a floor, camera and night sky, and saves
    OUTDIR/campfire.blend (open it in Blender 4.5+ with the extension installed);
 2. bakes it with `blender -c fire_bake OUTDIR/campfire.blend --save` (the command's handler, called with that
    argv in this bpy process) into OUTDIR/fire_cache/;
 3. renders OUTDIR/campfire_####.png stills and OUTDIR/campfire.gif from the saved file.
"""

import os
import pathlib
import sys
import tempfile
import time

from tools.blender_script import add_on_registered, exit_skipping_teardown

ROOT = pathlib.Path(__file__).resolve().parents[1]
FRAMES = (1, 48)  # two seconds at 24 fps
STILLS = (12, 24, 36, 48)
STILL_SIZE, STILL_SAMPLES = (480, 360), 32
GIF_SIZE, GIF_SAMPLES, GIF_STEP = (240, 180), 12, 2


def log(message):
    print(f"demo: {message}", flush=True)


def build_scene(blend_path):
    import bpy

    from tools import fire_render

    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.context.preferences.filepaths.save_version = 0  # no campfire.blend1 beside the demo's file
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = FRAMES
    bpy.ops.fire.add_preset_fire(preset="CAMPFIRE")
    domain = bpy.context.active_object
    domain.fire.domain.cache_directory = "//fire_cache/"  # beside the .blend
    _remove_earlier_bakes(blend_path.parent / "fire_cache", domain.name)
    fire_render.stage(scene, domain, width=STILL_SIZE[0], height=STILL_SIZE[1], samples=STILL_SAMPLES)
    bpy.ops.wm.save_as_mainfile(filepath=str(blend_path))
    return domain.name


def _remove_earlier_bakes(cache, domain_name):
    """The demo's earlier runs' bakes (the fire_bake command itself never deletes a bake)."""
    from blender_fire_addon.bake import folder as bake_folder

    for folder in bake_folder.domain_bake_folders(str(cache), domain_name):
        bake_folder.remove_bake_folder(folder)


def render(blend_path, out):
    import bpy

    from tools import fire_render

    bpy.ops.wm.open_mainfile(filepath=str(blend_path))
    scene = bpy.context.scene
    stills = []
    for frame in STILLS:
        stills.append(fire_render.render_frame(scene, frame, out / f"campfire_{frame:04d}.png"))
        log(f"rendered {stills[-1]}")
    scene.render.resolution_x, scene.render.resolution_y = GIF_SIZE
    scene.cycles.samples = GIF_SAMPLES
    with tempfile.TemporaryDirectory() as scratch:
        frames = [
            fire_render.render_frame(scene, f, pathlib.Path(scratch) / f"{f:04d}.png")
            for f in range(FRAMES[0], FRAMES[1] + 1, GIF_STEP)
        ]
        gif = fire_render.write_preview_gif(frames, out / "campfire.gif", fps=24 // GIF_STEP)
    log(f"wrote {gif} ({len(frames)} frames)")
    return stills, gif


def main():
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "out" / "demo").resolve()
    out.mkdir(parents=True, exist_ok=True)
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_fire_demo_user_"))
    from blender_fire_addon.bake import cli

    started = time.perf_counter()
    with add_on_registered():
        blend = out / "campfire.blend"
        domain = build_scene(blend)
        log(f"saved {blend}")
        argv = [str(blend), "--domain", domain, "--save"]
        log(f"baking: blender -c {cli.COMMAND} {' '.join(argv)}")
        code = cli.main(argv)
        if code != 0:
            log(f"the bake failed (exit {code})")
            return code
        render(blend, out)
    log(f"done in {time.perf_counter() - started:.0f} s: open {out / 'campfire.gif'} and the PNGs beside it")
    return 0


if __name__ == "__main__":
    exit_skipping_teardown(main())
