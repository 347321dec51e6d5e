"""A bake's files, fingerprint and running state, without Blender."""

import numpy as np
import pytest

from blender_fire_addon.bake import folder as bake_folder
from blender_fire_addon.bake import state as bake_state
from blender_fire_addon.bake.fingerprint import bake_fingerprint
from blender_fire_addon.core import (
    DensitySettings,
    FireSettings,
    GridSpec,
    LightTableSettings,
    Simulation,
    SurfaceSource,
    shapes,
)
from blender_fire_addon.scene.problems import FireProblem


def test_new_bake_folders_are_numbered_past_every_earlier_one_and_marked(tmp_path):
    (tmp_path / "bake_0007").mkdir()
    folder, number = bake_folder.new_bake_folder(str(tmp_path), "Fire", (1, 48), after=3, fingerprint="abc")
    assert number == 8 and folder.endswith("bake_0008")
    assert bake_folder.read_marker(folder) == {"tool": "glimmer_fire", "domain": "Fire", "frames": [1, 48],
                                               "fingerprint": "abc"}
    again, _ = bake_folder.new_bake_folder(str(tmp_path), "Fire", (1, 48))
    assert again.endswith("bake_0009")
    assert bake_folder.domain_bake_folders(str(tmp_path), "Fire") == [folder, again]


def test_an_output_folder_takes_only_parts_of_one_bake(tmp_path):
    folder = str(tmp_path / "farm")
    bake_folder.claim_output_folder(folder, "Fire", 1, "f1")
    bake_folder.claim_output_folder(folder, "Fire", 1, "f1")  # another part of the same bake
    with pytest.raises(bake_folder.BakeFolderError, match="another domain"):
        bake_folder.claim_output_folder(folder, "Torch", 1, "f1")
    with pytest.raises(bake_folder.BakeFolderError, match="other settings"):
        bake_folder.claim_output_folder(folder, "Fire", 1, "f2")
    stray = tmp_path / "stray"
    stray.mkdir()
    (stray / "fire_0001.vdb").write_bytes(b"")
    with pytest.raises(FireProblem, match="without a bake marker"):  # folder errors are problems for the artist
        bake_folder.claim_output_folder(str(stray), "Fire", 1, "f1")


def test_freeing_a_bake_deletes_only_what_a_bake_wrote(tmp_path):
    folder, _ = bake_folder.new_bake_folder(str(tmp_path), "Fire", (1, 2))
    bake_folder.write_npz(bake_folder.state_file(folder, 1), {"a": np.arange(3)})
    bake_folder.write_npz(bake_folder.lights_file(folder, 1), {"powers": np.ones(2)})
    open(bake_folder.frame_file(folder, 1), "wb").close()
    with open(f"{folder}/notes.txt", "w") as handle:
        handle.write("mine")
    assert bake_folder.remove_bake_folder(folder) == 4  # three frame files and the marker
    assert sorted(p.name for p in (tmp_path / "bake_0001").iterdir()) == ["notes.txt"]


def _fingerprint(seed=1, vertices_shift=0.0, thickness=0.06):
    vertices, triangles, _ = shapes.plane((0.5, 0.5))
    source = SurfaceSource(vertices + vertices_shift, triangles, glimmers_per_step=(5, 8))
    grid = GridSpec.from_resolution((-1, -1, 0), (1, 1, 2), 16)
    return bake_fingerprint(Simulation(FireSettings(seed=seed), [source]), grid, np.eye(4), first_frame=1,
                            steps_per_frame=2, density=DensitySettings(thickness=thickness),
                            lights=LightTableSettings())


def test_the_fingerprint_follows_everything_the_bake_starts_from():
    assert _fingerprint() == _fingerprint()
    assert len({_fingerprint(), _fingerprint(seed=2), _fingerprint(vertices_shift=0.01),
                _fingerprint(thickness=0.05)}) == 4


def test_one_bake_runs_at_a_time():
    class Bake:
        def __init__(self, name):
            self.domain_name = name

    first, second = Bake("Fire"), Bake("Torch")
    bake_state.begin(first)
    try:
        assert bake_state.is_baking() and bake_state.is_baking("Fire") and not bake_state.is_baking("Torch")
        with pytest.raises(FireProblem, match="already running \\(domain \"Fire\"\\)"):
            bake_state.begin(second)
        bake_state.end(second)  # not the running one: nothing happens
        assert bake_state.current() is first
    finally:
        bake_state.end(first)
    assert bake_state.current() is None and not bake_state.is_baking()
