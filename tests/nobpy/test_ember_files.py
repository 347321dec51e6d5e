"""A frame's ember file: the CSV point cloud Geometry Nodes reads, in the VDB's space."""

import os

import numpy as np
import pytest

from blender_fire_addon.bake import folder as bake_folder
from blender_fire_addon.bake.ember_points import EMBER_COLUMNS, ember_table, ember_text, read_embers, write_embers
from blender_fire_addon.core.embers import EmberFrame


def _frame(n=5, seed=0):
    rng = np.random.default_rng(seed)
    return EmberFrame(
        rng.normal(size=(n, 3)),
        rng.normal(size=(n, 3)),
        rng.uniform(0, 2, n),
        rng.uniform(400, 1600, n),
        rng.uniform(0.002, 0.005, n),
    )


def test_an_ember_file_holds_every_ember_under_its_header(tmp_path):
    frame = _frame()
    path = str(tmp_path / "embers_0007.csv")
    write_embers(path, frame)
    with open(path) as handle:
        assert handle.readline().strip() == "x,y,z,vx,vy,vz,age,temperature,size"
    columns = read_embers(path)
    assert tuple(columns) == EMBER_COLUMNS
    np.testing.assert_allclose(np.column_stack([columns["x"], columns["y"], columns["z"]]), frame.positions, rtol=1e-6)
    np.testing.assert_allclose(columns["temperature"], frame.temperatures, rtol=1e-5)
    assert os.listdir(tmp_path) == ["embers_0007.csv"]  # written under a temporary name, renamed


def test_an_empty_frame_is_the_header_alone(tmp_path):
    path = str(tmp_path / "embers_0001.csv")
    write_embers(path, EmberFrame.empty())
    with open(path) as handle:
        assert handle.read() == ",".join(EMBER_COLUMNS) + "\n"
    assert all(len(v) == 0 for v in read_embers(path).values())


def test_embers_are_written_in_the_domain_space_the_vdb_uses():
    frame = _frame()
    # A domain turned 90° about z, scaled 2, at (1, 2, 3) m; the scene's unit is 0.5 m (matrix to metres).
    m = np.eye(4)
    m[:3, :3] = 2.0 * np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    m[:3, 3] = (1.0, 2.0, 3.0)
    m[:3] *= 0.5
    table = ember_table(frame, m)
    back = table[:, :3] @ m[:3, :3].T + m[:3, 3]
    np.testing.assert_allclose(back, frame.positions, atol=1e-12)  # the domain's matrix puts them back
    np.testing.assert_allclose(table[:, 3:6] @ m[:3, :3].T, frame.velocities, atol=1e-12)
    np.testing.assert_allclose(table[:, 8], frame.sizes / 1.0)  # 2 × 0.5: one local unit is a metre
    np.testing.assert_allclose(table[:, 6:8], np.column_stack([frame.ages, frame.temperatures]))


def test_the_text_is_the_same_byte_for_byte():
    assert ember_text(_frame(seed=3)) == ember_text(_frame(seed=3))


def test_ember_files_belong_to_the_bake(tmp_path):
    assert bake_folder.is_owned_file("embers_0012.csv") and bake_folder.is_owned_file(".embers_0012.csv.0a1b2c.tmp")
    assert not bake_folder.is_owned_file("embers_notes.csv")
    assert bake_folder.embers_file("/b", 3) == os.path.join("/b", "embers_0003.csv")


def test_a_file_that_is_not_an_ember_file_is_one_clear_error(tmp_path):
    path = tmp_path / "embers_0001.csv"
    path.write_text("a,b\n1,2\n")
    with pytest.raises(bake_folder.DamagedFileError, match="not an ember file"):
        read_embers(str(path))


@pytest.mark.parametrize(
    "row,said",
    [
        ("nan,0,0,0,0,0,0.1,900,0.003", "row 2 has x = nan"),
        ("0,0,inf,0,0,0,0.1,900,0.003", "row 2 has z = inf"),
        ("0,0,0,0,0,0,0.1,900,-5", "row 2 has size = -5.0"),
        ("0,0,0,0,0,0,-1,900,0.003", "row 2 has age = -1.0"),
    ],
)
def test_values_no_bake_writes_make_an_ember_file_damaged(tmp_path, row, said):
    path = tmp_path / "embers_0001.csv"
    lines = ember_text(_frame(3)).splitlines()
    lines.insert(2, row)  # after the header and one good row
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(bake_folder.DamagedFileError, match=rf"is damaged \({said}\)"):
        read_embers(str(path))
