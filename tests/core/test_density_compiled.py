"""The compiled density kernel (core/density_compiled.py) against the numpy kernel it stands in for: the same
tiles and counts, the grids within float rounding, bit for bit across threads; numpy when asked or when numba
is missing, and its cache usable when the package's folder is read-only."""

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from blender_fire_addon.core import density, shapes
from blender_fire_addon.core import density_compiled as compiled_kernel
from blender_fire_addon.core.density import DensitySettings, voxelize
from blender_fire_addon.core.grid import GridSpec
from tests.support.faults import read_only
from tests.support.frames import awkward_frame, simulated_sphere_frame
from tests.support.kernels import require_numba, use_kernel

GRIDS = ("density", "flame", "temperature", "velocity")
BOUND = {"density": 1e-6, "flame": 1e-6, "temperature": 4e-6, "velocity": 4e-6}
"""Largest |compiled − numpy| over a grid, as a share of the grid's largest |value|. The kernels do the same
float32 and float64 operations in the same order; only libm's and numpy's exp, log1p and sin round
differently (measured: at most 1.8e-7 on density and flame, 7.6e-7 on temperature, 1.2e-6 on velocity)."""


@pytest.fixture(scope="module")
def frame():
    frame = simulated_sphere_frame(seed=5, steps=30)
    assert len(frame) > 40 and frame.detached.any()  # flares (detached glimmers) among them
    return frame


def both(frame, grid, settings, monkeypatch, **options):
    use_kernel(monkeypatch, "numpy")
    reference = voxelize(frame, grid, settings, **options)
    use_kernel(monkeypatch, "compiled")
    fast = voxelize(frame, grid, settings, **options)
    assert reference.stats["kernel"] == "numpy" and fast.stats["kernel"] == "compiled"
    return reference, fast


def assert_same_up_to_rounding(reference, fast):
    assert np.array_equal(reference.tile_coords, fast.tile_coords)
    for name in ("evaluated_glimmers", "evaluations", "contributions", "box_tiles", "slabs"):
        assert reference.stats[name] == fast.stats[name], name
    worst = {}
    for name in GRIDS:
        a, b = getattr(reference, name), getattr(fast, name)
        scale = float(np.abs(a).max())
        assert scale > 0, name
        worst[name] = float(np.abs(a - b).max()) / scale
    assert all(worst[name] <= BOUND[name] for name in GRIDS), worst


SETTINGS = {
    "prefilter": DensitySettings(thickness=0.05),
    "no prefilter": DensitySettings(thickness=0.05, voxel_filter=0.0),
    "detail and youth loss": DensitySettings(thickness=0.05, detail=0.9, age_along_chain=0.6),
    "detail, wide prefilter": DensitySettings(thickness=0.05, detail=1.5, voxel_filter=2.0, detail_size=0.7),
    "detail, split": DensitySettings(thickness=0.05, detail=0.9, detail_size=2.6),  # 0.13 m: the split all on
    "detail, flame shell": DensitySettings(thickness=0.05, detail=0.9, flame_shell=0.8, flame_shell_gain=1.6),
}


@pytest.mark.parametrize("name", SETTINGS)
@pytest.mark.parametrize("voxel", [0.03, 0.012, 0.006])
def test_the_compiled_kernel_makes_numpy_s_grids(frame, name, voxel, monkeypatch):
    require_numba()
    grid = GridSpec(voxel, (-0.3, -0.3, -0.25), (0.3, 0.3, 0.5))
    reference, fast = both(frame, grid, SETTINGS[name], monkeypatch)
    assert reference.active_voxel_count > 1000
    assert_same_up_to_rounding(reference, fast)


@pytest.mark.parametrize("name", SETTINGS)
def test_the_compiled_kernel_on_awkward_glimmers(name, monkeypatch):
    require_numba()
    frame = awkward_frame()
    for voxel in (0.015, 0.04):
        grid = GridSpec(voxel, (-0.2, -0.2, -0.1), (0.3, 0.15, 0.3))
        reference, fast = both(frame, grid, SETTINGS[name], monkeypatch)
        assert_same_up_to_rounding(reference, fast)


def test_the_compiled_kernel_in_an_oriented_box_and_with_small_chunks(frame, monkeypatch):
    require_numba()
    angle = 0.4
    rotation = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]])
    matrix = np.eye(4)
    matrix[:3, :3] = rotation
    matrix[:3, 3] = (0.02, -0.01, 0.0)
    grid = GridSpec(0.01, (-0.3, -0.3, -0.25), (0.3, 0.3, 0.5), matrix)
    settings = SETTINGS["detail and youth loss"]
    assert_same_up_to_rounding(*both(frame, grid, settings, monkeypatch, chunk_voxels=4096))


