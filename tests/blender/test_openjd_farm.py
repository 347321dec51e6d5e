"""The farm job of docs/openjd (Open Job Description) run by ``openjd run``, the job engine behind AWS
Deadline Cloud, on this machine: a bake in parts, their load into the .blend, and its render. The Blender
command is the bpy-module stand-in of tests/support/blender_command.py. The parts must be the frames a
single bake writes, and the .blend must show them."""

import os
import pathlib
import shutil
import subprocess
import sys

import bpy
import pytest

from blender_fire_addon.bake import cli
from blender_fire_addon.bake import folder as bake_folder
from tests.support.blender_scenes import add_sphere, quick_fire, same_npz, vdb_contents

ROOT = pathlib.Path(__file__).resolve().parents[2]
TEMPLATE = ROOT / "docs" / "openjd" / "glimmer_fire_bake.yaml"
COMMAND = ROOT / "tests" / "support" / "blender_command.py"
OPENJD = shutil.which("openjd", path=os.path.dirname(sys.executable)) or shutil.which("openjd")


def test_openjd_runs_the_farm_job_and_its_parts_are_the_full_bake(empty_scene, cache_dir, tmp_path, openvdb, capsys):
    if OPENJD is None:  # tools/test.sh (FIRE_REQUIRE_BPY=1) has it: there, a missing runner fails
        (pytest.fail if os.environ.get("FIRE_REQUIRE_BPY") == "1" else pytest.skip)(
            "openjd-cli is not installed (tools/env.sh installs it)"
        )
    domain = quick_fire(add_sphere(radius=0.3, subdivisions=1), cache_dir=cache_dir, resolution=12, frames=(1, 4))
    domain.name = "Fire"
    scene = bpy.context.scene
    bpy.ops.object.camera_add(location=(0.0, -4.0, 0.8), rotation=(1.45, 0.0, 0.0))
    scene.camera = bpy.context.active_object
    scene.render.engine = "CYCLES"
    scene.cycles.samples = 1
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 32, 24, 100
    scene.render.image_settings.file_format = "PNG"
    blend = tmp_path / "shot.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    full = tmp_path / "full"
    assert cli.main([str(blend), "--domain", "Fire", "--output", str(full)]) == 0
    capsys.readouterr()

    parts, frames = tmp_path / "farm", tmp_path / "frames"
    params = {
        "BlenderCommand": f"{sys.executable} {COMMAND}",
        "SceneFile": blend,
        "Domain": "Fire",
        "FrameStart": 1,
        "FrameEnd": 4,
        "ChunkSize": 2,
        "OutputDir": parts,
        "RenderOutput": frames / "f_",
    }
    result = subprocess.run(
        [
            OPENJD,
            "run",
            str(TEMPLATE),
            "--step",
            "Render",
            "--run-dependencies",
            *(a for k, v in params.items() for a in ("-p", f"{k}={v}")),
        ],
        capture_output=True,
        text=True,
        timeout=900,
        cwd=tmp_path,
        env={**os.environ, "GLIMMER_FIRE_WORKERS": "1"},
    )  # tiny frames: no worker processes
    log = result.stdout + result.stderr
    assert result.returncode == 0, log[-4000:]
    assert "frames 1–2 into" in log and "frames 3–4 into" in log  # two parts, in order
    assert "resuming from the saved state of frame 2" in log

    for frame in range(1, 5):
        assert vdb_contents(openvdb, bake_folder.frame_file(parts, frame)) == vdb_contents(
            openvdb, bake_folder.frame_file(full, frame)
        ), frame
        names = [bake_folder.lights_file]
        if os.path.exists(bake_folder.state_file(full, frame)):  # by default only the newest frame keeps its state
            names.append(bake_folder.state_file)
        for name in names:
            assert same_npz(name(parts, frame), name(full, frame)), (frame, name.__name__)
    assert os.path.exists(bake_folder.state_file(full, 4)) and os.path.exists(bake_folder.state_file(parts, 4))
    assert sorted(p.name for p in frames.iterdir()) == [f"f_{n:04d}.png" for n in range(1, 5)]

    bpy.ops.wm.open_mainfile(filepath=str(blend))  # LoadBake saved it showing the farm's frames
    shown = bpy.data.objects["Fire"].data
    assert bpy.path.abspath(shown.filepath).startswith(str(parts))
