#!/usr/bin/env bash
# Set up everything the project needs on a Debian/Ubuntu machine: Python 3.13 (the bpy wheel
# of Blender 5.2 LTS exists for 3.13 only), the shared libraries bpy loads, and a virtual
# environment .venv with the package, the embedded Blender and the test tools.
# Idempotent: a second run only checks. Used by `make demo` and `make test`.
set -euo pipefail
cd "$(dirname "$0")/.."

find_python() {
  local c
  for c in "${PYTHON313:-}" python3.13 \
           "$HOME"/.pyenv/versions/3.13*/bin/python3.13 /root/.pyenv/versions/3.13*/bin/python3.13 \
           /usr/local/bin/python3.13 /usr/bin/python3.13; do
    [ -n "$c" ] || continue
    if "$c" -c 'import sys, venv; assert sys.version_info[:2] == (3, 13)' >/dev/null 2>&1; then
      command -v "$c" || echo "$c"
      return 0
    fi
  done
  if command -v uv >/dev/null 2>&1; then
    uv python find 3.13 2>/dev/null && return 0
  fi
  return 1
}

# Shared libraries bpy loads (FACTS.md), and the Mesa EGL stack for Workbench renders
# without a GPU (without an EGL vendor the first render aborts the process).
LIBS=(libX11.so.6 libXrender.so.1 libXfixes.so.3 libXi.so.6 libxkbcommon.so.0 libSM.so.6
      libICE.so.6 libGL.so.1 libXext.so.6 libEGL.so.1 libgbm.so.1)
PKGS=(libx11-6 libxrender1 libxfixes3 libxi6 libxkbcommon0 libsm6 libice6 libgl1 libxext6
      libegl1 libegl-mesa0 libgl1-mesa-dri libgbm1)
missing=()
for lib in "${LIBS[@]}"; do
  ldconfig -p 2>/dev/null | grep -q "$lib" || missing+=("$lib")
done
[ -e /usr/share/glvnd/egl_vendor.d/50_mesa.json ] || missing+=("mesa EGL vendor")
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: missing system libraries: ${missing[*]}"
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${PKGS[@]}"
  else
    echo "setup: install them with: sudo apt-get install ${PKGS[*]}" >&2
    exit 1
  fi
fi

PY=$(find_python) || {
  echo "setup: Python 3.13 not found (needed by the bpy 5.2 wheel)." >&2
  echo "  Install it (e.g. 'pyenv install 3.13', 'uv python install 3.13', or your distribution's python3.13)" >&2
  echo "  or point PYTHON313 at it." >&2
  exit 1
}
if [ ! -x .venv/bin/python ] || ! .venv/bin/python -c 'import sys; assert sys.version_info[:2] == (3, 13)' 2>/dev/null; then
  rm -rf .venv
  "$PY" -m venv .venv
fi
stamp=.venv/.installed-$(sha1sum pyproject.toml | cut -c1-12)
if [ ! -e "$stamp" ]; then
  .venv/bin/python -m pip install -q --upgrade pip >/dev/null 2>&1 || true
  # pip keeps no HTTP cache here, so keep the big bpy wheel (~400 MB) in a wheelhouse of our
  # own: a second clone (CI) installs it from disk instead of downloading it again.
  WHEELS="${XDG_CACHE_HOME:-$HOME/.cache}/blender-procedural/wheels"
  mkdir -p "$WHEELS"
  ls "$WHEELS"/bpy-5.2.3-*.whl >/dev/null 2>&1 \
    || .venv/bin/python -m pip download -q --no-deps -d "$WHEELS" "bpy==5.2.3"
  .venv/bin/python -m pip install -q --find-links "$WHEELS" -e ".[blender,dev]"
  rm -f .venv/.installed-*
  touch "$stamp"
fi
.venv/bin/python -c 'import bpy, numpy, mcp; print(f"setup: ok (Blender {bpy.app.version_string}, numpy {numpy.__version__})")'
