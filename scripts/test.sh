#!/usr/bin/env bash
# Every test: set up (if needed) with the C++ tests and benchmarks, then the C++ tests (CTest)
# and the Python tests (pytest).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh --tests
. .venv/bin/activate
ctest --test-dir build/py --output-on-failure -j2
python -m pytest -q tests/python
