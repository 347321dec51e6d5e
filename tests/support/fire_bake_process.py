"""A separate Blender process running the ``fire_bake`` command's handler, for the fault tests: what
``blender -b -c fire_bake …`` does, in the bpy module (which cannot take Blender's command line).

    python tests/support/fire_bake_process.py JOB.json

``JOB.json``: {"rounds": [[argv…], …], "barrier": DIR or null, "parties": N, "party": this one's index,
"slow_frames": seconds, "blender_sigint": bool}. Each round runs ``cli.main(argv)``. With a barrier, the
``parties`` processes wait there until all have arrived, so their rounds start at the same moment, and they
meet again before writing any file (for up to 0.05 s: a frame only some parts write must not wait long), so
writes of the same file happen at the same moment. ``slow_frames`` sleeps before each frame file is written
(a signal then lands mid-frame). ``blender_sigint`` puts a C-level SIGINT disposition in place (ignore)
behind Python's back, as a real ``blender -b`` does with its own handler: after the bake it must be back in
force. Prints one "ROUND <i> <exit code>" line per round on stdout, then exits with the last exit code.
"""

import json
import os
import pathlib
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))


def _wait_at_barrier(barrier: pathlib.Path, round_index: int, parties: int):
    (barrier / f"round{round_index}.{os.getpid()}").touch()
    deadline = time.monotonic() + 120
    while len(list(barrier.glob(f"round{round_index}.*"))) < parties:
        if time.monotonic() > deadline:
            raise TimeoutError("the other processes never arrived")
        time.sleep(0.002)


def _meet_before_writing(barrier: pathlib.Path, parties: int, party: int, state: dict):
    """Wrap the job's file writers so that the processes write each file at the same moment."""
    from blender_fire_addon.bake import folder as bake_folder
    from blender_fire_addon.bake import vdb_io

    def meet(path):
        key = f"w{state['round']}.{os.path.basename(path)}"
        (barrier / f"{key}.{party}").touch()
        others = [barrier / f"{key}.{i}" for i in range(parties) if i != party]
        deadline = time.monotonic() + 0.05
        while not all(p.exists() for p in others) and time.monotonic() < deadline:
            time.sleep(0.0005)

    def synced(write):
        def writer(path, *args, **kwargs):
            meet(path)
            return write(path, *args, **kwargs)

        return writer

    vdb_io.write_frame = synced(vdb_io.write_frame)
    bake_folder.write_npz = synced(bake_folder.write_npz)


def main():
    job = json.loads(pathlib.Path(sys.argv[1]).read_text())
    import bpy  # noqa: F401 - Blender first, then the extension

    import blender_fire_addon
    from blender_fire_addon.bake import cli, vdb_io

    blender_fire_addon.register()
    if job.get("slow_frames"):
        real_write = vdb_io.write_frame

        def slow_write(*args, **kwargs):
            time.sleep(job["slow_frames"])
            return real_write(*args, **kwargs)

        vdb_io.write_frame = slow_write
    if job.get("blender_sigint"):
        import ctypes
        import signal

        ctypes.CDLL(None).signal(signal.SIGINT, ctypes.c_void_p(1))  # SIG_IGN, unknown to Python
    barrier = pathlib.Path(job["barrier"]) if job.get("barrier") else None
    state = {"round": 0}
    if barrier is not None:
        _meet_before_writing(barrier, job["parties"], job["party"], state)
    code = 0
    for index, argv in enumerate(job["rounds"]):
        state["round"] = index
        if barrier is not None:
            _wait_at_barrier(barrier, index, job["parties"])
        code = cli.main(argv)
        print(f"ROUND {index} {code}", flush=True)
    if job.get("blender_sigint"):
        print("BAKE RETURNED", flush=True)
        time.sleep(0.6)  # the test sends SIGINT now: Blender's disposition (ignore) must be in force again
        print("STILL ALIVE", flush=True)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)  # bpy 4.5 can hang at exit with operators registered


if __name__ == "__main__":
    main()
