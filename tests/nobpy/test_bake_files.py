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
    assert bake_folder.read_marker(folder) == {
        "tool": "glimmer_fire",
        "domain": "Fire",
        "frames": [1, 48],
        "fingerprint": "abc",
    }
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
    return bake_fingerprint(
        Simulation(FireSettings(seed=seed), [source]),
        grid,
        np.eye(4),
        first_frame=1,
        steps_per_frame=2,
        density=DensitySettings(thickness=thickness),
        lights=LightTableSettings(),
    )


def test_the_fingerprint_follows_everything_the_bake_starts_from():
    assert _fingerprint() == _fingerprint()
    assert (
        len({_fingerprint(), _fingerprint(seed=2), _fingerprint(vertices_shift=0.01), _fingerprint(thickness=0.05)})
        == 4
    )


def test_one_bake_runs_at_a_time():
    class Bake:
        def __init__(self, name):
            self.domain_name = name

    first, second = Bake("Fire"), Bake("Torch")
    bake_state.begin(first)
    try:
        assert bake_state.is_baking() and bake_state.is_baking("Fire") and not bake_state.is_baking("Torch")
        with pytest.raises(FireProblem, match='already running \\(domain "Fire"\\)'):
            bake_state.begin(second)
        bake_state.end(second)  # not the running one: nothing happens
        assert bake_state.current() is first
    finally:
        bake_state.end(first)
    assert bake_state.current() is None and not bake_state.is_baking()


