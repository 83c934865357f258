#!/usr/bin/env bash
# The main job: set up (if needed), then run cg_solve on the default configuration.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
exec .venv/bin/cg_solve "${@:-configs/default.ini}"
