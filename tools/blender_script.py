"""What the Blender scripts of tools/ share: the add-on registered while they work, and a quick exit."""

import contextlib
import os
import sys


@contextlib.contextmanager
def add_on_registered():
    """The add-on registered in this process's bpy for the ``with`` block, unregistered after it, whatever
    happens. Imported here, not at the top: a script sets BLENDER_USER_RESOURCES before bpy starts."""
    import blender_fire_addon

    blender_fire_addon.register()
    try:
        yield
    finally:
        blender_fire_addon.unregister()


def exit_skipping_teardown(status: int = 0):
    """End the process with ``status`` once its output is flushed, skipping bpy's slow teardown."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status)
