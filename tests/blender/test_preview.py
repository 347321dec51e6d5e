"""The live preview: the glimmer chains in the viewport while scrubbing, before any bake."""

import bpy
import numpy as np
import pytest

from blender_fire_addon.bake import folder as bake_folder
from blender_fire_addon.bake import state as bake_state
from blender_fire_addon.preview import display as preview_display
from blender_fire_addon.preview import live
from blender_fire_addon.scene import paths
from tests.support.blender_scenes import add_plane, bake, quick_fire, select_only

FRAMES = (1, 80)


@pytest.fixture
def campfire(empty_scene, cache_dir):
    """A 0.6 m burning plane (a few hundred glimmers), its domain previewing from frame 1."""
    plane = add_plane(size=0.6)
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=16, frames=FRAMES, seed=4)
    empty_scene.frame_set(1)
    domain.fire.domain.preview.enabled = True
    return domain, plane


def _chains(domain):
    obj = domain.fire.domain.preview.object
    return preview_display.curve_sizes(obj), preview_display.curve_points(obj)


def _simulation(domain):
    return live.preview_of(domain).simulation


def _same(a, b):
    return np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def _handler_counts():
    names = {"_on_frame_change", "_on_depsgraph_update", "_on_undo"}
    lists = {
        "frame_change_post": bpy.app.handlers.frame_change_post,
        "depsgraph_update_post": bpy.app.handlers.depsgraph_update_post,
        "undo_post": bpy.app.handlers.undo_post,
        "redo_post": bpy.app.handlers.redo_post,
    }
    return {key: sum(getattr(h, "__name__", "") in names for h in handlers) for key, handlers in lists.items()}


# --------------------------------------------------------------------------------------------- scrubbing
def test_scrubbing_changes_the_preview_geometry(campfire):
    domain, plane = campfire
    scene = bpy.context.scene
    shown = []
    for frame in range(1, 9):
        scene.frame_set(frame)
        sizes, points = _chains(domain)
        assert len(sizes) == len(_simulation(domain).sim.glimmers) > 0  # one curve per glimmer
        assert sizes.sum() == len(points)
        shown.append((sizes, points))
    for before, after in zip(shown, shown[1:]):
        assert not _same(before, after)
    assert len(shown[-1][0]) > len(shown[0][0])  # the fire grows from nothing
    # The chains rise from the plane: the attached glimmers' bases on it (flares leave it), tips above.
    sizes, points = shown[-1]
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    attached = ~_simulation(domain).sim.glimmers.detached  # the curves are the glimmers, in order
    assert attached.sum() > 10 and np.all(np.abs(points[starts[attached], 2]) < 1e-3)
    assert points[:, 2].max() > 0.2


def test_the_preview_object_stays_out_of_renders_and_selection(campfire):
    domain, _ = campfire
    obj = domain.fire.domain.preview.object
    assert obj.type == "CURVES" and obj.hide_render and obj.hide_select
    assert obj.fire.role == "NONE" and obj.name in bpy.context.scene.objects


def test_frames_outside_the_fire_range_show_nothing(campfire):
    domain, _ = campfire
    scene = bpy.context.scene
    scene.frame_set(5)
    assert len(_chains(domain)[0]) > 0
    scene.frame_set(FRAMES[1] + 1)
    assert len(_chains(domain)[0]) == 0
    scene.frame_set(0)
    assert len(_chains(domain)[0]) == 0


def test_jumping_back_resimulates_from_the_nearest_cached_state(campfire):
    domain, _ = campfire
    scene = bpy.context.scene
    for frame in range(1, 31):
        scene.frame_set(frame)
    simulation = _simulation(domain)
    at_12 = None
    steps = simulation.steps_taken
    scene.frame_set(12)
    assert simulation.steps_taken == steps  # cached: restored, not simulated
    at_12 = _chains(domain)
    simulation.cache._remove(12)  # as if evicted: the nearest earlier state is frame 11
    scene.frame_set(20)
    scene.frame_set(12)
    assert simulation.steps_taken == steps + domain.fire.domain.steps_per_frame
    assert _same(_chains(domain), at_12)  # the same state and inputs give the same chains


