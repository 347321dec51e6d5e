"""The bake: a session on Blender's main thread reads the scene step by step (``scene.reader``) and feeds a worker that
steps the engine and writes one OpenVDB frame, light table and state per frame; the folders and fingerprints of
bakes; showing baked frames on the domain, at the size they burned at (``baked_size``); what the shown bake can
resume from and which grids it lacks (``shown``); the ``fire_bake`` command; whether a bake runs; when older bake
folders are deleted (``retention``); Ctrl+C in a headless bake (``interrupt``).

May import ``scene``, ``content`` and ``core``; never ``properties``, ``preview``, the operators or panels.
The modules of ``BPY_FREE`` need no bpy.
"""

BPY_FREE = (
    "state",
    "job",
    "pipeline",
    "folder",
    "fingerprint",
    "baked_size",
    "cache_options",
    "disk_usage",
    "ember_points",
    "vdb_io",
    "interrupt",
)
"""The modules that import and run without bpy: the bake's worker thread (which must never call into bpy), its
worker processes and a farm node use them (tests/nobpy/test_imports_without_bpy.py imports them with bpy
blocked)."""
