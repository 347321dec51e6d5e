#!/usr/bin/env bash
# The main job: set up (when missing), then bake the Campfire preset headless with the fire_bake command and
# render it in Cycles: out/demo/campfire.gif, stills out/demo/campfire_####.png and out/demo/campfire.blend.
# About a minute and a half on two cores.
set -euo pipefail
source "$(dirname "$0")/env.sh"
cd "$REPO_ROOT"
ensure_env .venv
timeout --kill-after=30 1200 .venv/bin/python -m tools.demo out/demo