# ------------------------------------------------------------------------------------------ faults (issue 13)
def test_every_write_has_a_temporary_name_of_its_own_and_leaves_none_behind(tmp_path, monkeypatch):
    import os

    seen = []
    real_replace = os.replace

    def watching_replace(source, target):
        seen.append(os.path.basename(source))
        return real_replace(source, target)

    monkeypatch.setattr(os, "replace", watching_replace)
    path = str(tmp_path / "state_0001.npz")
    bake_folder.write_npz(path, {"a": np.arange(3)})
    bake_folder.write_npz(path, {"a": np.arange(4)})
    assert len(set(seen)) == 2 and all(bake_folder.TEMPORARY_PATTERN.match(name) for name in seen)
    assert [p.name for p in tmp_path.iterdir()] == ["state_0001.npz"]
    assert np.array_equal(bake_folder.read_npz(path)["a"], np.arange(4))

    def disk_full(*_args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", disk_full)
    with pytest.raises(OSError):
        bake_folder.write_npz(path, {"a": np.arange(5)})
    assert [p.name for p in tmp_path.iterdir()] == ["state_0001.npz"]  # the old file stays, nothing half
    assert np.array_equal(bake_folder.read_npz(path)["a"], np.arange(4))


@pytest.mark.parametrize("damage", ["missing", "empty", "truncated", "flipped", "not an npz"])
def test_a_damaged_npz_is_one_clear_error(tmp_path, damage):
    path = tmp_path / "lights_0001.npz"
    bake_folder.write_npz(str(path), {"powers": np.linspace(0, 1, 4000)})
    data = bytearray(path.read_bytes())
    if damage == "missing":
        path.unlink()
    elif damage == "empty":
        path.write_bytes(b"")
    elif damage == "truncated":
        path.write_bytes(bytes(data[: len(data) // 2]))
    elif damage == "flipped":
        data[len(data) // 2] ^= 0xFF
        path.write_bytes(bytes(data))
    else:
        path.write_text("hello")
    with pytest.raises(bake_folder.DamagedFileError, match=r"lights_0001\.npz\" is (missing|damaged \(.+\))"):
        bake_folder.read_npz(str(path))


def test_a_state_that_cannot_be_used_leaves_the_simulation_as_it_was(tmp_path):
    sim = Simulation(FireSettings(seed=1), [SurfaceSource(*shapes.plane((0.5, 0.5))[:2], glimmers_per_step=(5, 8))])
    for _ in range(4):
        sim.step()
    path = str(tmp_path / "state_0002.npz")
    bake_folder.write_npz(path, sim.state_dict())
    fresh = Simulation(FireSettings(seed=1), [SurfaceSource(*shapes.plane((0.5, 0.5))[:2], glimmers_per_step=(5, 8))])
    assert bake_folder.saved_state_problem(fresh, path) is None and fresh.step_index == 4
    (tmp_path / "state_0002.npz").write_bytes(b"PK\x03\x04")
    other = Simulation(FireSettings(seed=1), [SurfaceSource(*shapes.plane((0.5, 0.5))[:2], glimmers_per_step=(5, 8))])
    assert "is damaged" in bake_folder.saved_state_problem(other, path) and other.step_index == 0


def test_markers_missing_foreign_or_damaged(tmp_path):
    assert bake_folder.load_marker(str(tmp_path)) is None
    (tmp_path / "bake.json").write_text('{"tool": "another tool"}')
    assert bake_folder.load_marker(str(tmp_path)) is None
    (tmp_path / "bake.json").write_text('{"tool": "glimmer_fire", "dom')
    with pytest.raises(bake_folder.DamagedMarkerError, match="is damaged .*: write the bake into a new folder"):
        bake_folder.load_marker(str(tmp_path))
    with pytest.raises(bake_folder.DamagedMarkerError):  # never "another domain (None)"
        bake_folder.claim_output_folder(str(tmp_path), "Fire", 1, "f1")
    assert bake_folder.read_marker(str(tmp_path)) == {} and bake_folder.marker_domain(str(tmp_path)) is None


def test_a_folder_with_only_stale_temporary_files_can_be_claimed(tmp_path):
    for name in (
        ".fire_0003.vdb.0a1b2c3d.tmp",
        ".bake.json.00ff00ff00ff.tmp",
        ".glimmer_write_test.123abc.tmp",
    ):
        (tmp_path / name).write_bytes(b"x")
    bake_folder.claim_output_folder(str(tmp_path), "Fire", 1, "f1")
    assert bake_folder.read_marker(str(tmp_path))["fingerprint"] == "f1"
    assert bake_folder.remove_bake_folder(str(tmp_path)) == 4 and not tmp_path.exists()


def test_a_renamed_domain_keeps_its_folders_by_identity(tmp_path):
    folder, _ = bake_folder.new_bake_folder(str(tmp_path), "Fire", (1, 4), identity="id1")
    unmarked, _ = bake_folder.new_bake_folder(str(tmp_path), "Torch", (1, 4))  # a bake of a domain with none yet
    assert bake_folder.domain_bake_folders(str(tmp_path), "Torch", "id1") == [folder, unmarked]
    assert bake_folder.domain_bake_folders(str(tmp_path), "Fire", "id2") == []  # a copy given its own identity
    out = str(tmp_path / "farm")
    bake_folder.claim_output_folder(out, "Fire", 1, "f1", identity="id1")
    bake_folder.claim_output_folder(out, "Renamed", 1, "f1", identity="id1")
    with pytest.raises(bake_folder.BakeFolderError, match="another domain"):
        bake_folder.claim_output_folder(out, "Fire", 1, "f1", identity="id9")


def test_a_bake_folder_taken_by_another_blender_meanwhile_is_skipped(tmp_path, monkeypatch):
    import os

    real_mkdir = os.mkdir

    def racing_mkdir(path, *args):
        if path.endswith("bake_0001"):
            real_mkdir(path)  # another Blender made it just now
        return real_mkdir(path, *args)

    monkeypatch.setattr(os, "mkdir", racing_mkdir)
    folder, number = bake_folder.new_bake_folder(str(tmp_path), "Fire", (1, 2))
    assert number == 2 and folder.endswith("bake_0002")


def test_a_folder_that_cannot_be_removed_says_so_after_removing_what_it_could(tmp_path, monkeypatch):
    import os

    folder, _ = bake_folder.new_bake_folder(str(tmp_path), "Fire", (1, 2))
    for frame in (1, 2):
        bake_folder.write_npz(bake_folder.lights_file(folder, frame), {"powers": np.ones(2)})
    real_remove = os.remove

    def stuck(path):
        if path.endswith("lights_0002.npz"):
            raise PermissionError(13, "Permission denied", path)
        return real_remove(path)

    monkeypatch.setattr(os, "remove", stuck)
    with pytest.raises(
        bake_folder.RemovalError,
        match=r"the old bake at \".*bake_0001\" could not be removed: "
        r"Permission denied",
    ):
        bake_folder.remove_bake_folder(folder)
    assert sorted(os.listdir(folder)) == ["lights_0002.npz"]


def test_the_first_ctrl_c_cancels_and_the_previous_handler_comes_back():
    import os
    import signal

    from blender_fire_addon.bake import interrupt

    calls = []
    before = signal.getsignal(signal.SIGINT)
    with interrupt.cancel_on_interrupt(lambda: calls.append("cancel"), "the test"):
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(100):  # the handler runs between bytecodes of the main thread
            if calls:
                break
    assert calls == ["cancel"] and signal.getsignal(signal.SIGINT) is before
