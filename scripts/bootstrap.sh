# shellcheck shell=bash
# Sourced by ./launch.sh and ./test.sh: creates .venv on first use, then only
# activates it. Prints each stage; a second run with nothing changed takes
# about a second (a stamp of requirements.txt + setup.py + package.xml).
#
# After it: .venv is active, AMENT_PREFIX_PATH contains .venv (the ROS wheels
# put their share/<pkg>/msg there, and we add our own ament index marker), and
# ROOT is the repository root.

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
STAMP="$VENV/.cmsoccer-bootstrap"

_say() { printf '[bootstrap] %s\n' "$*" >&2; }
_die() { printf '[bootstrap] ERROR: %s\n' "$*" >&2; exit 1; }

# A 3.12 that is not itself a venv's: with another venv active (another clone's .venv, say),
# `python3.12` is that venv's, and a venv made from it would see neither its packages nor ROS.
_is_py312() {
  [ -n "$1" ] && "$1" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 12) or sys.prefix != sys.base_prefix)' \
    >/dev/null 2>&1
}

_find_python() {
  local c
  for c in "${PYTHON:-}" "$(command -v python3.12 2>/dev/null)" \
           $(ls -d "$(pyenv root 2>/dev/null || echo "$HOME/.pyenv")"/versions/3.12.*/bin/python3.12 2>/dev/null | sort -V -r) \
           /usr/bin/python3.12; do
    if _is_py312 "$c"; then echo "$c"; return 0; fi
  done
  return 1
}

_want_stamp() {
  cat "$ROOT/requirements.txt" "$ROOT/setup.py" "$ROOT/package.xml" "$ROOT/setup.cfg" | sha256sum | cut -d' ' -f1
}

_req() { # the pinned line for package $1 from requirements.txt
  grep -iE "^$1(\[|==)" "$ROOT/requirements.txt" | head -n1
}

_bootstrap() {
  local py sys_ros=0 t0=$SECONDS
  py="$(_find_python)" || _die "CPython 3.12 not found. ROS 2 Jazzy's rclpy wheels exist only for 3.12.
  Install one (apt install python3.12 python3.12-venv, or pyenv install 3.12), or set PYTHON=/path/to/python3.12."
  _say "python: $py ($("$py" --version 2>&1))"
  if "$py" -c 'import rclpy' >/dev/null 2>&1; then
    sys_ros=1
    _say "rclpy already importable (sourced ROS 2): venv with system site packages, no ROS wheels"
  fi
  if [ ! -x "$VENV/bin/python" ]; then
    _say "[1/6] creating $VENV"
    if [ $sys_ros = 1 ]; then "$py" -m venv --system-site-packages "$VENV"; else "$py" -m venv "$VENV"; fi \
      || _die "python -m venv failed (apt install python3.12-venv?)"
  fi
  local pip=("$VENV/bin/python" -m pip install --progress-bar off)
  _say "[2/6] build tools and numpy"
  "${pip[@]}" "$(_req setuptools)" "$(_req wheel)" "$(_req numpy)" || _die "numpy install failed"
  local numpy_ok=(-c 'import pybullet, sys; sys.exit(0 if pybullet.isNumpyEnabled() else 1)')
  if ! "$VENV/bin/python" "${numpy_ok[@]}" >/dev/null 2>&1; then
    _say "[3/6] pybullet against numpy (no cp312 wheel: built from source, about 4 minutes on 2 cores,"
    _say "      unless pip's cache holds a wheel from an earlier build)"
    "${pip[@]}" --no-build-isolation --force-reinstall --no-deps "$(_req pybullet)" \
      || _die "pybullet build failed"
    if ! "$VENV/bin/python" "${numpy_ok[@]}" >/dev/null 2>&1; then
      _say "      the cached pybullet wheel was built without numpy: rebuilding from source"
      "${pip[@]}" --no-build-isolation --no-cache-dir --force-reinstall --no-deps "$(_req pybullet)" \
        || _die "pybullet build failed"
    fi
  else
    _say "[3/6] pybullet already built with numpy"
  fi
  "$VENV/bin/python" "${numpy_ok[@]}" >/dev/null 2>&1 \
    || _die "pybullet was built without numpy (pybullet.isNumpyEnabled() == 0): camera frames would be 2x slower.
  Remove .venv and run again; numpy must be installed before pybullet is built with --no-build-isolation."
  if [ $sys_ros = 0 ]; then
    _say "[4/6] ROS 2 Jazzy wheels (rclpy with Fast DDS, common_interfaces)"
    "${pip[@]}" "$(_req ros-jazzy-rclpy)" "$(_req ros-jazzy-common-interfaces)" || _die "ROS wheel install failed"
  else
    _say "[4/6] ROS 2 from the system"
  fi
  _say "[5/6] filterpy, mcap, pyyaml, matplotlib, pytest"
  grep -vE '^\s*(#|$)' "$ROOT/requirements.txt" \
    | grep -viE '^(setuptools|wheel|numpy|pybullet|ros-jazzy-)' > "$VENV/.req-rest.txt"
  "${pip[@]}" -r "$VENV/.req-rest.txt" || _die "dependency install failed"
  _say "[6/6] pip install -e . and the ament index marker"
  "${pip[@]}" --no-deps --no-build-isolation -e "$ROOT" || _die "pip install -e . failed"
  # pip install -e installs no data_files: put the ament marker and share/
  # into the venv prefix ourselves, as links back into the source tree.
  mkdir -p "$VENV/share/ament_index/resource_index/packages" "$VENV/share/cmsoccer"
  : > "$VENV/share/ament_index/resource_index/packages/cmsoccer"
  ln -sfn "$ROOT/package.xml" "$VENV/share/cmsoccer/package.xml"
  ln -sfn "$ROOT/config" "$VENV/share/cmsoccer/config"
  _want_stamp > "$STAMP"
  _say "done in $((SECONDS - t0)) s"
}

if [ ! -f "$STAMP" ] || [ "$(cat "$STAMP")" != "$(_want_stamp)" ]; then
  _bootstrap
fi
# shellcheck disable=SC1091
source "$VENV/bin/activate"
export AMENT_PREFIX_PATH="$VENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export PYTHONUNBUFFERED=1
