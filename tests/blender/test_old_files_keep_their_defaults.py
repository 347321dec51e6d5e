"""A file saved before a default changed keeps its fire (blender_fire_addon/versioning.py): as it loads, a domain
that never set Heat Release gets the old default, 0 (flames in proportion to the fire's width), back; what it
set stays; a file saved now keeps today's default, 500 kW/m² (issue 27: Heskestad by default)."""

import bpy

from blender_fire_addon import versioning
from tests.support.blender_scenes import quick_fire


def add_cube():
    bpy.ops.mesh.primitive_cube_add()
    return bpy.context.active_object


def _saved(tmp_path, name, *, old, heat_release=None):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    domain = quick_fire(add_cube(), cache_dir=tmp_path / f"{name}_cache", resolution=12, frames=(1, 2))
    domain.name = name
    assert domain.fire.defaults_version == versioning.DEFAULTS_VERSION  # stamped as it got its role
    size = domain.fire.domain.size
    assert not size.is_property_set("heat_release") and size.heat_release == 500.0
    if heat_release is not None:
        size.heat_release = heat_release
    if old:  # as a file from before versions were kept: no stamp
        domain.fire.property_unset("defaults_version")
    blend = tmp_path / f"{name}.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    return blend


def _loaded(blend, name):
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    return bpy.data.objects[name].fire


def test_an_old_domain_gets_its_old_default_back_and_keeps_what_it_set(addon, tmp_path):
    old = _saved(tmp_path, "Old", old=True)
    set_before = _saved(tmp_path, "Set", old=True, heat_release=750.0)
    new = _saved(tmp_path, "New", old=False)

    fire = _loaded(old, "Old")
    assert fire.domain.size.heat_release == 0.0  # its flames as they were baked: Froude's proportions
    assert fire.defaults_version == versioning.DEFAULTS_VERSION

    fire = _loaded(set_before, "Set")
    assert fire.domain.size.heat_release == 750.0

    fire = _loaded(new, "New")
    assert fire.domain.size.heat_release == 500.0
    assert not fire.domain.size.is_property_set("heat_release")

    # Upgraded once: saved again and loaded, the old file's domain stays at 0 and is not upgraded twice.
    fire = _loaded(old, "Old")
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "again.blend"))
    fire = _loaded(tmp_path / "again.blend", "Old")
    assert fire.domain.size.heat_release == 0.0
    assert versioning.upgrade(bpy.data.objects["Old"]) == []


def test_objects_that_are_nothing_to_the_fire_are_left_alone(addon, tmp_path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    cube = add_cube()
    cube.name = "Prop"
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "props.blend"))
    fire = _loaded(tmp_path / "props.blend", "Prop")
    assert not fire.is_property_set("defaults_version")
    assert not fire.domain.size.is_property_set("heat_release")
