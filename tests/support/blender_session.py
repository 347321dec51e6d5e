"""A separate Blender session for the fault tests: another Blender on the same files, or a later session
after the test's own one quit.

    python tests/support/blender_session.py SCRIPT.py [ARG…]

Registers the extension, runs SCRIPT.py (its ``sys.argv[1:]``: the ARGs) and exits with 0, or 1 and the
error on stderr when the script raised. What the script prints is the test's to read.
"""

import os
import pathlib
import runpy
import sys
import tempfile
import traceback

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_fire_session_user_"))


def main() -> int:
    import bpy  # noqa: F401 - Blender first, then the extension

    import blender_fire_addon

    blender_fire_addon.register()
    script, sys.argv = sys.argv[1], sys.argv[1:]
    try:
        runpy.run_path(script, run_name="__main__")
        return 0
    except BaseException:  # noqa: BLE001 - the test reads it on stderr
        traceback.print_exc()
        return 1
    finally:
        blender_fire_addon.unregister()  # bpy 4.5 hangs at exit with operators registered


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
