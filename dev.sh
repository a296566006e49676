#!/usr/bin/env bash
# One-step set-up and run, for a fresh machine (Debian/Ubuntu, Python >= 3.10).
#   bash dev.sh demo   venv, then the viewer on the bundled torus (with a screen), or
#                      soam run on the bundled Spot sample (without one, or SOAM_HEADLESS=1)
#   bash dev.sh test   system packages (Xvfb, Mesa) + venv + everything, then the whole test suite
set -euo pipefail
cd "$(dirname "$0")"
PY=${PYTHON:-python3}
VENV=${VENV:-.venv}

venv() {
    if [ ! -x "$VENV/bin/python" ]; then
        "$PY" -m venv "$VENV"
    fi
    "$VENV/bin/python" -m pip install -q --upgrade pip >/dev/null
    # setuptools warns on every editable install that a folder named like the package
    # may shadow it: true of any editable install, and noise for a new user
    PYTHONWARNINGS="ignore:Editable installation" "$VENV/bin/python" -m pip install -q -e "$1"
}

apt_packages() {
    # what Qt's xcb plugin, VTK's EGL/OSMesa paths and the virtual screen need
    local pkgs="xvfb xauth libgl1 libegl1 libegl-mesa0 libgl1-mesa-dri libglx-mesa0 libosmesa6
      libxkbcommon-x11-0 libxcb-icccm4 libxcb-image0 libxcb-keysyms1 libxcb-randr0
      libxcb-render-util0 libxcb-shape0 libxcb-xinerama0 libxcb-xkb1 libxcb-xfixes0
      libxcb-cursor0 libx11-xcb1 libfontconfig1 libdbus-1-3"
    local sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    export DEBIAN_FRONTEND=noninteractive
    $sudo apt-get update -qq
    # shellcheck disable=SC2086
    $sudo apt-get install -y -qq --no-install-recommends $pkgs >/dev/null
}

case "${1:-}" in
    demo)
        if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ] && [ "${SOAM_HEADLESS:-0}" != 1 ]; then
            # a screen: watch the bundled torus grow in the viewer
            venv ".[viewer]"
            echo "+ soam-viewer assets/torus.ply"
            exec "$VENV/bin/soam-viewer" assets/torus.ply
        fi
        # no screen (or SOAM_HEADLESS=1): the same job on the command line
        venv "."
        echo "+ soam run assets/spot.ply --seed 1 --out spot_soam.ply --report spot_report.json"
        "$VENV/bin/soam" run assets/spot.ply --seed 1 --out spot_soam.ply --report spot_report.json
        ;;
    test)
        apt_packages
        venv ".[test]"
        export QT_API=pyqt5 PYTEST_QT_API=pyqt5
        XDG_RUNTIME_DIR=$(mktemp -d)
        chmod 700 "$XDG_RUNTIME_DIR"
        export XDG_RUNTIME_DIR
        unset DISPLAY
        shift
        "$VENV/bin/python" -m pytest --xvfb-backend xvfb -q "$@"
        ;;
    *)
        echo "usage: bash dev.sh demo | bash dev.sh test [pytest args]" >&2
        exit 2
        ;;
esac
