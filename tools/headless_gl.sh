# Mesa's software EGL, which EEVEE needs to render headless through the bpy module (tests/blender/test_eevee.py).
# Source it from bash and call ensure_headless_gl: on Debian it installs the missing packages when run as root
# (as CI does) and otherwise names them and the command that installs them. Elsewhere it does nothing; the
# EEVEE test then fails and names the packages (it never skips).

HEADLESS_GL_PACKAGES=(libegl1 libegl-mesa0 libgl1-mesa-dri libgbm1)

ensure_headless_gl() {
    command -v dpkg-query >/dev/null || return 0
    local package missing=()
    for package in "${HEADLESS_GL_PACKAGES[@]}"; do
        dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
    done
    [ "${#missing[@]}" -gt 0 ] || return 0
    if [ "$(id -u)" -eq 0 ]; then
        echo "Installing EEVEE's headless EGL: ${missing[*]}" >&2
        DEBIAN_FRONTEND=noninteractive apt-get update -qq >&2
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
    else
        echo "EEVEE's test needs Mesa's EGL; install it first: sudo apt-get install ${missing[*]}" >&2
    fi
}
