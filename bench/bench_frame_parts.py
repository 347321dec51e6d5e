"""Where one big frame's time goes (issue 29): a captured ``FrameTask`` made by ``job.write_frame_files``
alone, each part's CPU and wall seconds, and a hash of what it made.

    .venv/bin/python bench/bench_frame_parts.py --capture tempest 512 /tmp/tempest_512.pickle
    .venv/bin/python bench/bench_frame_parts.py --measure /tmp/tempest_512.pickle --repeats 3
    .venv/bin/python bench/bench_frame_parts.py --measure /tmp/tempest_512.pickle --tree /tmp/main   # another tree

``--capture`` (bpy) is ``bench_memory.py``'s: the scene staged as the bake makes it, frames 1–29 simulated, and
frame 30's task pickled (``--frame`` another). ``--measure`` (no bpy, like a bake's worker process) unpickles it
with the package of ``--tree`` (default: this one), loads the compiled kernel and OpenVDB first, then makes
and writes the frame ``--repeats`` times and prints, per part, the best and median CPU seconds
(``time.process_time``: the machine is shared, so CPU seconds are the figures to compare) and the wall. Parts:
the smoke, the density's preparation, its pair planning, the compiled kernel, the slab's grids
(``density._finish``), the light table's sums and table, OpenVDB's grids filled and its file written, the npz
files, and the rest (the frame's total less those). The hashes cover every slab's tile coordinates and grids, and
the light table, so two trees can be compared for identical output (the file's bytes are not: OpenVDB gives each
file a new UUID).
"""

from __future__ import annotations

import argparse
import hashlib
import os
import pathlib
import pickle
import shutil
import statistics
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]

PARTS = (
    ("smoke", "job", "voxelize_smoke"),
    ("prepare", "density", "_prepare"),
    ("plan", "density", "_pairs_compiled"),
    ("order", "density", "_compiled_order"),
    ("kernel", "density", "_evaluate_compiled"),
    ("finish", "density", "_finish"),
    ("lights_add", "LightSums", "add"),
    ("lights_table", "LightSums", "table"),
    ("vdb_fill", "vdb_io", "_fill"),
    ("vdb_write", "vdb_io", "_write_file"),
    ("npz", "bake_folder", "write_npz"),
)


def _timed(function, totals, name):
    cpu, wall = time.process_time, time.perf_counter

    def timed(*args, **kwargs):
        c0, w0 = cpu(), wall()
        try:
            return function(*args, **kwargs)
        finally:
            totals[name][0] += cpu() - c0
            totals[name][1] += wall() - w0

    return timed


def measure(path: str, repeats: int, keep: str | None, grids: str | None = None):
    from blender_fire_addon.bake import folder as bake_folder
    from blender_fire_addon.bake import job, vdb_io
    from blender_fire_addon.core import density, density_compiled
    from blender_fire_addon.core.lights import LightSums

    vdb_io.load_openvdb()
    density_compiled.slab_kernel()
    with open(path, "rb") as handle:
        record = pickle.load(handle)
    task = record["task"]
    owners = {"job": job, "density": density, "vdb_io": vdb_io, "bake_folder": bake_folder, "LightSums": LightSums}
    totals = {name: [0.0, 0.0] for name, _, _ in PARTS}
    for name, owner, attribute in PARTS:
        setattr(owners[owner], attribute, _timed(getattr(owners[owner], attribute), totals, name))
    digest = {"slabs": hashlib.sha1()}
    real_slabs = job.voxelize_slabs

    kept = {}
    hashing = [0.0, 0.0]  # not the frame's: taken off its seconds

    def voxelize_slabs(*args, **kwargs):  # hashes each slab's tiles and grids as they pass (no copy)
        kwargs["stats"] = kept["stats"]
        for piece in real_slabs(*args, **kwargs):
            c0, w0 = time.process_time(), time.perf_counter()
            for name in ("tile_coords", "density", "flame", "temperature", "velocity"):
                values = getattr(piece, name)
                if values is not None:
                    digest["slabs"].update(values.tobytes())
                    if grids and "done" not in kept:  # the first run's
                        kept.setdefault(name, []).append(values.copy())
            hashing[0] += time.process_time() - c0
            hashing[1] += time.perf_counter() - w0
            yield piece

    job.voxelize_slabs = voxelize_slabs
    runs = []
    for repeat in range(repeats):
        digest["slabs"] = hashlib.sha1()
        for value in totals.values():
            value[:] = 0.0, 0.0
        folder = tempfile.mkdtemp(prefix="glimmer_parts_")
        task.folder = folder
        stats = kept["stats"] = {}
        hashing[:] = 0.0, 0.0
        c0, w0 = time.process_time(), time.perf_counter()
        output = job.write_frame_files(task)
        cpu, wall = time.process_time() - c0 - hashing[0], time.perf_counter() - w0 - hashing[1]
        lights = hashlib.sha1(output.light_positions.tobytes() + output.light_powers.tobytes())
        lights.update(output.light_colours.tobytes())
        openvdb = vdb_io.load_openvdb()
        active = int(openvdb.read(str(output.vdb_path), "flame").activeVoxelCount())
        parts = {name: tuple(value) for name, value in totals.items()}
        parts["rest"] = (cpu - sum(v[0] for v in parts.values()), wall - sum(v[1] for v in parts.values()))
        runs.append({"cpu": cpu, "wall": wall, "parts": parts})
        print(
            f"run {repeat + 1}: load {' '.join(f'{x:.2f}' for x in os.getloadavg())}  cpu {cpu:.3f} s  wall "
            f"{wall:.3f} s  active {active:,}  evaluations {stats.get('evaluations', 0):,}  contributions "
            f"{stats.get('contributions', 0):,}  slabs {digest['slabs'].hexdigest()[:12]}  "
            f"lights {lights.hexdigest()[:12]}",
            flush=True,
        )
        if keep and repeat == 0:
            shutil.copy(output.vdb_path, keep)
        if grids and repeat == 0:  # every slab's tiles and grids, for a max-difference check between trees
            import numpy as np

            np.savez(
                grids, **{name: np.concatenate(parts) for name, parts in kept.items() if name not in ("done", "stats")}
            )
            kept.clear()
            kept["done"] = True
            kept["stats"] = stats
        shutil.rmtree(folder, ignore_errors=True)
    best = min(runs, key=lambda r: r["cpu"])
    print(f"{'part':>13} {'cpu best':>9} {'cpu median':>10} {'wall best-run':>13}")
    for name in [p[0] for p in PARTS] + ["rest"]:
        cpus = [r["parts"][name][0] for r in runs]
        print(f"{name:>13} {min(cpus):9.3f} {statistics.median(cpus):10.3f} {best['parts'][name][1]:13.3f}")
    cpus = [r["cpu"] for r in runs]
    print(
        f"{'frame':>13} {min(cpus):9.3f} {statistics.median(cpus):10.3f} {best['wall']:13.3f}  "
        f"(s per M active voxels, best cpu: {min(cpus) / (active / 1e6):.3f})"
    )
    print(f"peak resident {_peak() / 1e9:.2f} GB (VmHWM, the whole process)", flush=True)


