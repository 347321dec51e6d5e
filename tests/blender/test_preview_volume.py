"""The live preview's volume (Live Preview › Show: Volume): the fire at the Preview Resolution on a Volume with the
domain's material, rendered as its bake at that resolution renders, and nothing of it left behind."""

import os

import bpy
import numpy as np
import pytest

from blender_fire_addon.bake import folder as bake_folder
from blender_fire_addon.content import material
from blender_fire_addon.preview import display as preview_display
from blender_fire_addon.preview import live
from blender_fire_addon.preview import volume as preview_volume
from blender_fire_addon.scene import paths
from tests.support.eevee import require_eevee
from tests.support.flame_look import displayed, fire_alone, render_linear
from tools import fire_render

FRAMES, RESOLUTION = 12, 32
SIZE = (64, 48)
MAX_MEAN_DIFFERENCE = {"EEVEE": 0.02, "CYCLES": 0.02}
"""Mean difference of the display values (AgX, 0…1 per channel) of the preview's render and the bake's at the same
resolution, over the fire's box on the picture (the pixels either render shows fire in, grown by two). Measured
on 5.2 at frame 12 of the Campfire at 32 voxels: EEVEE 0.006, Cycles 0.008, where the fire's box averages 0.14."""


def _campfire(scene, cache_dir, frames=FRAMES):
    domain = fire_render.add_preset_fire("CAMPFIRE", frames, cache_dir, RESOLUTION)
    settings = domain.fire.domain
    settings.preview.display = "VOLUME"
    settings.preview.resolution = RESOLUTION
    scene.frame_set(1)
    return domain


def _play(scene, last):
    for frame in range(1, last + 1):
        scene.frame_set(frame)


def _marked():
    """Everything in the file the preview made (display.MARKER)."""
    collections = (bpy.data.objects, bpy.data.volumes, bpy.data.hair_curves, bpy.data.materials)
    return [f"{type(i).__name__} {i.name}" for c in collections for i in c if i.get(preview_display.MARKER)]


def _fire_box(*pictures, grow=2):
    lit = np.any([p.max(axis=2) > 0.02 for p in pictures], axis=0)
    rows, cols = np.flatnonzero(lit.any(axis=1)), np.flatnonzero(lit.any(axis=0))
    assert rows.size and cols.size, "neither render shows any fire"
    return (
        slice(max(rows[0] - grow, 0), rows[-1] + grow + 1),
        slice(max(cols[0] - grow, 0), cols[-1] + grow + 1),
    )


def _render(scene, domain, engine, path):
    if engine == "EEVEE":
        fire_render.use_eevee(scene, domain, samples=4, volume_steps=64)
    else:
        scene.render.engine = "CYCLES"
        scene.cycles.samples = 16
    return displayed(scene, render_linear(scene, path), "AgX")


def test_the_volume_preview_renders_as_its_bake_does(empty_scene, cache_dir, tmp_path):
    require_eevee(tmp_path)
    scene = empty_scene
    domain = _campfire(scene, cache_dir)
    settings = domain.fire.domain
    settings.preview.enabled = True
    _play(scene, FRAMES)
    obj = settings.preview.volume_object
    assert obj is not None and obj.data.materials[0] == material.domain_material(domain)
    assert {"flame", "heat", "density"} <= {grid.name for grid in obj.data.grids}
    assert not obj.hide_render and "preview" in live.status(domain)[0]
    fire_render.stage(scene, domain, width=SIZE[0], height=SIZE[1], samples=16)
    fire_alone(scene)
    for light in settings.light_collection.objects:  # the bake keyframes them, the preview does not
        light.hide_render = True
    preview = {
        engine: _render(scene, domain, engine, tmp_path / f"preview_{engine}.exr") for engine in ("EEVEE", "CYCLES")
    }

    settings.preview.enabled = False
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
    scene.frame_set(FRAMES)
    baked = {engine: _render(scene, domain, engine, tmp_path / f"bake_{engine}.exr") for engine in ("EEVEE", "CYCLES")}
    for engine in ("EEVEE", "CYCLES"):
        box = _fire_box(preview[engine], baked[engine])
        difference = np.abs(preview[engine][box] - baked[engine][box]).mean()
        brightness = baked[engine][box].mean()
        print(
            f"{engine} ({bpy.app.version_string}): mean difference {difference:.4f} over the fire's box, "
            f"mean value there {brightness:.4f}; preview {preview[engine][box].mean():.4f}"
        )
        assert baked[engine].max() > 0.2, f"{engine}: the bake rendered no fire"
        assert difference < MAX_MEAN_DIFFERENCE[engine], engine