def test_preview_and_bake_start_out_alike(campfire):
    domain, _ = campfire
    scene = bpy.context.scene
    preview = {}
    for frame in (1, 2):
        scene.frame_set(frame)
        preview[frame] = _chains(domain)
    domain.fire.domain.frame_end = 2
    domain.fire.domain.state_files = "EVERY_FRAME"
    assert bake(domain) == {"FINISHED"}
    folder = paths.absolute_path(domain.fire.domain.bake_directory)
    for frame in (1, 2):
        state = bake_folder.read_npz(bake_folder.state_file(folder, frame))
        change, longest = state["glimmers/change_count"], state["glimmers/max_length"]
        lengths = np.minimum(change + 1, 2 * longest - 1 - change)
        sizes, points = preview[frame]
        assert len(sizes) == len(lengths) > 0, frame  # same glimmers, same seed
        assert np.array_equal(sizes, lengths)
        assert np.allclose(points, preview_display.chain_points(state["glimmers/chain"], lengths), atol=1e-5)


# --------------------------------------------------------------------------------------------- changes
def test_a_settings_change_is_seen_at_once(campfire):
    domain, _ = campfire
    scene = bpy.context.scene
    scene.frame_set(10)
    before = _chains(domain)
    field = domain.fire.domain.field
    field.wind = (3.0, 0.0, 0.0)
    domain.update_tag()  # what editing it in the interface does; Python assignments alone do not signal
    bpy.context.view_layer.update()
    assert scene.frame_current == 10
    windy = _chains(domain)
    assert not _same(before, windy)
    assert windy[1][:, 0].mean() > before[1][:, 0].mean() + 0.05  # blown towards +X
    assert _simulation(domain).cache.frames == [10]  # the states made without the wind are gone

    field.wind = (0.0, 0.0, 0.0)
    live.refresh(scene)  # the way for scripts
    assert _same(_chains(domain), before)  # a still scene: the same fire, whichever way it was reached


def test_moving_the_emitter_moves_the_preview(campfire):
    domain, plane = campfire
    scene = bpy.context.scene
    scene.frame_set(10)
    before = _chains(domain)[1]
    plane.location.x += 1.0  # a transform edit updates the depsgraph by itself
    bpy.context.view_layer.update()
    after = _chains(domain)[1]
    assert after[:, 0].mean() == pytest.approx(before[:, 0].mean() + 1.0, abs=0.15)


def test_an_animated_emitter_is_read_at_the_frame_shown(campfire):
    domain, plane = campfire
    scene = bpy.context.scene
    plane.location = (0.0, 0.0, 0.0)
    plane.keyframe_insert("location", frame=1)
    plane.location = (1.2, 0.0, 0.0)
    plane.keyframe_insert("location", frame=21)
    for frame in range(1, 22):
        scene.frame_set(frame)
    sizes, points = _chains(domain)
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    attached = _simulation(domain).sim.glimmers.detached == False  # noqa: E712 - numpy mask
    # Rows of the engine's arrays and the curves are in the same order: attached bases sit on the plane.
    bases = points[starts][attached]
    assert np.all(np.abs(bases[:, 0] - 1.2) <= 0.3 + 1e-6)


def test_a_problem_empties_the_preview_and_says_why(campfire):
    domain, _ = campfire
    scene = bpy.context.scene
    scene.frame_set(6)
    glimmers = domain.fire.domain.glimmers
    glimmers.length_min, glimmers.length_max = 9, 3
    live.refresh(scene)
    text, is_problem = live.status(domain)
    assert is_problem and "Chain Length Min" in text
    assert len(_chains(domain)[0]) == 0
    glimmers.length_min = 2
    live.refresh(scene)
    assert live.status(domain)[1] is False and len(_chains(domain)[0]) > 0


