"""A stand-in for the ``blender`` command, made of the bpy module, for farm job tests: it takes the
arguments a farm gives Blender and does what Blender would.

    python blender_command.py -b -y -c fire_bake FILE.blend --domain Fire --frames 1-4 --output DIR
    python blender_command.py -b -y FILE.blend -o OUTPUT -s 1 -e 4 -a      # render frames 1-4

``-c fire_bake`` runs the extension's command handler (``bake.cli.main``) with the rest of the arguments, as
``blender -c fire_bake`` does once the extension is enabled; otherwise it opens the file and renders the
frames (Cycles, as the file says). The exit code is the command's.
"""

import os
import pathlib
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_fire_command_user_"))


def main(argv) -> int:
    import bpy

    import blender_fire_addon

    args = [a for a in argv if a not in ("-b", "--background", "-y", "--enable-autoexec")]
    blender_fire_addon.register()
    try:
        if args[:1] == ["-c"]:
            if args[1:2] != ["fire_bake"]:
                print(f"unknown command {args[1:2]}", file=sys.stderr)
                return 2
            from blender_fire_addon.bake import cli

            return cli.main(args[2:])
        blend, options = args[0], args[1:]
        values = dict(zip(options[0::2], options[1::2]))
        bpy.ops.wm.open_mainfile(filepath=blend, load_ui=False)
        scene = bpy.context.scene
        scene.render.filepath = values["-o"]
        scene.frame_start, scene.frame_end = int(values["-s"]), int(values["-e"])
        bpy.ops.render.render(animation=True)
        return 0
    finally:
        blender_fire_addon.unregister()


if __name__ == "__main__":
    code = main(sys.argv[1:])
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)  # skip interpreter teardown (openvdb/nanobind leak warnings)
