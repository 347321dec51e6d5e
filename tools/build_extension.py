"""Validates and builds the extension's zips with Blender's own extension tool (blender_ext.py, shipped in the
bpy wheel: the same code as `blender --command extension build`).

    .venv/bin/python -m tools.build_extension [OUTDIR]                       # every zip (default OUTDIR: out/extension)
    .venv/bin/python -m tools.build_extension [OUTDIR] --platform linux-x64  # one platform's zip (repeatable)
    .venv/bin/python -m tools.build_extension [OUTDIR] --no-wheels           # only the zip without wheels

Run from the repository root. Prints each zip's path and size. Install one in Blender with Edit > Preferences >
Get Extensions > Install from Disk.

Two kinds of zip:
- ``glimmer_fire-<version>-<platform>.zip``, one per platform in ``WHEEL_PLATFORMS``: the extension with the
  wheels of ``tools/bundled-wheels.txt`` (numba, llvmlite: the compiled density kernel) for that platform, for
  both Pythons the supported Blenders run (``PYTHON_VERSIONS``); Blender installs the wheels of its own Python.
  Built from a staged copy of the add-on whose manifest gets ``wheels`` and ``platforms``, with
  ``blender_ext.py build --split-platforms``. The wheels are downloaded by pip (its cache, then PyPI) into
  ``out/wheel-cache/<platform>/``, never committed.
- ``glimmer_fire-<version>.zip``, without wheels: any platform, the numpy kernel only. It is the zip for the
  platforms PyPI has no wheels of the pins for (see ``WHEEL_PLATFORMS``), and it is built straight from the
  repository's folder, whose manifest lists neither wheels nor platforms, so the folder itself stays an
  extension Blender loads as it is (numba comes from the environment when present, or the numpy path runs).

What goes into a zip is set by ``[build] paths_exclude_pattern`` in blender_fire_addon/blender_manifest.toml.
"""

import argparse
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import tomllib

ROOT = pathlib.Path(__file__).resolve().parents[1]
SOURCE = ROOT / "blender_fire_addon"
PINS = ROOT / "tools" / "bundled-wheels.txt"
WHEEL_CACHE = ROOT / "out" / "wheel-cache"  # gitignored (/out/)

# Blender platform -> the pip platform tag its wheels are fetched for (pip also accepts older manylinux and
# macOS tags under it). These are the platforms PyPI has numba 0.68.1 and llvmlite 0.50.0 wheels for at both
# Pythons. Left out (checked on PyPI, December 2026): macos-x64, whose last numba / llvmlite wheels are 0.62 /
# 0.45; windows-arm64, which has them for Python 3.13 only, so Blender 4.5 and 5.0 there (Python 3.11) would
# refuse the zip; linux-arm64, which Blender does not release. Those platforms install the zip without wheels.
WHEEL_PLATFORMS = {
    "linux-x64": "manylinux_2_28_x86_64",
    "macos-arm64": "macosx_12_0_arm64",
    "windows-x64": "win_amd64",
}
# The Pythons of the Blenders the manifest admits: 4.5 LTS (blender_version_min) and 5.0 run 3.11, 5.1 and later
# (5.2 LTS) 3.13. Blender installs only the wheels whose tag is its own Python's.
PYTHON_VERSIONS = ("3.11", "3.13")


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


def validate(source=SOURCE):
    return _run("validate", source)


def _built_zips(output, out_dir) -> list[pathlib.Path]:
    """The zips a ``blender_ext.py build`` made, by its ``building: NAME`` lines (it prints ``created:`` for the
    last one only)."""
    names = [line.partition(":")[2].strip() for line in output.splitlines() if line.startswith("building:")]
    zips = [pathlib.Path(out_dir) / name for name in names]
    if not zips or not all(path.is_file() for path in zips):
        raise RuntimeError(f"blender_ext.py build made no zip, or not the ones it names:\n{output}")
    return zips


def build(out_dir) -> pathlib.Path:
    """Validate, then build ``glimmer_fire-<version>.zip`` (no wheels) into ``out_dir``; returns its path."""
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)  # blender_ext.py wants it to exist
    validate()
    return _built_zips(_run("build", "--source-dir", SOURCE, "--output-dir", out_dir), out_dir)[-1]


def pinned_requirements() -> list[str]:
    """The pins of tools/bundled-wheels.txt (``name==version``), comments left out."""
    lines = (line.split("#", 1)[0].strip() for line in PINS.read_text().splitlines())
    return [line for line in lines if line]


