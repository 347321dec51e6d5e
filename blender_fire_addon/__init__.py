"""Glimmer Fire: a Blender extension that puts fire into scenes (Pszczółkowska, "Visual Model of Fire").

``core`` is the engine (numpy only) and imports without Blender; everything that needs ``bpy`` is
imported inside ``register()``, so ``import blender_fire_addon.core`` works in a plain Python.
"""


def register():
    from . import addon

    addon.register()


def unregister():
    from . import addon

    addon.unregister()
