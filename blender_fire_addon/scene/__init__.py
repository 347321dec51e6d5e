"""Blender scene → plain arrays for the engine: finding domains, emitters and flow objects, cache paths, the
checks before a bake, and the one reader (``reader.SceneReader``) that both the bake and the live preview read
the scene with, into one step-input type (``inputs.StepInput``).

May import ``core`` and bpy; never ``properties``, ``bake``, ``preview``, ``content``, the operators or panels.
``inputs``, ``digest`` and ``problems`` need no bpy. ``units`` is the one conversion between scene units and
the engine's metres.
"""
