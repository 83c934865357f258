#!/usr/bin/env bash
# Every test: set up (if needed), then the C++ tests (CTest) and the Python tests (pytest).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
. .venv/bin/activate
ctest --test-dir build/py --output-on-failure -j2
python -m pytest -q tests/python