def _files_in(folder):
    """The folder's files but the bake's leases (bake/ownership.py: this Blender's lease on the bake it made
    lasts until its file is closed, so reopening the file drops it)."""
    if not folder or not os.path.isdir(folder):
        return []
    return sorted(name for name in os.listdir(folder) if not bake_folder.LEASE_PATTERN.match(name))


def test_look_edits_show_without_simulating_again(empty_scene, cache_dir):
    scene = empty_scene
    domain = _campfire(scene, cache_dir)
    settings = domain.fire.domain
    settings.preview.enabled = True
    _play(scene, 6)
    preview = live.preview_of(domain)
    steps, path = preview.simulation.steps_taken, settings.preview.volume_object.data.filepath
    # The material's own settings: the Volume shares the material, nothing is written again.
    ramp = material.look_nodes(material.domain_material(domain))[material.COLOUR_NODE]
    ramp.color_ramp.elements[-1].color = (1.0, 0.2, 0.1, 1.0)
    domain.update_tag()
    bpy.context.view_layer.update()
    assert settings.preview.volume_object.data.filepath == path
    # The glimmers' thickness: the volume is made again from the same simulation, and the look copied over.
    settings.density.thickness *= 1.5
    live.refresh(scene)
    obj = settings.preview.volume_object
    assert obj.data.filepath != path and os.path.isfile(obj.data.filepath)
    assert obj.fire.domain.density.thickness == pytest.approx(settings.density.thickness)
    # The Preview Resolution: another grid, the same simulation.
    settings.preview.resolution = 24
    assert obj.data.filepath != path
    assert preview.simulation.steps_taken == steps
    # Back to the chains: the Volume and its files go.
    folder = preview_volume.folder()
    settings.preview.display = "CHAINS"
    assert settings.preview.volume_object is None and settings.preview.object is not None
    assert not _files_in(folder) and not any("Volume" in name for name in _marked())
    settings.preview.enabled = False


def test_nothing_is_left_after_turning_it_off_baking_and_saving(empty_scene, cache_dir, tmp_path):
    scene = empty_scene
    domain = _campfire(scene, cache_dir, frames=6)
    settings = domain.fire.domain
    settings.preview.enabled = True
    _play(scene, 4)
    folder = preview_volume.folder()
    assert len(_files_in(folder)) == preview_volume.KEPT_FILES  # the frame shown and the one before
    # Saved while it previews: the file keeps no path into the temporary folder, and opened again the preview
    # shows the frame from a temporary folder of its own.
    blend, name = tmp_path / "previewing.blend", domain.name
    at_save = []

    def record(*_args):  # after the preview's own save_pre handler: what the file gets
        at_save.append(bpy.data.objects[name].fire.domain.preview.volume_object.data.filepath)

    bpy.app.handlers.save_pre.append(record)
    try:
        bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    finally:
        bpy.app.handlers.save_pre.remove(record)
    assert at_save == [""]
    assert settings.preview.volume_object.data.filepath.startswith(folder)  # shown again after the save
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    assert not os.path.isdir(folder)  # the closed file's folder went with it
    domain = bpy.data.objects[name]
    settings = domain.fire.domain
    shown = settings.preview.volume_object.data.filepath
    assert os.path.isfile(shown) and shown.startswith(preview_volume.folder())
    scene = bpy.context.scene

    # A bake while it previews: the preview keeps out of the bake's way, then gives the domain to its bake.
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
    scene.frame_set(3)
    assert settings.has_bake and settings.preview.volume_object is None
    assert "bake" in live.status(domain)[0]
    bake_files = _files_in(paths.absolute_path(settings.bake_directory))
    assert bake_files and all(bake_folder.is_owned_file(name) for name in bake_files), bake_files  # no preview file

    settings.preview.enabled = False
    assert not _marked() and preview_volume._folder is None and not os.path.isdir(folder)
    saved = tmp_path / "after.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(saved))
    bpy.ops.wm.open_mainfile(filepath=str(saved))
    assert not _marked()
    assert not any(ob.type == "VOLUME" and ob.name.endswith("Volume Preview") for ob in bpy.data.objects)
    assert not [v.name for v in bpy.data.volumes if v.filepath and "glimmer_fire_preview_" in v.filepath]
    assert _files_in(paths.absolute_path(bpy.data.objects[name].fire.domain.bake_directory)) == bake_files