def test_threads_and_slabs_give_the_compiled_grids_bit_for_bit(frame, monkeypatch):
    require_numba()
    use_kernel(monkeypatch, "compiled")
    grid = GridSpec(0.008, (-0.3, -0.3, -0.25), (0.3, 0.3, 0.5))
    settings = SETTINGS["detail and youth loss"]
    monkeypatch.setattr(density, "SLAB_TILES", 128)
    one = voxelize(frame, grid, settings, workers=1)
    two = voxelize(frame, grid, settings, workers=2)
    again = voxelize(frame, grid, settings, workers=1)
    assert one.stats["slabs"] >= 4 and two.stats["workers"] == 2 and one.stats["kernel"] == "compiled"
    for name in ("tile_coords", *GRIDS):
        assert np.array_equal(getattr(one, name), getattr(two, name)), name
        assert np.array_equal(getattr(one, name), getattr(again, name)), name


def test_obstacles_keep_the_numpy_kernel(frame, monkeypatch):
    """The obstacles' shadow test runs on numpy's hits: a frame with obstacles is voxelized by numpy."""
    require_numba()
    from blender_fire_addon.core.obstacles import Obstacle, ObstacleSettings

    use_kernel(monkeypatch, "compiled")
    grid = GridSpec(0.02, (-0.3, -0.3, -0.25), (0.3, 0.3, 0.5))
    box = Obstacle(*shapes.box((0.1, 0.1, 0.05), (0.0, 0.0, 0.35))[:2], settings=ObstacleSettings())
    volume = voxelize(frame, grid, SETTINGS["prefilter"], obstacles=[box])
    assert volume.stats["kernel"] == "numpy" and volume.stats["shadow_voxels"] > 0


def test_numpy_when_asked(frame, monkeypatch):
    use_kernel(monkeypatch, "numpy")
    assert compiled_kernel.slab_kernel() is None and compiled_kernel.kernel_name() == "numpy"
    grid = GridSpec(0.03, (-0.3, -0.3, -0.25), (0.3, 0.3, 0.5))
    assert voxelize(frame, grid, SETTINGS["prefilter"]).stats["kernel"] == "numpy"
    monkeypatch.setenv(compiled_kernel.KERNEL_VARIABLE, "fortran")
    with pytest.raises(ValueError, match="GLIMMER_FIRE_KERNEL"):
        compiled_kernel.slab_kernel()