def test_flow_lines_show_the_primitives_influence(campfire):
    domain, _ = campfire
    scene = bpy.context.scene
    select_only(domain)
    scene.cursor.location = (0.0, 0.0, 0.5)
    bpy.ops.fire.add_flow_primitive(kind="VORTEX")
    vortex = bpy.context.active_object
    vortex.fire.flow.power = 0.0
    domain.fire.domain.preview.show_flow = True
    scene.frame_set(8)
    flow = domain.fire.domain.preview.flow_object
    assert flow is not None and flow.hide_render
    sizes = preview_display.curve_sizes(flow)
    assert len(sizes) == 16 and np.all(sizes == live.FLOW_LINE_POINTS)
    calm = preview_display.curve_points(flow)
    vortex.fire.flow.power = 4.0
    live.refresh(scene)
    swirled = preview_display.curve_points(flow)

    # Seen along the vortex's axis (Z), the lines turn about it: the mean of start × (end − start).
    def turn(lines):
        lines = lines.reshape(16, -1, 3)[:, :, :2] - vortex.location.xy[:]
        start, travel = lines[:, 0], lines[:, -1] - lines[:, 0]
        return (start[:, 0] * travel[:, 1] - start[:, 1] * travel[:, 0]).mean()

    assert abs(turn(swirled)) > abs(turn(calm)) + 0.01
    name = flow.name
    domain.fire.domain.preview.show_flow = False
    assert domain.fire.domain.preview.flow_object is None and name not in bpy.data.objects


# --------------------------------------------------------------------------------------------- lifecycle
def test_toggling_leaves_no_handler_and_no_orphan_data(empty_scene, cache_dir):
    first = quick_fire(add_plane(size=0.6), cache_dir=cache_dir, frames=FRAMES)
    second = quick_fire(add_plane(size=0.6, location=(3.0, 0.0, 0.0)), cache_dir=cache_dir, frames=FRAMES)
    counts = (len(bpy.data.objects), len(bpy.data.hair_curves), len(bpy.data.materials))
    assert _handler_counts() == dict.fromkeys(_handler_counts(), 0)
    for _ in range(2):
        for domain in (first, second):
            domain.fire.domain.preview.show_flow = True
            domain.fire.domain.preview.enabled = True
        empty_scene.frame_set(3)
        assert _handler_counts() == dict.fromkeys(_handler_counts(), 1)
        assert len(bpy.data.objects) == counts[0] + 4
        first.fire.domain.preview.enabled = False
        assert _handler_counts() == dict.fromkeys(_handler_counts(), 1)  # the second still previews
        second.fire.domain.preview.enabled = False
        assert _handler_counts() == dict.fromkeys(_handler_counts(), 0)
        assert (len(bpy.data.objects), len(bpy.data.hair_curves), len(bpy.data.materials)) == counts
        assert live.preview_of(first) is None and live.preview_of(second) is None


def test_the_preview_does_not_run_while_baking(campfire, monkeypatch):
    domain, _ = campfire
    scene = bpy.context.scene
    scene.frame_set(3)
    before = _chains(domain)
    steps = _simulation(domain).steps_taken
    calls = {"declined": 0, "while_baking": 0}
    busy, refresh_domain = live._busy, live.refresh_domain

    def counting_busy():
        declined = busy()
        calls["declined"] += declined
        return declined

    def recording_refresh(*args):
        calls["while_baking"] += bake_state.is_baking()
        return refresh_domain(*args)

    monkeypatch.setattr(live, "_busy", counting_busy)
    monkeypatch.setattr(live, "refresh_domain", recording_refresh)
    domain.fire.domain.frame_end = 6
    assert bake(domain) == {"FINISHED"}
    assert calls["declined"] >= 12  # the bake's frame changes reached the handler, which kept out
    assert calls["while_baking"] == 0
    assert _simulation(domain).steps_taken == steps and _same(_chains(domain), before)
    scene.frame_set(4)  # and afterwards it previews again
    assert not _same(_chains(domain), before)


