"""Helpers shared by the tests, imported one way: ``from tests.support.<module> import ...``.

``settings`` and ``frames`` need only numpy; ``blender_scenes`` needs the bpy module.
"""
