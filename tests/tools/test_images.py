"""The dev tools' pictures: PNGs round-trip through Blender's image saving, and a GIF keeps a render's dark
blue sky blue and its brown floor brown (the fixed 8×8×4 palette it replaced made them black and olive)."""

import os
import tempfile

import numpy as np
from PIL import Image

from tools import images

os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_fire_images_user_"))

SKY = (0.03, 0.05, 0.13)
FLOOR = (0.23, 0.14, 0.08)


def _scene_frame(phase, size=48):
    """A dark blue sky over a brown floor, with a fire gradient (red to yellow) in the middle."""
    frame = np.zeros((size, size, 3), np.float32)
    frame[: size // 2] = SKY
    frame[size // 2 :] = FLOOR
    ramp = np.linspace(0, 1, size // 2)[:, None]
    fire = np.hstack([np.ones_like(ramp), 0.2 + 0.7 * ramp, 0.05 + 0.2 * ramp])
    frame[size // 4 : 3 * size // 4, size // 2 - 4 + phase : size // 2 + 4 + phase] = fire[:, None, :]
    return frame


def test_a_png_saved_by_blender_reads_back_with_row_zero_at_the_top(tmp_path):
    picture = np.zeros((6, 8, 3), np.float32)
    picture[0, :, 0] = 1.0  # a red top row
    picture[:, 7, 2] = 0.5  # a blue right column
    images.save_png(tmp_path / "p.png", picture)
    back = images.read_png(tmp_path / "p.png")
    assert back.shape == (6, 8, 3)
    np.testing.assert_allclose(back, np.round(picture * 255) / 255, atol=1e-6)
    with Image.open(tmp_path / "p.png") as image:
        assert image.size == (8, 6) and np.asarray(image.convert("RGB"))[0, 0, 0] == 255


def test_a_gif_keeps_the_colours_of_the_render(tmp_path):
    frames = [_scene_frame(phase) for phase in range(4)]
    images.write_gif(tmp_path / "a.gif", frames, fps=12)
    with Image.open(tmp_path / "a.gif") as gif:
        assert gif.n_frames == 4 and gif.info["loop"] == 0
        gif.seek(2)
        shown = np.asarray(gif.convert("RGB")).astype(float) / 255
    for region, colour in ((shown[2, 2], SKY), (shown[-3, 2], FLOOR)):
        assert np.abs(region - colour).max() < 0.03, (region, colour)
