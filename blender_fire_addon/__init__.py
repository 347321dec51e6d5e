"""Glimmer Fire: a Blender extension that puts fire into scenes (Pszczółkowska, "Visual Model of Fire").

``core`` is the engine (numpy only) and imports without Blender; everything that needs ``bpy`` is
imported inside ``register()``, so ``import blender_fire_addon.core`` works in a plain Python.
"""


def register():
    from . import blender_addon

    blender_addon.register()


def unregister():
    from . import blender_addon

    blender_addon.unregister()
