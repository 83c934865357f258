#!/usr/bin/env bash
# The main job: set up (if needed), run cg_solve on the default configuration (or on the arguments
# given, which are cg_solve's), then draw the run folder's figures with cgopt-plot-run: footholds.png,
# states.png, value_slice.png, policy_slice.png, walking_slice.png and walker.gif (a few seconds);
# --no-gif (or CGOPT_GIF=0) skips the GIF, --no-figures (or CGOPT_NO_FIGURES=1) every figure.
# Exit status: cg_solve's, else the figures'.
set -euo pipefail
cd "$(dirname "$0")/.."

figures=1
[ "${CGOPT_NO_FIGURES:-0}" = 1 ] && figures=0
gif=(--gif)
[ "${CGOPT_GIF:-1}" = 0 ] && gif=()
args=()
for a in "$@"; do
  case "$a" in
    --no-figures) figures=0 ;;
    --gif) gif=(--gif) ;;
    --no-gif) gif=() ;;
    *) args+=("$a") ;;
  esac
done
[ ${#args[@]} -gt 0 ] || args=(configs/default.ini)

# What cg_solve will do: the configuration, the run folder (-o) and the stage.
config="" out="" stage="all" prev=""
for a in "${args[@]}"; do
  case "$prev" in
    -o|--output) out="$a" ;;
    --stage) stage="$a" ;;
    -j|--threads|--checkpoint-interval) ;;
    *) case "$a" in
         --output=*) out="${a#*=}" ;;
         --stage=*) stage="${a#*=}" ;;
         -*) ;;
         *) config="$a" ;;
       esac ;;
  esac
  prev="$a"
done

./scripts/setup.sh
status=0
.venv/bin/cg_solve "${args[@]}" || status=$?
if [ "$status" -eq 0 ] && [ "$figures" = 1 ] && [ -n "$config" ] && { [ "$stage" = all ] || [ "$stage" = simulate ]; }; then
  .venv/bin/cgopt-plot-run "${out:-$config}" "${gif[@]}" || status=$?
fi
exit "$status"
