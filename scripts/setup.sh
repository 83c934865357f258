#!/usr/bin/env bash
# Sets up a Debian 12 machine for cgopt: system packages (skipped when present), a virtual
# environment in .venv with the Python tools, and an editable build of cgopt (incremental).
#
#   ./scripts/setup.sh           the module and cg_solve
#   ./scripts/setup.sh --tests   also the C++ tests (GoogleTest) and the benchmarks (scripts/test.sh)
# The build folder (build/py) remembers --tests: a later plain run keeps building them.
set -euo pipefail
cd "$(dirname "$0")/.."

with_tests=0
for arg in "$@"; do
  case "$arg" in
    --tests) with_tests=1 ;;
    -h|--help) sed -n '2,7s/^# \{0,1\}//p' "$0"; exit 0 ;;
    *) echo "setup: unknown option $arg (see --help)" >&2; exit 2 ;;
  esac
done

# MPI and PETSc (cg_solve under mpirun and [solver] method = petsc, docs/mpi.md) come with
# libsundials-dev; named here because cg_solve uses them.
apt_packages=(g++ pkg-config libeigen3-dev libsundials-dev libboost-dev libinih-dev libcli11-dev nlohmann-json3-dev
  libopenmpi-dev openmpi-bin libpetsc-real-dev)
[ "$with_tests" -eq 0 ] || apt_packages+=(libgtest-dev clang-format)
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

# Python build and test tools (and gymnasium, the optional dependency of cgopt.gym, whose tests
# run too); reinstalled only when this list changes.
requirements="scikit-build-core>=0.10 pybind11>=2.10 cmake>=3.25,<4 ninja numpy>=1.24 scipy>=1.10 matplotlib>=3.6 pytest>=7 pytest-xdist>=3.2 hypothesis>=6 ruff>=0.6 gymnasium>=1.0"
stamp=.venv/.cgopt-requirements
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$requirements" ]; then
  echo "setup: installing Python packages into .venv"
  # shellcheck disable=SC2086
  python -m pip install -q --upgrade pip $requirements
  echo "$requirements" > "$stamp"
fi

# Editable install: the build directory (build/py) persists, so rebuilding is incremental.
build_options=()
if [ "$with_tests" -eq 1 ]; then
  build_options=(-C cmake.define.CGOPT_BUILD_TESTS=ON -C cmake.define.CGOPT_BUILD_BENCH=ON)
fi
echo "setup: building cgopt (a few minutes the first time, incremental afterwards)"
python -m pip install -q --no-build-isolation --no-deps "${build_options[@]}" -e .
