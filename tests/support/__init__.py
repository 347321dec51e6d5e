"""Helpers shared by the tests, imported one way: ``from tests.support.<module> import ...``.

``settings`` and ``frames`` need only numpy; ``blender_scenes``, ``panel_drawing`` and ``flame_look`` need the
bpy module. A test module imports helpers from here, never from another test module.
"""
