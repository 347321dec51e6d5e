"""The domain's artist controls reach the engine on top of the paper's parameters (which still act when
changed under Advanced), are animatable, are set by the settings presets, and change a bake as their names
say: a taller Flame Height bakes taller flames, a higher Flame Density more flame."""

import bpy
import numpy as np
import pytest

from blender_fire_addon.content import settings_presets
from blender_fire_addon.scene.reader import SceneReader
from tests.support.blender_scenes import add_sphere, frame_path, quick_fire, world_density

CONTROLS = ("flame_height", "wildness", "flame_density", "temperature", "flicker_speed")


@pytest.fixture
def domain(empty_scene, cache_dir):
    return quick_fire(add_sphere(radius=0.3), cache_dir=cache_dir, resolution=24, frames=(1, 18), seed=3)


def _step(domain):
    return SceneReader(bpy.context.scene, bpy.context.view_layer, domain).read_step()


def test_the_controls_multiply_the_papers_parameters_as_they_are_under_advanced(domain):
    settings = domain.fire.domain
    settings.glimmers.chain_step = 0.1  # changed under Advanced
    before = _step(domain)
    assert before.settings.glimmers.chain_step == pytest.approx(0.1)
    a = settings.artist
    a.flame_height, a.wildness, a.flame_density, a.flicker_speed = 1.5, 2.0, 3.0, 2.0
    after = _step(domain)
    g0, g1 = before.settings.glimmers, after.settings.glimmers
    assert g1.chain_step == pytest.approx(0.15)
    assert after.settings.field.noise_amplitude == pytest.approx(2 * before.settings.field.noise_amplitude)
    assert g1.length_interval == pytest.approx(tuple(x / 2 for x in g0.length_interval))
    assert after.emissions == pytest.approx([3 * 2 * e for e in before.emissions])  # Flicker Speed keeps as many alive
    a.temperature = 1.5
    reader = SceneReader(bpy.context.scene, bpy.context.view_layer, domain)
    t_old, t_young = settings.density.temperature_old, settings.density.temperature_young
    assert reader.density_settings().temperature_range == pytest.approx((1.5 * t_old, 1.5 * t_young))


def test_the_controls_are_animatable_and_read_at_each_frame(domain):
    a = domain.fire.domain.artist
    for name in CONTROLS:
        assert a.bl_rna.properties[name].is_animatable, name
    a.flame_height = 1.0
    a.keyframe_insert("flame_height", frame=1)
    a.flame_height = 2.0
    a.keyframe_insert("flame_height", frame=10)
    scene = bpy.context.scene
    steps = []
    for frame in (1, 10):
        scene.frame_set(frame)
        steps.append(_step(domain).settings.glimmers.chain_step)
    assert steps[1] == pytest.approx(2 * steps[0])


def test_loading_a_settings_preset_sets_the_artist_controls(domain):
    domain.fire.domain.artist.wildness = 3.0
    settings_presets.load_preset(bpy.context, domain, settings_presets.shipped_preset_path("Campfire"))
    assert domain.fire.domain.artist.wildness == 1.0


def _flame(domain, openvdb, frames=(12, 15, 18)):
    """(the flames' 95th-percentile height above the domain's bottom, the flame summed) over some frames."""
    heights, totals = [], []
    bottom = domain.matrix_world.translation.z - domain.scale.z
    for frame in frames:
        points, flame = world_density(openvdb, frame_path(domain, frame), domain, "flame")
        lit = flame > 0.1
        heights.append(np.percentile(points[lit, 2], 95) - bottom)
        totals.append(flame.sum())
    return float(np.mean(heights)), float(np.mean(totals))


def test_a_taller_flame_height_and_a_denser_fire_bake_as_they_say(domain, openvdb):
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
    height, total = _flame(domain, openvdb)
    domain.fire.domain.artist.flame_height = 1.6
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
    taller, _ = _flame(domain, openvdb)
    domain.fire.domain.artist.flame_height = 1.0
    domain.fire.domain.artist.flame_density = 2.5
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
    _, denser = _flame(domain, openvdb)
    print(f"flame height {height:.3f} → {taller:.3f} m; flame summed {total:.0f} → {denser:.0f}")
    assert taller > 1.2 * height
    assert denser > 1.3 * total


FRAMES_MEASURED = tuple(range(12, 19))


def _frames(domain, openvdb, name="flame"):
    return [world_density(openvdb, frame_path(domain, f), domain, name) for f in FRAMES_MEASURED]


def _sideways_spread(frames) -> float:
    """The flame-weighted RMS horizontal distance from the fire's axis (its mean centre over the frames)."""
    points = np.concatenate([p for p, _ in frames])
    weights = np.concatenate([v for _, v in frames])
    centre = np.average(points[:, :2], axis=0, weights=weights)
    return float(np.sqrt(np.average(((points[:, :2] - centre) ** 2).sum(axis=1), weights=weights)))


def _mean_glow(frames) -> float:
    values = np.concatenate([v for _, v in frames])
    return float(values[values > 0.02].mean())


def _change_per_frame(frames, voxel: float) -> float:
    """Σ|flame(t+1) − flame(t)| / Σ flame over consecutive frames: how much the fire changes from frame to frame."""
    changed, total = 0.0, 0.0
    grids = [dict(zip(map(tuple, np.round(p / voxel).astype(int)), v, strict=True)) for p, v in frames]
    for before, after in zip(grids, grids[1:], strict=False):
        keys = before.keys() | after.keys()
        changed += sum(abs(after.get(k, 0.0) - before.get(k, 0.0)) for k in keys)
        total += sum(before.values())
    return changed / total


def test_wildness_temperature_flicker_speed_and_smoke_bake_as_they_say(domain, openvdb):
    settings = domain.fire.domain
    # The fire the controls' effects were measured on: flames in proportion (Froude). The default fuel's sphere
    # burns on its sides too and rises 2.2 times as fast, so it churns less from frame to frame (Wildness 2.5:
    # 1.17 times the default's change, not 1.2).
    settings.size.heat_release = 0.0
    voxel = 2 * max(domain.scale) / settings.resolution
    baked = {}
    for name, path, value in (
        ("default", None, None),
        ("wild", "wildness", 2.5),
        ("hot", "temperature", 1.5),
        ("quick", "flicker_speed", 2.5),
    ):
        if path is not None:
            setattr(settings.artist, path, value)
        assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
        baked[name] = _frames(domain, openvdb)
        if path is not None:
            setattr(settings.artist, path, 1.0)
    settings.smoke.amount = 1.0
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
    smoke = sum(v.sum() for _, v in _frames(domain, openvdb, "density"))
    spread = {k: _sideways_spread(baked[k]) for k in ("default", "wild")}
    glow = {k: _mean_glow(baked[k]) for k in ("default", "hot")}
    change = {k: _change_per_frame(baked[k], voxel) for k in ("default", "wild", "quick")}
    print(f"sideways spread {spread}, mean glow {glow}, change per frame {change}, smoke {smoke:.1f}")
    # Wilder: the flames reach further sideways and churn more from frame to frame (a 0.6 m sphere's fire, whose
    # width the sphere mostly sets).
    assert spread["wild"] > 1.06 * spread["default"] and change["wild"] > 1.2 * change["default"]
    assert glow["hot"] > 1.15 * glow["default"]
    assert change["quick"] > 1.2 * change["default"]
    assert smoke > 0  # Quick Fire's 0 makes none (its frames hold no smoke grid at all)
