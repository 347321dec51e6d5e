#!/usr/bin/env bash
# Lint and format check over the whole tree (ruff, pinned in tools/dev-requirements.txt; settings in
# pyproject.toml). `tools/lint.sh --fix` applies the fixes and the formatting instead of checking.
set -euo pipefail
source "$(dirname "$0")/env.sh"
cd "$REPO_ROOT"
ensure_env .venv
if [ "${1:-}" = "--fix" ]; then
    .venv/bin/ruff check --fix .
    .venv/bin/ruff format .
else
    .venv/bin/ruff check .
    .venv/bin/ruff format --check .
fi
