#!/usr/bin/env bash
# Sets up a Debian 12 machine for cgopt: system packages (skipped when present), a virtual
# environment in .venv with the Python tools, and an editable build of cgopt (incremental).
set -euo pipefail
cd "$(dirname "$0")/.."

apt_packages=(g++ pkg-config libeigen3-dev libsundials-dev libboost-dev libgtest-dev libinih-dev libcli11-dev nlohmann-json3-dev)
python3 -m venv --help >/dev/null 2>&1 || apt_packages+=(python3-venv)
missing=()
for p in "${apt_packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing Debian packages: ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

[ -x .venv/bin/python ] || python3 -m venv .venv
# shellcheck disable=SC1091
. .venv/bin/activate

# Python build and test tools; reinstalled only when this list changes.
requirements="scikit-build-core>=0.10 pybind11>=2.10 cmake>=3.25,<4 ninja numpy>=1.24 scipy>=1.10 matplotlib>=3.6 pytest>=7 hypothesis>=6"
stamp=.venv/.cgopt-requirements
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$requirements" ]; then
  echo "setup: installing Python packages into .venv"
  # shellcheck disable=SC2086
  python -m pip install -q --upgrade pip $requirements
  echo "$requirements" > "$stamp"
fi

# Editable install: the build directory (build/py) persists, so rebuilding is incremental.
echo "setup: building cgopt (a few minutes the first time, incremental afterwards)"
python -m pip install -q --no-build-isolation --no-deps -e .
