#!/usr/bin/env bash
# The main job: set up (when missing) and make a demo fire a person can look at, in out/.
set -euo pipefail
source "$(dirname "$0")/env.sh"
cd "$REPO_ROOT"
ensure_env .venv
.venv/bin/python tools/demo_core.py out/demo_core
