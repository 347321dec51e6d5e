"""The README's animated picture of the live preview's volume (docs/images/volume_preview.gif): the Campfire as
Add > Fire builds it, its Live Preview set to show the volume at the Preview Resolution 48, scrubbed forward and
back; each frame the preview shows is rendered with EEVEE, as the viewport's Rendered mode draws it.

    .venv/bin/python -m tools.volume_preview_gif        (about a minute on two cores)

A capture of a real viewport is not possible with the bpy module (it has no window): the frames are renders of
the scene the preview leaves at each frame, nothing baked. EEVEE needs Mesa's EGL headless (tools/test.sh).
"""

import os
import pathlib
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "images" / "volume_preview.gif"
os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_gif_user_"))

import bpy  # noqa: E402

import blender_fire_addon  # noqa: E402
from tools import fire_render  # noqa: E402

SIZE, SAMPLES = (240, 180), 8
SCRUB = [*range(2, 49, 2), 36, 30, 24, 18, 24, 30, 36, 42, 48]
"""Frames shown in turn: played forward from the start, then scrubbed back and forth."""


def main():
    blender_fire_addon.register()
    try:
        with tempfile.TemporaryDirectory(prefix="glimmer_gif_") as scratch:
            scratch = pathlib.Path(scratch)
            domain = fire_render.preset_fire("CAMPFIRE", 48, scratch / "cache")
            scene = bpy.context.scene
            preview = domain.fire.domain.preview
            preview.display = "VOLUME"
            preview.resolution = 48
            scene.frame_set(1)
            preview.enabled = True
            fire_render.stage(scene, domain, width=SIZE[0], height=SIZE[1], samples=SAMPLES)
            fire_render.use_eevee(scene, domain, samples=SAMPLES)
            pngs = [fire_render.render_frame(scene, f, scratch / f"preview_{i:03d}.png") for i, f in enumerate(SCRUB)]
            gif = fire_render.write_preview_gif(pngs, OUT, fps=12)
            print(f"wrote {gif.relative_to(ROOT)}", flush=True)
            preview.enabled = False
    finally:
        blender_fire_addon.unregister()
    os._exit(0)  # bpy 4.5 may hang at exit; everything is unregistered


if __name__ == "__main__":
    main()
