#!/usr/bin/env bash
# Every test: set up (if needed) with the C++ tests and benchmarks, then the C++ tests (CTest)
# and the Python tests (pytest).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh --tests
. .venv/bin/activate
# Style: ruff for Python (pyproject.toml); clang-format (.clang-format) where it is installed.
ruff check python experiments tests/python apps bench
ruff format --check --quiet python experiments tests/python apps bench
if command -v clang-format >/dev/null && git rev-parse --git-dir >/dev/null 2>&1; then
  git ls-files '*.cpp' '*.hpp' | xargs clang-format --dry-run -Werror
fi
ctest --test-dir build/py --output-on-failure -j2
# -rs: every skipped test is listed with its reason in the summary. -n auto: one pytest-xdist
# worker per core, each test on the worker that is free (worksteal): most tests wait on one core
# (Python, plotting, a cg_solve subprocess), so two run at once on a 2-core machine. Files with a
# test marked slow start first (tests/python/conftest.py); --durations lists the ten slowest.
python -m pytest -q -rs -n auto --dist worksteal --durations=10 tests/python
