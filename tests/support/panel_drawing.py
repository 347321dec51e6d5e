"""Every panel of the add-on drawn for an object, headless: Blender has no window to draw into, so each panel's
draw() runs against a layout that records what it is asked to show."""

from types import SimpleNamespace

import bpy

from blender_fire_addon import panels
from tests.support.recording_layout import RecordingLayout


def panel_depth(cls) -> int:
    """How many panels ``cls`` is nested in (0: a top-level panel), by its bl_parent_id chain."""
    by_name = {c.__name__: c for c in panels.classes}
    depth = 0
    while getattr(cls, "bl_parent_id", ""):
        cls, depth = by_name[cls.bl_parent_id], depth + 1
    return depth


def draw_each(obj) -> dict:
    """Each Physics panel whose poll accepts ``obj`` drawn alone: {panel class name: what it showed}."""
    context = SimpleNamespace(object=obj, active_object=obj, scene=bpy.context.scene)
    drawn = {}
    for cls in panels.classes:
        if getattr(cls, "bl_space_type", "") != "PROPERTIES" or cls.bl_region_type == "HEADER":
            continue
        if not cls.poll(context):
            continue
        record = {}
        layout = RecordingLayout(record)
        panel = SimpleNamespace(layout=layout, settings_enabled=getattr(cls, "settings_enabled", None))
        if hasattr(cls, "settings_layout"):
            panel.settings_layout = cls.settings_layout.__get__(panel)
        cls.draw(panel, context)
        drawn[cls.__name__] = record
    return drawn


def draw_all(obj):
    """Draw every Physics panel whose poll accepts ``obj`` (and the sidebar); what they showed."""
    context = SimpleNamespace(object=obj, active_object=obj, scene=bpy.context.scene)
    record = {"panels": []}
    for cls in panels.classes:
        if not issubclass(cls, bpy.types.Panel) or cls.bl_region_type == "HEADER":  # menus, the preset menu
            continue
        if getattr(cls, "bl_space_type", "") == "PROPERTIES" and not cls.poll(context):
            continue
        layout = RecordingLayout(record)
        panel = SimpleNamespace(layout=layout, settings_enabled=getattr(cls, "settings_enabled", None))
        if hasattr(cls, "settings_layout"):  # the panel's own method, on the stand-in panel
            panel.settings_layout = cls.settings_layout.__get__(panel)
        cls.draw(panel, context)
        record["panels"].append((cls.__name__, layout.enabled))
    return record
