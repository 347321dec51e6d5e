"""The fire's user interface: the Physics properties tab, the 3D viewport's sidebar and Add menu, the
settings preset menu, and the domain box drawn in the viewport.

May import ``properties``, ``bake``, ``preview``, ``content``, ``scene`` and ``core``.
"""

import bpy

from . import emitter_subpanels, menus, physics, presets, preview, sidebar, viewport

classes = (
    *presets.classes,
    *physics.classes,
    *emitter_subpanels.classes,
    *preview.classes,
    *sidebar.classes,
    *menus.classes,
)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    menus.register()
    viewport.register()


def unregister():
    viewport.unregister()
    menus.unregister()
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
