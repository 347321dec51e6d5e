"""Whether EEVEE can render here: headless it draws through Mesa's software EGL, without which the bpy module
crashes on its first EEVEE frame. ``require_eevee`` renders one tiny frame in a child process first, so a test
that needs EEVEE fails and says what is missing instead of taking the whole run down (or skipping)."""

import subprocess
import sys

import pytest

from tools import fire_render

EGL_PACKAGES = "libegl1 libegl-mesa0 libgl1-mesa-dri libgbm1"

_PROBE = """
import os, sys
import bpy
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.engine = sys.argv[1]
camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
scene.collection.objects.link(camera)
scene.camera = camera
scene.render.resolution_x = scene.render.resolution_y = 8
scene.render.filepath = sys.argv[2]
bpy.ops.render.render(write_still=True)
os._exit(0 if os.path.isfile(sys.argv[2]) else 3)
"""


def require_eevee(tmp_path):
    """Fail, naming what is missing, unless a child process can render an EEVEE frame."""
    path = tmp_path / "probe.png"
    try:
        done = subprocess.run(
            [sys.executable, "-c", _PROBE, fire_render.EEVEE_ENGINE, str(path)],
            capture_output=True,
            text=True,
            timeout=600,
        )
    except subprocess.TimeoutExpired:
        pytest.fail("EEVEE did not render an 8×8 frame within 10 minutes")
    if done.returncode != 0 or not path.is_file():
        egl = [line for line in (done.stdout + done.stderr).splitlines() if "EGL" in line][-3:]
        pytest.fail(
            f"EEVEE cannot render on this machine (exit code {done.returncode}"
            f"{', a crash' if done.returncode < 0 or done.returncode > 128 else ''}): headless it needs "
            f"Mesa's EGL — apt-get install {EGL_PACKAGES} (tools/test.sh does, as root) — or a GPU driver. "
            f"{' | '.join(egl)}"
        )
