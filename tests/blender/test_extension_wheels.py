"""The per-platform zip as an artist on Linux gets it: tools/build_extension builds the linux-x64 zip with the
pinned numba and llvmlite wheels (downloaded by pip: from its own cache, else PyPI), a fresh Blender (another
Python process, its user folder in a scratch directory) installs it from disk and enables it, Blender unpacks
the wheels of its own Python into the extensions' site-packages, and the numba found there imports and
compiles in that Blender."""

import json
import pathlib
import sys
import sysconfig
import tomllib
import zipfile

import pytest

from tests.support import fresh_blender
from tools import build_extension

MODULE = "bl_ext.user_default.glimmer_fire"
PINS = dict(requirement.split("==") for requirement in build_extension.pinned_requirements())

# Runs in the fresh Blender; prints one JSON line of what it found. The check of the bundled numba runs in a
# child process, while the extension is enabled (disabling it removes its wheels from the site-packages), with
# the site-packages first on its path: the dev environment has numba too, and Blender appends the folder.
INSTALL_AND_IMPORT = r"""
import json, os, subprocess, sys, time
import bpy, addon_utils
zip_path, module, child_code = sys.argv[1:4]
report = {}
start = time.perf_counter()
report["install"] = sorted(bpy.ops.extensions.package_install_files(
    filepath=zip_path, repo="user_default", enable_on_install=True))
report["install_seconds"] = time.perf_counter() - start
report["enabled"] = module in bpy.context.preferences.addons
local = os.path.join(bpy.utils.user_resource("EXTENSIONS"), ".local")
report["local_lib"] = sorted(os.listdir(os.path.join(local, "lib")))
site = os.path.join(local, "lib", "python{}.{}".format(*sys.version_info[:2]), "site-packages")
report["site"] = site
report["on_path"] = site in sys.path
report["site_listing"] = sorted(os.listdir(site))
report["site_bytes"] = sum(
    os.path.getsize(os.path.join(root, name)) for root, _, names in os.walk(site) for name in names)
child = subprocess.run([sys.executable, "-c", child_code, site], capture_output=True, text=True, timeout=300)
report["child"] = [line for line in child.stdout.splitlines() if line.startswith("CHILD ")]
report["child_error"] = child.stderr[-3000:] if child.returncode else ""
addon_utils.disable(module, default_set=True)  # Blender 4.5 hangs at exit while an operator is registered
print("REPORT " + json.dumps(report))
sys.stdout.flush()
os._exit(0)
"""

# Runs in a child of the fresh Blender: this Blender (bpy) with the extensions' site-packages first on the path.
IMPORT_BUNDLED_NUMBA = r"""
import json, os, sys
site = sys.argv[1]
sys.path.insert(0, site)
import bpy
import llvmlite, numba, numpy
@numba.njit(cache=False)
def sum_of_squares(values):
    total = 0.0
    for value in values:
        total += value * value
    return total
print("CHILD " + json.dumps({
    "blender": bpy.app.version_string,
    "numba_file": numba.__file__, "numba_version": numba.__version__,
    "llvmlite_file": llvmlite.__file__, "llvmlite_version": llvmlite.__version__,
    "compiled": sum_of_squares(numpy.arange(4.0)),
}))
sys.stdout.flush()
os._exit(0)
"""


def test_the_staged_manifest_lists_the_wheels_and_platforms_at_its_top_level():
    manifest = (build_extension.SOURCE / "blender_manifest.toml").read_text()
    # The repository's folder stays an extension Blender loads as it is: its manifest names no wheel it lacks.
    assert "wheels" not in tomllib.loads(manifest) and "platforms" not in tomllib.loads(manifest)
    wheels = [pathlib.Path("numba-0.68.1-cp313-cp313-win_amd64.whl")]
    staged = tomllib.loads(build_extension._staged_manifest(manifest, wheels, ["windows-x64"]))
    assert staged["platforms"] == ["windows-x64"]
    assert staged["wheels"] == ["./wheels/numba-0.68.1-cp313-cp313-win_amd64.whl"]
    assert staged["permissions"] == tomllib.loads(manifest)["permissions"]


@pytest.mark.skipif(sysconfig.get_platform() != "linux-x86_64", reason="the installed wheels are linux-x64's")
def test_the_linux_zip_installs_its_pythons_wheels_and_the_bundled_numba_compiles(tmp_path):
    # Its own download folder, so no earlier run's files stand in: pip's cache (or PyPI) supplies the wheels.
    (zip_path,) = build_extension.build_platforms(tmp_path / "dist", ["linux-x64"], cache=tmp_path / "wheels")
    assert zip_path.name == "glimmer_fire-0.1.0-linux_x64.zip"
    with zipfile.ZipFile(zip_path) as archive:
        names = archive.namelist()
        generated = tomllib.loads(archive.read("blender_manifest.toml").decode())["build"]["generated"]
    wheels = sorted(name for name in names if name.endswith(".whl"))
    # Each pinned package for each supported Blender's Python, all of them Linux x86-64 wheels.
    expected = {
        (name, version, f"cp{python.replace('.', '')}")
        for name, version in PINS.items()
        for python in build_extension.PYTHON_VERSIONS
    }
    assert {tuple(pathlib.Path(w).name.split("-")[:3]) for w in wheels} == expected and len(wheels) == len(expected)
    assert all(w.startswith("wheels/") and w.endswith("_x86_64.whl") and "manylinux" in w for w in wheels)
    assert generated["platforms"] == ["linux-x64"] and len(generated["wheels"]) == len(expected)
    assert "core/simulation.py" in names and not [n for n in names if "__pycache__" in n or n.startswith(".")]

    report = fresh_blender.run_for_report(
        INSTALL_AND_IMPORT, str(zip_path), MODULE, IMPORT_BUNDLED_NUMBA, user_folder=tmp_path / "user", cwd=tmp_path
    )
    print(
        f"zip {zip_path.stat().st_size / 1e6:.1f} MB; install {report['install_seconds']:.1f} s; "
        f"unpacked wheels {report['site_bytes'] / 1e6:.0f} MB"
    )
    assert report["install"] == ["FINISHED"] and report["enabled"]
    python = "python{}.{}".format(*sys.version_info[:2])
    # Blender unpacked the wheels of its own Python only, and put their folder on its path.
    assert report["local_lib"] == [python] and report["on_path"]
    assert {f"numba-{PINS['numba']}.dist-info", f"llvmlite-{PINS['llvmlite']}.dist-info"} <= set(report["site_listing"])
    assert {"numba", "llvmlite"} <= set(report["site_listing"])
    assert report["child"], report["child_error"]
    child = json.loads(report["child"][-1][len("CHILD ") :])
    site = pathlib.Path(report["site"])
    assert pathlib.Path(child["numba_file"]).parent == site / "numba"
    assert pathlib.Path(child["llvmlite_file"]).parent == site / "llvmlite"
    assert child["numba_version"] == PINS["numba"] and child["llvmlite_version"] == PINS["llvmlite"]
    assert child["compiled"] == 14.0
