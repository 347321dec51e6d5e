"""EEVEE renders the fire and its lights (Blender 5.x's EEVEE, 4.2–4.5's EEVEE Next): a baked campfire, small
and with few samples, reads as flame and its lights light the floor.

Headless, EEVEE draws through Mesa's software EGL (Debian: libegl1 libegl-mesa0 libgl1-mesa-dri libgbm1, which
``tools/test.sh`` installs when run as root). Without it the bpy module crashes on its first EEVEE frame, so a
child process renders one tiny frame first: where EEVEE cannot run, the test fails and says why, instead of
taking the whole test run down or skipping.
"""

import time

import bpy

from tests.support.eevee import require_eevee
from tests.support.flame_look import (
    assert_reads_as_flame,
    displayed,
    fire_alone,
    flame_report,
    glow_report,
    render_linear,
)
from tools import fire_render

SIZE = (96, 72)
FRAMES, RESOLUTION = 24, 48  # as the Cycles look test's campfire


def test_eevee_renders_the_fire_and_its_lights(empty_scene, cache_dir, tmp_path):
    require_eevee(tmp_path)
    domain = fire_render.add_preset_fire("CAMPFIRE", FRAMES, cache_dir, RESOLUTION)
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
    scene = empty_scene
    scene.frame_set(FRAMES)
    fire_render.stage(scene, domain, width=SIZE[0], height=SIZE[1])
    fire_render.use_eevee(scene, domain)
    assert scene.render.engine == fire_render.EEVEE_ENGINE

    started = time.perf_counter()
    full = render_linear(scene, tmp_path / "eevee_full.exr")
    seconds = time.perf_counter() - started
    lights = [ob for ob in domain.fire.domain.light_collection.objects if ob.type == "LIGHT"]
    for ob in lights:
        ob.hide_render = True
    unlit = render_linear(scene, tmp_path / "eevee_unlit.exr")
    for ob in lights:
        ob.hide_render = False
    fire_alone(scene)
    alone = render_linear(scene, tmp_path / "eevee_fire.exr")

    fire_pixels = displayed(scene, alone, "AgX")
    flame = flame_report(fire_pixels, fire_pixels.max(axis=2) > 0.1)
    shown, dark = displayed(scene, full, "AgX"), displayed(scene, unlit, "AgX")
    not_fire = fire_pixels.max(axis=2) <= 0.05
    lit = not_fire & (shown.max(axis=2) > 0.3)
    glow = glow_report(shown, lit)
    print(
        f"EEVEE ({bpy.app.version_string}) {SIZE[0]}×{SIZE[1]}: {seconds:.1f} s for the first frame; "
        f"flame {flame}; glow {glow}; floor lit {shown[lit].mean() if lit.any() else 0:.3f}, "
        f"unlit {dark[lit].mean() if lit.any() else 0:.3f}"
    )
    assert fire_pixels.max() > 0.2, "EEVEE rendered no fire at all (black): is its volume shader compiled?"
    assert_reads_as_flame(flame, "the campfire in EEVEE")
    # The floor round the fire glows orange from the fire's lights (not salmon-white), and goes dark without.
    assert glow["count"] >= 20, f"EEVEE: the fire's lights light almost nothing {glow}"
    assert glow["flame_hue"] >= 0.95 and glow["salmon"] <= 0.1, f"EEVEE: floor glow {glow}"
    assert dark[lit].mean() < 0.3 * shown[lit].mean(), "EEVEE: the floor is as bright without the fire's lights"
