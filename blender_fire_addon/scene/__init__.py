"""Blender scene → plain arrays for the engine: finding domains, emitters and flow objects, cache paths, the
checks before a bake, and the one reader (``reader.SceneReader``) that both the bake and the live preview read
the scene with, into one step-input type (``inputs.StepInput``).

May import ``core`` and bpy; never ``properties``, ``bake``, ``preview``, ``content``, the operators or panels.
The modules of ``BPY_FREE`` need no bpy. ``units`` is the one conversion between scene units and the engine's
metres.
"""

BPY_FREE = ("inputs", "digest", "problems", "units")
"""The modules that import and run without bpy: the hand-over types between the scene reader and the bake's worker
or the preview's simulation, and what they need (tests/nobpy/test_imports_without_bpy.py imports them with bpy
blocked)."""