def download_wheels(platform, cache=WHEEL_CACHE) -> list[pathlib.Path]:
    """The pinned wheels of one Blender platform, for each of ``PYTHON_VERSIONS``, downloaded by pip into
    ``cache/<platform>/`` (pip skips a file already there, and fetches from its own cache before PyPI). Binary
    wheels only, without dependencies: numba's other one, numpy, is Blender's own."""
    folder = pathlib.Path(cache) / platform
    folder.mkdir(parents=True, exist_ok=True)
    requirements = pinned_requirements()
    wheels = []
    for python in PYTHON_VERSIONS:
        command = [sys.executable, "-m", "pip", "download", "--quiet", "--disable-pip-version-check"]
        command += ["--only-binary=:all:", "--no-deps", "--platform", WHEEL_PLATFORMS[platform]]
        command += ["--python-version", python, "--implementation", "cp", "--dest", str(folder), *requirements]
        result = subprocess.run(command, capture_output=True, text=True, timeout=900)
        if result.returncode != 0:
            raise RuntimeError(f"pip download failed for {platform}, Python {python}:\n{result.stderr}")
        tag = "cp" + python.replace(".", "")
        for requirement in requirements:
            name, version = requirement.split("==")
            found = sorted(folder.glob(f"{name}-{version}-{tag}-{tag}-*.whl"))
            if len(found) != 1:
                raise RuntimeError(f"expected one {requirement} wheel for {platform}, Python {python}: {found}")
            wheels.append(found[0])
    return wheels


def _staged_manifest(manifest_text, wheels, platforms) -> str:
    """The manifest with top-level ``wheels`` and ``platforms`` written before its first table (TOML's top-level
    keys must precede the tables)."""
    lines = manifest_text.splitlines(keepends=True)
    first_table = next(i for i, line in enumerate(lines) if line.lstrip().startswith("["))
    platforms_listed = ", ".join(f'"{p}"' for p in platforms)
    added = [
        "# Written by tools/build_extension.py into its staged copy (the repository's manifest lists no wheels).\n",
        f"platforms = [{platforms_listed}]\n",
        "wheels = [\n",
        *(f'  "./wheels/{wheel.name}",\n' for wheel in wheels),
        "]\n",
        "\n",
    ]
    staged = "".join(lines[:first_table] + added + lines[first_table:])
    parsed = tomllib.loads(staged)
    if parsed.get("platforms") != list(platforms) or len(parsed.get("wheels", ())) != len(wheels):
        raise RuntimeError(f"the staged manifest does not list the platforms and wheels at its top level:\n{staged}")
    return staged


def build_platforms(out_dir, platforms=tuple(WHEEL_PLATFORMS), cache=WHEEL_CACHE) -> list[pathlib.Path]:
    """Build ``glimmer_fire-<version>-<platform>.zip`` for each of ``platforms`` into ``out_dir``: a staged copy
    of the add-on with the platforms' pinned wheels and a manifest listing them, validated, then split by
    ``blender_ext.py build --split-platforms``. Returns the zips' paths."""
    unknown = [p for p in platforms if p not in WHEEL_PLATFORMS]
    if unknown or not platforms:
        raise ValueError(f"platforms must be some of {sorted(WHEEL_PLATFORMS)}, got {list(platforms)}")
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    wheels = [wheel for platform in platforms for wheel in download_wheels(platform, cache)]
    with tempfile.TemporaryDirectory(prefix="glimmer_fire_stage_") as stage_root:
        stage = pathlib.Path(stage_root) / SOURCE.name
        shutil.copytree(SOURCE, stage, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        (stage / "wheels").mkdir()
        for wheel in wheels:
            shutil.copy2(wheel, stage / "wheels" / wheel.name)
        manifest = stage / "blender_manifest.toml"
        manifest.write_text(_staged_manifest(manifest.read_text(), wheels, platforms))
        validate(stage)
        output = _run("build", "--source-dir", stage, "--output-dir", out_dir, "--split-platforms")
    return _built_zips(output, out_dir)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out_dir", nargs="?", type=pathlib.Path, default=ROOT / "out" / "extension")
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--platform", action="append", choices=sorted(WHEEL_PLATFORMS), help="only this platform")
    which.add_argument("--no-wheels", action="store_true", help="only the zip without wheels (numpy kernel)")
    args = parser.parse_args(argv)
    zips = []
    if not args.platform:
        zips.append(build(args.out_dir))
    if not args.no_wheels:
        zips += build_platforms(args.out_dir, tuple(dict.fromkeys(args.platform or WHEEL_PLATFORMS)))
    for path in zips:
        print(f"{path}  {path.stat().st_size / 1e6:.1f} MB")


if __name__ == "__main__":
    main()
    os._exit(0)
