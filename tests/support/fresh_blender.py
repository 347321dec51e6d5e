"""A script run by this Python (the bpy module) in a child process whose Blender has a user folder of its own
and sees no repository on its path, for the tests that install the built extension as a user would."""

import json
import os
import pathlib
import subprocess
import sys


def run_for_report(script: str, *args: str, user_folder: pathlib.Path, cwd: pathlib.Path) -> dict:
    """Run ``script`` with ``args`` in a fresh Blender whose user resources are ``user_folder``; the dict the
    script printed last as a ``REPORT <json>`` line (fails with the child's output when there is none)."""
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(user_folder))
    env.pop("PYTHONPATH", None)  # only the installed copy may be found, not the repository's
    result = subprocess.run(
        [sys.executable, "-c", script, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=600
    )
    lines = [line for line in result.stdout.splitlines() if line.startswith("REPORT ")]
    assert result.returncode == 0 and lines, result.stdout + result.stderr
    return json.loads(lines[-1][len("REPORT ") :])
