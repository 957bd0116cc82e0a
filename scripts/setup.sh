#!/usr/bin/env bash
# Set up everything the project needs on a Debian/Ubuntu machine: a Python for the embedded
# Blender, the shared libraries bpy loads, and a virtual environment .venv with the package,
# the embedded Blender and the test tools. Idempotent: a second run only checks. Used by
# `make demo` and `make test`.
#
# Which Blender: the bpy wheel of Blender 5.2 LTS exists for Python 3.13 only, and Blender
# 5.0's (bpy 5.0.1) for Python 3.11 only. In order: a Python 3.13 found on the machine; one
# fetched by `uv python install 3.13` when uv is there; else a Python 3.11 (stock Debian 12 /
# Ubuntu 22.04+deadsnakes) with Blender 5.0, which the bridge supports too. BP_PYTHON names
# the interpreter to use instead (3.13 or 3.11).
set -euo pipefail
cd "$(dirname "$0")/.."

# find_python 3.13 | 3.11: a working interpreter of that version (with venv), or nothing.
find_python() {
  local v=$1 c
  for c in python"$v" "$HOME"/.pyenv/versions/"$v"*/bin/python"$v" \
           /root/.pyenv/versions/"$v"*/bin/python"$v" /usr/local/bin/python"$v" /usr/bin/python"$v"; do
    if "$c" -c "import sys, venv; assert sys.version_info[:2] == (${v/./, })" >/dev/null 2>&1; then
      command -v "$c" || echo "$c"
      return 0
    fi
  done
  if command -v uv >/dev/null 2>&1; then
    uv python find "$v" 2>/dev/null && return 0
  fi
  return 1
}

# The interpreter for .venv, and which Blender goes with it.
choose_python() {
  if [ -n "${BP_PYTHON:-${PYTHON313:-}}" ]; then
    echo "${BP_PYTHON:-$PYTHON313}"
    return 0
  fi
  find_python 3.13 && return 0
  if command -v uv >/dev/null 2>&1 && uv python install 3.13 >/dev/null 2>&1; then
    uv python find 3.13 && return 0
  fi
  find_python 3.11
}

# Shared libraries bpy loads (docs/facts.md), and the Mesa EGL stack for Workbench renders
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

PY=$(choose_python) || {
  echo "setup: no Python 3.13 (for Blender 5.2's bpy wheel) nor 3.11 (for Blender 5.0's) found," >&2
  echo "  and uv could not fetch one. Install one (e.g. 'uv python install 3.13', 'pyenv install" >&2
  echo "  3.13', or your distribution's python3.11) or point BP_PYTHON at it." >&2
  exit 1
}
PYVER=$("$PY" -c 'import sys; print("%d.%d" % sys.version_info[:2])')
case "$PYVER" in
  3.13) BPY=5.2.3 ;;
  3.11) BPY=5.0.1 ;;
  *) echo "setup: $PY is Python $PYVER; the bpy wheels need 3.13 (Blender 5.2) or 3.11 (5.0)" >&2
     exit 1 ;;
esac
if [ ! -x .venv/bin/python ] || [ "$(.venv/bin/python -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null)" != "$PYVER" ]; then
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
  ls "$WHEELS"/bpy-"$BPY"-*.whl >/dev/null 2>&1 \
    || .venv/bin/python -m pip download -q --no-deps -d "$WHEELS" "bpy==$BPY"
  # The same for zig (~100 MB; the dev extra's cross-compiler, pinned in pyproject.toml).
  ZIG=$(grep -o '"ziglang==[^"]*"' pyproject.toml | tr -d '"')
  ls "$WHEELS"/ziglang-"${ZIG#ziglang==}"-*.whl >/dev/null 2>&1 \
    || .venv/bin/python -m pip download -q --no-deps -d "$WHEELS" "$ZIG"
  .venv/bin/python -m pip install -q --find-links "$WHEELS" -e ".[blender,dev]"
  rm -f .venv/.installed-*
  touch "$stamp"
fi
# The compiled kernels (recipes/native): rebuilt when a C source is newer than the library;
# without a C compiler the numpy paths are used.
.venv/bin/python -m recipes.native
# The ray extra (`batch --ray`, tests/e2e/test_batch.py): in CI (BP_REQUIRE_BLENDER=1) or
# when BP_WITH_RAY=1. About 16 s and 240 MB; a machine that has it skips this.
if [ "${BP_WITH_RAY:-${BP_REQUIRE_BLENDER:-0}}" = 1 ] \
   && ! .venv/bin/python -c 'import importlib.util, sys; sys.exit(importlib.util.find_spec("ray") is None)'; then
  .venv/bin/python -m pip install -q -e ".[ray]"
fi
.venv/bin/python -c 'import bpy, numpy, mcp, sys; print(f"setup: ok (Blender {bpy.app.version_string} on Python {sys.version.split()[0]}, numpy {numpy.__version__})")'
