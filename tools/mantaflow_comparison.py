"""The first thing a new user tries, with our fire and with Mantaflow's: Blender's default scene, the cube,
Quick Fire (ours) or Quick Smoke › Fire (Mantaflow), bake, render frame 48 with the scene's own camera, light,
world and view transform. Writes docs/images/default_cube_glimmer_fire.png and
docs/images/default_cube_mantaflow.png (and a side-by-side docs/images/default_cube_comparison.png).

    .venv/bin/python -m tools.mantaflow_comparison [OUTDIR]     (from the repository root; needs /usr/bin/blender)

Mantaflow cannot bake in the bpy module (since 4.2), so it bakes in Debian's Blender (3.4) at the same
resolution as ours; its OpenVDB frames are then shown in this Blender on a Volume object at the Mantaflow
domain's place, with the fire material Quick Smoke makes here. Both fires are rendered by the same Cycles.
"""

import json
import os
import pathlib
import subprocess
import sys
import tempfile

from tools.blender_script import add_on_registered, exit_skipping_teardown

ROOT = pathlib.Path(__file__).resolve().parents[1]
RESOLUTION = 64
FRAMES = 48
SIZE, SAMPLES = (480, 270), 32

MANTAFLOW_BAKE = r"""
import bpy, json, os, sys
out = sys.argv[sys.argv.index("--") + 1]
res, frames = int(sys.argv[-2]), int(sys.argv[-1])
bpy.ops.wm.read_factory_settings()
scene = bpy.context.scene
scene.frame_end = frames
cube = scene.objects["Cube"]
for ob in scene.objects:
    ob.select_set(False)
cube.select_set(True)
bpy.context.view_layer.objects.active = cube
bpy.ops.object.quick_smoke(style="FIRE")
domain = next(o for o in scene.objects if o.modifiers.get("Fluid") and o.modifiers["Fluid"].fluid_type == "DOMAIN")
settings = domain.modifiers["Fluid"].domain_settings
settings.resolution_max = res
settings.cache_directory = os.path.join(out, "cache")
settings.cache_type = "ALL"
settings.cache_frame_start, settings.cache_frame_end = 1, frames
with bpy.context.temp_override(object=domain, active_object=domain, scene=scene):
    bpy.ops.fluid.bake_all()
corners = [domain.matrix_world @ __import__("mathutils").Vector(c) for c in domain.bound_box]
low = [min(c[a] for c in corners) for a in range(3)]
high = [max(c[a] for c in corners) for a in range(3)]
with open(os.path.join(out, "domain.json"), "w") as handle:
    json.dump({"min": low, "max": high, "resolution": res}, handle)
"""


def bake_mantaflow(out: pathlib.Path):
    script = out / "mantaflow_bake.py"
    script.write_text(MANTAFLOW_BAKE)  # run in the scratch folder: Mantaflow leaves files in its cwd
    subprocess.run(
        [
            "/usr/bin/blender",
            "-b",
            "--factory-startup",
            "--python",
            str(script),
            "--",
            str(out),
            str(RESOLUTION),
            str(FRAMES),
        ],
        check=True,
        stdout=subprocess.DEVNULL,
        cwd=out,
    )
    return json.loads((out / "domain.json").read_text())


def _render(scene, path):
    from tools import fire_render

    fire_render.use_cycles_on_cpu(scene, samples=SAMPLES, width=SIZE[0], height=SIZE[1], adaptive_sampling=True)
    scene.frame_set(FRAMES)
    scene.render.filepath = str(path)
    import bpy

    bpy.ops.render.render(write_still=True)


def _select_cube():
    import bpy

    cube = bpy.context.scene.objects["Cube"]
    for ob in bpy.context.scene.objects:
        ob.select_set(False)
    cube.select_set(True)
    bpy.context.view_layer.objects.active = cube
    return cube


def render_ours(path, cache):
    import bpy

    bpy.ops.wm.read_factory_settings()
    _select_cube()
    bpy.ops.fire.quick_fire()
    domain = bpy.context.active_object
    domain.fire.domain.cache_directory = str(cache)
    domain.fire.domain.use_scene_frame_range = False
    domain.fire.domain.frame_start, domain.fire.domain.frame_end = 1, FRAMES
    if bpy.ops.fire.bake(domain=domain.name) != {"FINISHED"}:
        raise RuntimeError("our bake failed")
    _render(bpy.context.scene, path)


def render_mantaflow(path, out, box):
    import bpy

    bpy.ops.wm.read_factory_settings()
    _select_cube()
    bpy.ops.object.quick_smoke(style="FIRE")  # for its fire material, as this Blender makes it
    scene = bpy.context.scene
    domain = next(o for o in scene.objects if o.modifiers.get("Fluid") and o.modifiers["Fluid"].fluid_type == "DOMAIN")
    material = domain.active_material
    bpy.data.objects.remove(domain)
    volume = bpy.data.volumes.new("Mantaflow Fire")
    volume.filepath = str(out / "cache" / "data" / "fluid_data_0001.vdb")
    volume.is_sequence = True
    volume.frame_start, volume.frame_duration, volume.frame_offset = 1, FRAMES, 0
    volume.materials.append(material)
    shown = bpy.data.objects.new("Mantaflow Fire", volume)
    scene.collection.objects.link(shown)
    # The cache's voxel (0, 0, 0) is centred at the origin of its index space: half a voxel into the domain.
    voxel = max(h - low for low, h in zip(box["min"], box["max"])) / box["resolution"]
    shown.location = [low + voxel / 2 for low in box["min"]]
    _render(scene, path)  # the cube stays as Quick Smoke leaves it: wire in the viewport, rendered


def side_by_side(left, right, path):
    import bpy
    import numpy as np

    images = [bpy.data.images.load(str(p), check_existing=False) for p in (left, right)]
    width, height = images[0].size
    pixels = [np.array(image.pixels[:], np.float32).reshape(height, width, 4) for image in images]
    combined = bpy.data.images.new("comparison", width * 2, height, alpha=False)
    combined.pixels.foreach_set(np.concatenate(pixels, axis=1).ravel())
    combined.filepath_raw = str(path)
    combined.file_format = "PNG"
    combined.save()
    for image in (*images, combined):
        bpy.data.images.remove(image)


def main():
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "docs" / "images").resolve()
    out.mkdir(parents=True, exist_ok=True)
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_fire_compare_user_"))
    with tempfile.TemporaryDirectory() as scratch:
        scratch = pathlib.Path(scratch)
        box = bake_mantaflow(scratch)
        with add_on_registered():
            ours, theirs = out / "default_cube_glimmer_fire.png", out / "default_cube_mantaflow.png"
            render_ours(ours, scratch / "fire_cache")
            render_mantaflow(theirs, scratch, box)
            side_by_side(ours, theirs, out / "default_cube_comparison.png")
    print(f"wrote {out / 'default_cube_comparison.png'}")
    return 0


if __name__ == "__main__":
    exit_skipping_teardown(main())
