"""The compiled kernel's compile lock is taken only when numba's cache is cold (core/density_compiled._cache_cold):
the bake's workers, starting together, then load a warm cache side by side instead of one after the other."""

import os

from blender_fire_addon.core import density_compiled


def _index(folder, function, mtime):
    path = folder / f"density_compiled.{function}-1.py313.nbi"
    path.write_bytes(b"")
    os.utime(path, (mtime, mtime))


def test_the_cache_is_cold_until_both_kernels_have_an_index_newer_than_the_source(tmp_path):
    source = os.stat(density_compiled.__file__).st_mtime
    assert density_compiled._cache_cold(str(tmp_path))  # empty
    _index(tmp_path, "_evaluate_slab", source + 10)
    assert density_compiled._cache_cold(str(tmp_path))  # the planner is not cached
    _index(tmp_path, "_plan_slab", source - 10)
    assert density_compiled._cache_cold(str(tmp_path))  # its index predates the source: numba drops it
    _index(tmp_path, "_plan_slab", source + 10)
    assert not density_compiled._cache_cold(str(tmp_path))
    assert density_compiled._cache_cold(str(tmp_path / "missing"))
