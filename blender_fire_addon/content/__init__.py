"""Things that build scene content: a fire domain with its material and lights, the preset fires and the
shipped settings presets, the light rig and its keyframes, the Embers object, and a bake shown at another size
than its files' (``shown_size``).

May import ``scene`` and ``core``; never ``properties``, ``bake``, ``preview``, the operators or panels.
"""
