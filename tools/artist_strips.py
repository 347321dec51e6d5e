"""The README's strips of the artist controls (docs/images/control_<name>.png): the Torch preset with one control
low, at its default and high, the rest as they are. Flicker Speed's strip shows two frames a twelfth of a second
apart at each value (a still cannot show a speed: the faster fire changes more between them).

    .venv/bin/python -m tools.artist_strips [--only flicker_speed …]   (from the repository root; about 20
    minutes on two shared cores)

Real bakes and Cycles renders, staged by tools/fire_render.py (Blender's default view), like field_pictures.py.
"""

import argparse
import os
import pathlib
import tempfile

import numpy as np

from tools.blender_script import add_on_registered, exit_skipping_teardown

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "images"
FRAMES = 30
SIZE, SAMPLES = (320, 440), 24  # halved to 160 × 220 per panel
BOX_TALLER, BOX_WIDER = 1.7, 1.4
"""The Torch's box, made taller and wider for every render of a strip alike, so the tallest and wildest flames
fit and the framing stays the same from panel to panel."""

STRIPS = (
    # (file stem, the domain property path it sets, label, (low, default, high))
    ("flame_height", "artist.flame_height", "Flame Height", (0.6, 1.0, 1.6)),
    ("wildness", "artist.wildness", "Wildness", (0.3, 1.0, 2.5)),
    ("flame_density", "artist.flame_density", "Flame Density", (0.4, 1.0, 2.5)),
    ("smoke", "smoke.amount", "Smoke", (0.0, 0.5, 1.0)),
    ("temperature", "artist.temperature", "Temperature", (0.7, 1.0, 1.5)),
    ("flicker_speed", "artist.flicker_speed", "Flicker Speed", (0.4, 1.0, 2.5)),
)
FLICKER_GAP = 2
"""Frames between the two frames of Flicker Speed's strip."""


def _torch(cache, path, value):
    import bpy

    from tools import fire_render

    domain = fire_render.preset_fire("TORCH", FRAMES, cache)
    bottom = domain.location.z - domain.scale.z
    domain.scale.z *= BOX_TALLER
    domain.scale.x *= BOX_WIDER
    domain.scale.y *= BOX_WIDER
    domain.location.z = bottom + domain.scale.z
    group, name = path.split(".")
    setattr(getattr(domain.fire.domain, group), name, value)
    bpy.context.view_layer.update()
    return domain


def _labelled(rgb, label):
    from PIL import Image, ImageDraw

    image = Image.fromarray((np.clip(rgb, 0, 1) * 255).astype(np.uint8))
    ImageDraw.Draw(image).text((6, 4), label, fill=(230, 230, 230))
    return np.asarray(image).astype(np.float32) / 255


def _render(scratch, name, path, value, frames):
    """The Torch with ``path`` at ``value``, baked and rendered at ``frames``: their halved pictures."""
    import bpy

    from tools import fire_render
    from tools.images import read_png
    from tools.make_pictures import halved

    domain = _torch(scratch / name, path, value)
    if bpy.ops.fire.bake(domain=domain.name) != {"FINISHED"}:
        raise RuntimeError(f"the {name} bake failed")
    scene = bpy.context.scene
    fire_render.stage(scene, domain, width=SIZE[0], height=SIZE[1], samples=SAMPLES)
    return [halved(read_png(fire_render.render_frame(scene, f, scratch / f"{name}_{f}.png"))) for f in frames]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", choices=[stem for stem, *_ in STRIPS], help="render only these strips")
    only = parser.parse_args().only
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_fire_pictures_user_"))
    from tools.images import save_png

    with add_on_registered():
        with tempfile.TemporaryDirectory() as scratch:
            scratch = pathlib.Path(scratch)
            default = None
            for stem, path, label, values in STRIPS:
                if only and stem not in only:
                    continue
                flicker = stem == "flicker_speed"
                frames = (FRAMES - FLICKER_GAP, FRAMES) if flicker else (FRAMES,)
                panels = []
                for value, which in zip(values, ("low", "default", "high"), strict=True):
                    if which == "default" and not flicker and stem != "smoke" and default is not None:
                        pictures = default  # every artist control's default is the same fire
                    else:
                        pictures = _render(scratch, f"{stem}_{which}", path, value, frames)
                        if which == "default" and stem != "smoke" and not flicker:
                            default = pictures
                    for i, picture in enumerate(pictures):
                        text = f"{label} {value:g}" + (f", frame {frames[i]}" if flicker else "")
                        panels.append(_labelled(picture, text))
                    print(f"rendered {label} {value:g}", flush=True)
                out = OUT / f"control_{stem}.png"
                save_png(out, np.concatenate(panels, axis=1))
                print(f"wrote {out.relative_to(ROOT)}", flush=True)


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
    exit_skipping_teardown()
