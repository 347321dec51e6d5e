# Shared set-up for the dev commands: makes the two Blender-as-a-module environments when missing.
#   .venv    Python 3.13 + bpy 5.2.3 (Blender 5.2 LTS, numpy 2.x)
#   .venv45  Python 3.11 + bpy 4.5.15 (Blender 4.5 LTS, numpy 1.26)
# Each is checked by importing what it needs and by a stamp of tools/dev-requirements.txt, so an interrupted
# install is repaired and a changed pin reinstalled on the next run. Dev tools installed beside bpy (dev-only,
# never in the extension, pinned in tools/dev-requirements.txt): pytest, Pillow (the dev tools' GIFs,
# tools/images.py), openjd-cli (the Open Job Description runner the farm-job test uses) and ruff (tools/lint.sh).
# Also installed: the packages the extension bundles as wheels (tools/bundled-wheels.txt: numba, llvmlite), at the
# same pins, so the tests run the compiled kernel users get.
# Source it from bash: `source tools/env.sh; ensure_env .venv`.

REPO_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

_find_python() {  # $1 = version prefix, e.g. 3.13
    local root candidate
    root="$(pyenv root 2>/dev/null || echo "$HOME/.pyenv")"
    for candidate in "$root"/versions/"$1"*/bin/python3 "$(command -v "python$1" 2>/dev/null)"; do
        if [ -x "$candidate" ] && "$candidate" -c 'import sys' 2>/dev/null; then
            echo "$candidate"
            return 0
        fi
    done
    echo "error: Python $1 not found (looked in $root/versions and on PATH)" >&2
    return 1
}

ensure_env() {  # $1 = .venv or .venv45
    local name="$1" version bpy_pin dir
    case "$name" in
        .venv) version=3.13; bpy_pin="bpy==5.2.3" ;;
        .venv45) version=3.11; bpy_pin="bpy==4.5.15" ;;
        *) echo "unknown environment $name" >&2; return 1 ;;
    esac
    dir="$REPO_ROOT/$name"
    local requirements="$REPO_ROOT/tools/dev-requirements.txt" bundled="$REPO_ROOT/tools/bundled-wheels.txt"
    local stamp="$dir/.dev-requirements"
    if [ -x "$dir/bin/python" ] && [ -x "$dir/bin/openjd" ] && [ -x "$dir/bin/ruff" ] \
        && cat "$requirements" "$bundled" | cmp -s - "$stamp" \
        && "$dir/bin/python" -c 'import bpy, numpy, numba, pytest, PIL, os; os._exit(0)' 2>/dev/null; then
        return 0
    fi
    echo "setting up $name (Python $version, $bpy_pin; the wheel is ~400 MB, pip caches it)" >&2
    local python
    python="$(_find_python "$version")" || return 1
    [ -x "$dir/bin/python" ] || "$python" -m venv "$dir"
    "$dir/bin/python" -m pip install --quiet --upgrade pip >&2
    "$dir/bin/python" -m pip install --quiet "$bpy_pin" -r "$requirements" -r "$bundled" >&2
    "$dir/bin/python" -c 'import bpy, numpy, numba, pytest, PIL, os; os._exit(0)' \
        && cat "$requirements" "$bundled" >"$stamp"
}