def test_the_preview_survives_saving_and_reloading(campfire, tmp_path):
    domain, _ = campfire
    scene = bpy.context.scene
    scene.frame_set(5)
    shown = _chains(domain)
    path = str(tmp_path / "preview.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    name = domain.name
    bpy.ops.wm.open_mainfile(filepath=path)
    assert _handler_counts() == dict.fromkeys(_handler_counts(), 1)  # persistent, and not added twice
    domain = bpy.data.objects[name]
    assert domain.fire.domain.preview.enabled
    assert _same(_chains(domain), shown)  # reloaded and simulated anew: a still scene, the same fire
    bpy.context.scene.frame_set(6)
    assert not _same(_chains(domain), shown)
    bpy.ops.wm.read_factory_settings(use_empty=True)  # a file without previews: no handlers
    assert _handler_counts() == dict.fromkeys(_handler_counts(), 0)


def test_an_undo_brings_the_preview_back_in_line(campfire):
    domain, _ = campfire
    name = domain.name
    scene = bpy.context.scene
    scene.frame_set(5)
    scene.frame_set(6)
    still_6 = _chains(domain)
    scene.frame_set(5)
    still = _chains(domain)
    bpy.ops.ed.undo_push(message="still")
    domain.fire.domain.field.wind = (3.0, 0.0, 0.0)
    live.refresh(scene)
    assert not _same(_chains(domain), still)
    bpy.ops.ed.undo_push(message="windy")
    assert bpy.ops.ed.undo() == {"FINISHED"}
    domain = bpy.data.objects[name]  # an undo may replace the objects (and the scene)
    assert tuple(domain.fire.domain.field.wind) == (0.0, 0.0, 0.0)
    assert _same(_chains(domain), still)
    bpy.context.scene.frame_set(6)  # played on from the undone scene, not from the windy state simulated
    assert _same(_chains(domain), still_6)


def test_an_undo_that_brings_back_older_curves_is_shown_over(campfire):
    domain, _ = campfire
    name = domain.name
    scene = bpy.context.scene
    scene.frame_set(50)  # a far jump: a settled fire, random details of its own
    jumped = _chains(domain)
    bpy.ops.ed.undo_push(message="jumped")
    for frame in range(1, 51):  # played from the start: frame 50 as the bake would make it
        scene.frame_set(frame)
    played = _chains(domain)
    assert not _same(played, jumped)
    bpy.ops.ed.undo_push(message="played")
    assert bpy.ops.ed.undo() == {"FINISHED"}  # the curves of the jump come back; the frame and scene are equal
    domain = bpy.data.objects[name]
    assert bpy.context.scene.frame_current == 50
    assert _same(_chains(domain), played)  # shown over from what the simulation holds


def test_registration_removes_the_handlers(addon, campfire):
    assert _handler_counts() == dict.fromkeys(_handler_counts(), 1)
    addon.unregister()
    try:
        assert _handler_counts() == dict.fromkeys(_handler_counts(), 0)
    finally:
        addon.register()
    assert _handler_counts() == dict.fromkeys(_handler_counts(), 1)  # the open file still previews


def test_the_preview_shows_smoke_puffs_while_the_fire_smokes(empty_scene, cache_dir):
    domain = quick_fire(add_plane(size=0.6), cache_dir=cache_dir, frames=FRAMES)
    settings = domain.fire.domain
    settings.smoke.amount = 1.0
    settings.preview.enabled = True
    for frame in range(1, 31):  # puffs rise from the flame tips once glimmers start to shrink
        empty_scene.frame_set(frame)
    smoke = settings.preview.smoke_object
    assert smoke is not None and smoke.hide_render  # a viewport aid, never rendered
    sizes = preview_display.curve_sizes(smoke)
    points = preview_display.curve_points(smoke)
    assert len(sizes) > 20 and set(sizes) == {2}
    assert np.median(points[:, 2]) > 0.3  # above the flames' base
    settings.smoke.amount = 0.0
    live.refresh(empty_scene)
    assert settings.preview.smoke_object is None  # gone when the fire stops smoking
    settings.preview.enabled = False
