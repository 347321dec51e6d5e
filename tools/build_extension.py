"""Validates and builds the extension's zip with Blender's own extension tool (blender_ext.py, shipped in the
bpy wheel: the same code as `blender --command extension build`).

    .venv/bin/python -m tools.build_extension [OUTDIR]      # default OUTDIR: out/extension

Run from the repository root. Prints the zip's path. Install it in Blender with Edit > Preferences > Get
Extensions > Install from Disk.
What goes into the zip is set by ``[build] paths_exclude_pattern`` in blender_fire_addon/blender_manifest.toml.
"""

import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
SOURCE = ROOT / "blender_fire_addon"


def blender_ext_tool() -> pathlib.Path:
    """blender_ext.py of the bpy module of this Python (found without importing bpy, which is slow)."""
    import importlib.util

    spec = importlib.util.find_spec("bpy")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("the bpy module is not installed in this Python")
    package = pathlib.Path(next(iter(spec.submodule_search_locations)))
    found = sorted(package.glob("*/scripts/addons_core/bl_pkg/cli/blender_ext.py"))
    if not found:
        raise RuntimeError(f"blender_ext.py not found under {package}")
    return found[-1]


def _run(*args):
    result = subprocess.run(
        [sys.executable, str(blender_ext_tool()), *map(str, args)], capture_output=True, text=True, timeout=300
    )
    if result.returncode != 0:
        raise RuntimeError(f"blender_ext.py {args[0]} failed ({result.returncode}):\n{result.stdout}{result.stderr}")
    return result.stdout


def validate():
    return _run("validate", SOURCE)


def build(out_dir) -> pathlib.Path:
    """Validate, then build ``glimmer_fire-<version>.zip`` into ``out_dir``; returns its path."""
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)  # blender_ext.py wants it to exist
    validate()
    output = _run("build", "--source-dir", SOURCE, "--output-dir", out_dir)
    zips = [line.split('"')[1] for line in output.splitlines() if line.startswith("created:")]
    if not zips:
        raise RuntimeError(f"blender_ext.py build made no zip:\n{output}")
    return pathlib.Path(zips[-1])


if __name__ == "__main__":
    target = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "out" / "extension"
    print(build(target))
    os._exit(0)
