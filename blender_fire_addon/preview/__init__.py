"""The live preview: a domain's glimmer chains, or its fire as a volume, in the viewport while the artist scrubs
or plays, before any bake. ``live`` drives it from Blender's handlers with the scene reader (``scene.reader``);
``simulation`` and ``cache`` step and remember the engine (``BPY_FREE``: no bpy); ``display`` writes the Curves
objects, ``volume`` the preview's Volume object and its temporary files; ``callbacks`` are the property update
functions ``properties`` imports.

May import ``scene``, ``content``, ``core``, ``bake.state`` and ``bake.vdb_io`` (the frame file writer); never
``properties``, the rest of ``bake``, the operators or panels.
"""

BPY_FREE = ("simulation", "cache")
"""The modules that import and run without bpy (tests/nobpy/test_imports_without_bpy.py imports them with bpy
blocked)."""
