"""The fire's panels: the Physics properties tab and the 3D viewport's sidebar."""

import bpy

from . import physics, preview, sidebar

classes = (*physics.classes, *preview.classes, *sidebar.classes)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)


def unregister():
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
