#!/usr/bin/env bash
# The whole test suite: the linter (tools/lint.sh), then pytest on Blender 5.2 LTS and 4.5 LTS. Sets up what
# it needs when missing: both environments with the pinned dev tools, and Mesa's EGL for the EEVEE test (when
# run as root on Debian; otherwise it names the packages to install).
#   tools/test.sh                 # everything
#   tools/test.sh tests/core -q   # extra arguments go to pytest (the linter still runs first)
set -euo pipefail
source "$(dirname "$0")/env.sh"
source "$(dirname "$0")/headless_gl.sh"
cd "$REPO_ROOT"
ensure_headless_gl
ensure_env .venv
ensure_env .venv45
bash tools/lint.sh
# Blender tests fail (not skip) when bpy is missing; pytest's own exit code 5 fails a run that collects nothing.
export FIRE_REQUIRE_BPY=1
# The compiled density kernel's tests fail (not skip) when numba is missing: both environments bundle it.
export FIRE_REQUIRE_NUMBA=1
status=0
for env in .venv .venv45; do
    echo "=== pytest on $("$env/bin/python" -c 'import bpy, os; print("Blender", bpy.app.version_string); os._exit(0)') ($env)"
    # A hung Blender process (bpy 4.5 hangs at exit if an operator stays registered) fails loudly.
    timeout --kill-after=30 1200 "$env/bin/python" -m pytest "$@" || status=$?
    [ "$status" -eq 0 ] || { echo "pytest failed on $env (exit $status)" >&2; exit "$status"; }
done
