#!/usr/bin/env bash
# The C++ tests, and cg_solve on a small job (build, interrupt, resume), under AddressSanitizer and
# UndefinedBehaviorSanitizer: a separate Debug build with -DCGOPT_SANITIZE=ON (docs/robustness.md).
#
#   scripts/sanitize.sh [BUILD_DIR]      default build/sanitize
#
# Any report stops the run with a non-zero status (halt_on_error / abort_on_error).
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-build/sanitize}
gen=()
command -v ninja >/dev/null && gen=(-G Ninja)
cmake -S . -B "$dir" "${gen[@]}" -DCMAKE_BUILD_TYPE=Debug -DCGOPT_SANITIZE=ON \
  -DCGOPT_BUILD_PYTHON=OFF -DCGOPT_BUILD_BENCH=OFF
cmake --build "$dir" -j "$(nproc)"

export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1:check_initialization_order=1:detect_stack_use_after_return=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir "$dir" --output-on-failure -j "$(nproc)"

# cg_solve end to end: the tests' small job, interrupted (SIGINT) during the build, then resumed.
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
job=tests/data/small_job.ini  # the tests' small job (tests/python/small_job.py)
"$dir/cg_solve" "$job" -o "$work/run" -q -j2 --checkpoint-interval 0 &
pid=$!
for _ in $(seq 600); do  # until the checkpoint exists (at most 60 s)
  [ -e "$work/run/transitions.trn.partial" ] && break
  sleep 0.1
done
sleep 1
kill -INT "$pid" 2>/dev/null || true
status=0
wait "$pid" || status=$?
if [ "$status" -ne 0 ] && [ "$status" -ne 130 ]; then
  echo "sanitize.sh: interrupted cg_solve exited with $status" >&2
  exit 1
fi
"$dir/cg_solve" "$job" -o "$work/run" -j2 2>"$work/resume.log"
[ "$status" -eq 130 ] && grep -q "resuming with" "$work/resume.log"
test -f "$work/run/summary.json" && test ! -e "$work/run/transitions.trn.partial"
echo "sanitize.sh: no sanitizer reports (ctest; cg_solve interrupted with status $status, then resumed)"
