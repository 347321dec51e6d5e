"""The README's side by side of the two ways to push a fire (docs/images/fields_side_by_side.png): the Torch
preset as it is, blown by a Blender **Wind** force field, and pushed by the extension's own **Fire Source**
Empty (the paper's flow primitive). Both stand left of the flame and push it right.

    .venv/bin/python -m tools.field_pictures      (from the repository root; about a minute on two cores)

Real bakes and Cycles renders, staged by tools/fire_render.py (Blender's default view), like make_pictures.py.
"""

import math
import os
import pathlib
import tempfile

import numpy as np

from tools.blender_script import add_on_registered, exit_skipping_teardown

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "images" / "fields_side_by_side.png"
FRAMES = 30
SIZE, SAMPLES = (320, 400), 24  # halved to 160 × 200 per panel
WIND_STRENGTH = 0.8  # a Wind of strength 0.8 (flow 1): a 0.8 m/s breeze
SOURCE_POWER, SOURCE_RADIUS = 2.0, 0.6  # m/s at the Empty, reaching 0.6 m


def _torch(cache):
    import bpy

    from tools import fire_render

    domain = fire_render.preset_fire("TORCH", FRAMES, cache)
    # A box wider to the right, where the flames are pushed (the preset's fits a flame in still air).
    domain.scale.x *= 1.6
    domain.location.x += 0.18
    bpy.context.view_layer.update()
    return domain


def _flame_centre(domain):
    from blender_fire_addon.scene.domains import domain_bounds

    lo, hi = domain_bounds(domain)
    return (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), lo[2] + 0.45 * (hi[2] - lo[2]))


def _add_wind(domain):
    import bpy

    x, y, z = _flame_centre(domain)
    bpy.ops.object.effector_add(type="WIND", location=(x - 0.4, y, z), rotation=(0.0, math.pi / 2, 0.0))
    bpy.context.active_object.field.strength = WIND_STRENGTH  # blows along its local Z: +X


def _add_source(domain):
    import bpy

    x, y, z = _flame_centre(domain)
    empty = bpy.data.objects.new("Fire Source", None)
    bpy.context.scene.collection.objects.link(empty)
    empty.location = (x - 0.4, y, z)
    empty.fire.role = "FLOW"
    flow = empty.fire.flow
    flow.domain, flow.kind, flow.power, flow.radius = domain, "SOURCE", SOURCE_POWER, SOURCE_RADIUS


def _labelled(rgb, label):
    from PIL import Image, ImageDraw

    image = Image.fromarray((np.clip(rgb, 0, 1) * 255).astype(np.uint8))
    ImageDraw.Draw(image).text((6, 4), label, fill=(230, 230, 230))
    return np.asarray(image).astype(np.float32) / 255


def main():
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_fire_pictures_user_"))
    import bpy

    from tools import fire_render
    from tools.images import read_png, save_png
    from tools.make_pictures import halved

    panels = []
    with add_on_registered():
        with tempfile.TemporaryDirectory() as scratch:
            scratch = pathlib.Path(scratch)
            for name, label, push in (
                ("still", "still air", None),
                ("wind", f"Blender Wind field, strength {WIND_STRENGTH:g}", _add_wind),
                ("source", f"Fire Source Empty, power {SOURCE_POWER:g}", _add_source),
            ):
                domain = _torch(scratch / name)
                if push is not None:
                    push(domain)
                if bpy.ops.fire.bake(domain=domain.name) != {"FINISHED"}:
                    raise RuntimeError(f"the {name} bake failed")
                scene = bpy.context.scene
                fire_render.stage(scene, domain, width=SIZE[0], height=SIZE[1], samples=SAMPLES)
                still = fire_render.render_frame(scene, FRAMES, scratch / f"{name}.png")
                panels.append(_labelled(halved(read_png(still)), label))
                print(f"rendered {label}", flush=True)
        save_png(OUT, np.concatenate(panels, axis=1))
        print(f"wrote {OUT.relative_to(ROOT)}", flush=True)


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
    exit_skipping_teardown()