def _peak() -> int:
    with open("/proc/self/status") as handle:
        for line in handle:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--capture", nargs=3, metavar=("SCENE", "RESOLUTION", "PICKLE"))
    parser.add_argument("--frame", type=int, default=30)
    parser.add_argument("--measure", metavar="PICKLE")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--tree", default=str(ROOT), help="the source tree whose package makes the frame")
    parser.add_argument("--keep", help="copy the first run's .vdb file here")
    parser.add_argument("--grids", help="save the first run's slabs (tiles and grids) to this .npz")
    parser.add_argument("--compare", nargs=2, metavar=("NPZ", "NPZ"), help="max differences of two --grids files")
    args = parser.parse_args()
    if args.capture:
        sys.path.insert(0, str(ROOT / "bench"))
        import bench_memory

        scene, resolution, path = args.capture
        bench_memory.capture(scene, int(resolution), args.frame, path)
        return
    if args.measure:
        sys.path.insert(0, args.tree)
        vdb_dir = bench_memory_openvdb()
        if vdb_dir:
            sys.path.append(vdb_dir)
        measure(args.measure, args.repeats, args.keep, args.grids)
        sys.stdout.flush()
        os._exit(0)  # skip the interpreter's teardown (openvdb's nanobind leak warnings)
    if args.compare:
        compare(*args.compare)
        return
    parser.error("give --capture, --measure or --compare")


def compare(first: str, second: str):
    """Whether two ``--grids`` files hold the same tiles, and each grid's largest difference (also relative to the
    grid's largest value)."""
    import numpy as np

    a, b = np.load(first), np.load(second)
    same = a["tile_coords"].shape == b["tile_coords"].shape and np.array_equal(a["tile_coords"], b["tile_coords"])
    print(f"tiles: {len(a['tile_coords']):,} / {len(b['tile_coords']):,}, the same: {same}")
    for name in ("density", "flame", "temperature", "velocity"):
        if name in a and same:
            difference = float(np.max(np.abs(a[name].astype(np.float64) - b[name])))
            largest = float(np.max(np.abs(a[name])))
            changed = int(np.count_nonzero(a[name] != b[name]))
            print(
                f"{name:>12}: max |difference| {difference:.3g} ({difference / largest:.3g} of its largest "
                f"{largest:.4g}); voxels that differ {changed:,} of {a[name].size:,}"
            )


def bench_memory_openvdb():
    """The folder of the OpenVDB module bpy bundles (``bench_memory.openvdb_path``), unless openvdb imports."""
    try:
        import openvdb  # noqa: F401

        return None
    except ImportError:
        sys.path.insert(0, str(ROOT / "bench"))
        import bench_memory

        return bench_memory.openvdb_path()


if __name__ == "__main__":
    main()
