"""A stand-in for bpy.types.UILayout: headless Blender has no window to draw into, so a panel's or menu's
draw() runs against this, which checks every property and operator it is asked to show exists and records
what was drawn."""

from types import SimpleNamespace

import bpy


class RecordingLayout:
    """Stands in for bpy.types.UILayout: checks every drawn property exists, records what was drawn."""

    def __init__(self, record):
        self.record = record
        self.enabled = True
        self.active = True
        self.alert = False
        self.use_property_split = False

    def _sub(self, *args, **kwargs):
        sub = RecordingLayout(self.record)
        sub.enabled = self.enabled
        sub.active = self.active
        self.record.setdefault("layouts", []).append(sub)
        return sub

    column = row = box = _sub

    def prop(self, data, name, **kwargs):
        assert name in data.bl_rna.properties, f"{type(data).__name__} has no property {name!r}"
        self.record.setdefault("props", []).append((name, self.enabled))
        shown = kwargs.get("text")
        if shown is None:  # no text (or None): Blender shows the property's name
            shown = data.bl_rna.properties[name].name
        self.record.setdefault("shown", []).append((shown, name, self.active))

    def prop_enum(self, data, name, value, **kwargs):
        prop = data.bl_rna.properties[name]
        assert value in prop.enum_items, f"{name} has no item {value!r}"
        self.record.setdefault("props", []).append((name, self.enabled))
        self.record.setdefault("enum_buttons", []).append((name, value))

    def prop_search(self, data, name, search_data, search_name, **kwargs):
        assert name in data.bl_rna.properties and search_name in search_data.bl_rna.properties
        self.record.setdefault("props", []).append((name, self.enabled))

    def template_ID(self, data, name, **kwargs):
        self.prop(data, name)

    def template_color_ramp(self, node, name, **kwargs):
        assert name in node.bl_rna.properties
        self.record.setdefault("ramps", []).append(node.name)

    def operator(self, idname, **kwargs):
        category, name = idname.split(".")
        getattr(getattr(bpy.ops, category), name).get_rna_type()  # raises KeyError if it does not exist
        self.record.setdefault("operators", []).append(idname)
        properties = SimpleNamespace()
        self.record.setdefault("operator_calls", []).append((idname, kwargs, properties))
        return properties

    def menu(self, idname, **kwargs):
        assert hasattr(bpy.types, idname), idname
        self.record.setdefault("menus", []).append(idname)

    def separator(self, **kwargs):
        pass

    def operator_menu_enum(self, idname, property, **kwargs):
        category, name = idname.split(".")
        assert property in getattr(getattr(bpy.ops, category), name).get_rna_type().properties
        self.record.setdefault("operators", []).append(idname)

    def label(self, **kwargs):
        self.record.setdefault("labels", []).append(kwargs.get("text", ""))
        self.record.setdefault("label_calls", []).append(kwargs)

    def progress(self, **kwargs):
        self.record.setdefault("progress", []).append(kwargs["factor"])
