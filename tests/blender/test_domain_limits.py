"""Domains the engine cannot bake are refused with a message naming what to change (issue 28)."""

import pytest

from tests.support.blender_scenes import add_sphere, bake, quick_fire


def test_a_domain_thinner_than_a_voxel_is_refused_by_name(empty_scene, cache_dir):
    domain = quick_fire(add_sphere(radius=0.3), cache_dir=cache_dir, resolution=12, frames=(1, 2))
    domain.scale.z = 1e-4  # far thinner than one of its 12 voxels along its longest side
    with pytest.raises(RuntimeError, match=r'The domain ".*" is thinner than one voxel \(.* m\) along Z: make its box'):
        bake(domain)
    assert not any(cache_dir.iterdir())  # nothing written