def _run(code, env=None, cwd=None):
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    result = subprocess.run(
        [sys.executable, "-c", code],
        cwd=cwd or root,
        env={**os.environ, **(env or {})},
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    return result


VOXELIZE_ONE = (
    "import sys, numpy as np\n"
    "from blender_fire_addon.core import density_compiled as k\n"
    "from blender_fire_addon.core.density import voxelize\n"
    "from blender_fire_addon.core.grid import GridSpec\n"
    "from tests.support.frames import make_frame, vertical_chain\n"
    "v = voxelize(make_frame([vertical_chain()]), GridSpec(0.02, (-0.2, -0.2, -0.1), (0.2, 0.2, 0.5)))\n"
    "print(v.stats['kernel'], v.active_voxel_count, 'numba' in sys.modules, k.loaded_from_cache())\n"
)


def test_without_numba_the_bake_voxelizes_with_numpy_and_says_so_once():
    blocked = "import sys; sys.modules['numba'] = None\n" + VOXELIZE_ONE + VOXELIZE_ONE  # two frames: one message
    result = _run(blocked, env={compiled_kernel.KERNEL_VARIABLE: ""})
    kernel, voxels = result.stdout.split()[:2]
    assert kernel == "numpy" and int(voxels) > 100
    assert result.stderr.count("compiled density kernel is not available") == 1, result.stderr
    forced = subprocess.run(
        [sys.executable, "-c", blocked],
        cwd=os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
        env={**os.environ, compiled_kernel.KERNEL_VARIABLE: "compiled"},
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert forced.returncode != 0 and "GLIMMER_FIRE_KERNEL=compiled" in forced.stderr


def test_importing_the_engine_does_not_import_numba():
    result = _run("import sys, blender_fire_addon.core, blender_fire_addon.core.density; print('numba' in sys.modules)")
    assert result.stdout.strip() == "False"


def test_a_read_only_package_still_caches_the_compiled_kernel(tmp_path):
    """An extension installed read-only, with no writable user cache either: the kernel compiles once into
    CACHE_FALLBACK (under the temporary folder) and the next process loads it from there."""
    require_numba()
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    package = tmp_path / "installed"
    shutil.copytree(os.path.join(root, "blender_fire_addon"), package / "blender_fire_addon",
                    ignore=shutil.ignore_patterns("__pycache__"))  # fmt: skip
    shutil.copytree(os.path.join(root, "tests"), package / "tests", ignore=shutil.ignore_patterns("__pycache__"))
    user_cache = tmp_path / "user_cache"
    user_cache.mkdir()
    temporary = tmp_path / "tmp"
    temporary.mkdir()
    env = {
        "XDG_CACHE_HOME": str(user_cache),
        "TMPDIR": str(temporary),
        compiled_kernel.KERNEL_VARIABLE: "compiled",
    }
    code = VOXELIZE_ONE + "print(k.cache_folder())\n"
    clean = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    with read_only(package), read_only(user_cache):
        runs = []
        for _ in range(2):
            result = subprocess.run(
                [sys.executable, "-c", code], cwd=package, env={**clean, **env}, capture_output=True, text=True,
                timeout=300,
            )  # fmt: skip
            assert result.returncode == 0, result.stderr
            runs.append(result.stdout.split())
    assert [r[0] for r in runs] == ["compiled", "compiled"] and runs[0][1] == runs[1][1]
    assert [r[3] for r in runs] == ["False", "True"]  # compiled once, then loaded from the cache
    assert runs[1][4].startswith(str(temporary)), runs[1]
    assert not any(p.name == "__pycache__" for p in (package / "blender_fire_addon" / "core").iterdir())


@pytest.mark.parametrize("voxel", [0.03, 0.01, 0.006])
def test_the_compiled_planner_makes_numpy_s_pairs(frame, voxel, monkeypatch):
    """The (glimmer, brick) pairs and their runs of segments: the same arrays, in the same order."""
    require_numba()
    use_kernel(monkeypatch, "compiled")
    kernels = compiled_kernel.slab_kernel()
    grid = GridSpec(voxel, (-0.3, -0.3, -0.25), (0.3, 0.3, 0.5))
    g = density._prepare(frame, grid, SETTINGS["detail and youth loss"])
    monkeypatch.setattr(density, "SLAB_TILES", 16)  # slabs one tile thick, the fire's edges among them
    slabs = density._slabs(grid)
    assert len(slabs) >= 2
    for slab in slabs:
        reference = density._pairs(g, grid, slab)
        fast = density._pairs_compiled(kernels.plan, g, grid, slab)
        assert (reference is None) == (fast is None)
        if reference is not None:
            for name in ("rows", "tile", "brick", "first", "count", "coords"):
                assert np.array_equal(getattr(reference, name), getattr(fast, name)), name


def test_the_compiled_logs_and_sines_are_within_float32_rounding():
    require_numba()
    compiled_kernel.slab_kernel()
    import numba

    logs = numba.njit(compiled_kernel._logs_python)
    sines = numba.njit(compiled_kernel._sines_python)
    x = np.concatenate([np.linspace(0.005, 1.0, 100_001), 1.0 - np.geomspace(1e-7, 0.5, 1001)])
    values = x.copy()
    logs(values, values.view(np.int64), values.size)
    assert np.max(np.abs(values - np.log(x)) / np.maximum(np.abs(np.log(x)), 1e-300)) < 1e-13
    angles = np.linspace(-400.0, 400.0, 200_001).astype(np.float32)
    out = angles.copy()
    sines(out, out.size)
    assert np.max(np.abs(out - np.sin(angles.astype(np.float64)))) < 1.2e-7  # float32 spacing near 1: 6e-8


def test_the_compiled_planner_makes_numpy_s_pairs_along_long_rows_of_tiles(monkeypatch):
    """A glimmer whose box is more than 64 tiles long along axis 2 (the planner's first scratch for a row of
    tiles, grown for it): the same pairs as numpy's."""
    require_numba()
    use_kernel(monkeypatch, "compiled")
    kernels = compiled_kernel.slab_kernel()
    frame = awkward_frame()
    grid = GridSpec(0.0003, (-0.012, -0.012, -0.15), (0.012, 0.012, 0.35))
    g = density._prepare(frame, grid, SETTINGS["detail and youth loss"])
    rows = ((g.box_origin[:, 2] + g.box_shape[:, 2] - 1) >> 3) - (g.box_origin[:, 2] >> 3) + 1
    assert rows.max() > 64
    made = 0
    for slab in density._slabs(grid):
        reference = density._pairs(g, grid, slab)
        fast = density._pairs_compiled(kernels.plan, g, grid, slab)
        assert (reference is None) == (fast is None)
        if reference is not None:
            made += len(reference.rows)
            for name in ("rows", "tile", "brick", "first", "count", "coords"):
                assert np.array_equal(getattr(reference, name), getattr(fast, name)), name
    assert made > 0
