#!/usr/bin/env bash
# libFuzzer on the configuration parser, the terrain CSV reader and terrain knots
# (tests/fuzz/fuzz_inputs.cpp), with AddressSanitizer and UndefinedBehaviorSanitizer.
# Needs clang with libFuzzer and OpenMP: apt-get install clang-14 libclang-rt-14-dev libomp-14-dev
#
#   scripts/fuzz.sh [SECONDS] [BUILD_DIR]     default 300 s, build/fuzz
#
# The corpus grows in BUILD_DIR/corpus (seeded from configs/ and the terrain CSV examples); a
# crash leaves its input in BUILD_DIR/crash-*; reproduce with BUILD_DIR/fuzz_inputs FILE.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-300}
dir=${2:-build/fuzz}
cxx=${CXX:-$(command -v clang++ || command -v clang++-14)}
cc=${CC:-$(command -v clang || command -v clang-14)}
gen=()
command -v ninja >/dev/null && gen=(-G Ninja)
cmake -S . -B "$dir" "${gen[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER="$cc" \
  -DCMAKE_CXX_COMPILER="$cxx" -DCGOPT_FUZZ=ON -DCGOPT_BUILD_TESTS=OFF -DCGOPT_BUILD_PYTHON=OFF \
  -DCGOPT_BUILD_BENCH=OFF
cmake --build "$dir" --target fuzz_inputs -j "$(nproc)"

corpus="$dir/corpus"
mkdir -p "$corpus"
i=0
for f in configs/*.ini; do  # selector byte 0: the configuration parser
  { printf '\x00'; cat "$f"; } >"$corpus/seed-config-$i"
  i=$((i + 1))
done
printf '\x01x,h\n0,0\n1.5,0.02\n3,-0.01\n7,0\ngap,4,4.2\nstep,5,0.03\ngrade_deg,-2\n' >"$corpus/seed-csv"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
cd "$dir"
./fuzz_inputs -max_total_time="$seconds" -max_len=4096 -timeout=10 -rss_limit_mb=2048 \
  -print_final_stats=1 corpus
