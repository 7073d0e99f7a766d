#!/usr/bin/env bash
# Sweep speed-up on local cores: the same 8-run plan with --jobs 1 and --jobs 2, wall time of each.
# Usage: bench/sweep/scaling.sh [SHIELDS_BIN] [WORKDIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
shields=${1:-build/bin/shields}
work=${2:-$(mktemp -d)}
declare -A wall
for j in 1 2; do
  rm -rf "$work/j$j"
  t0=$(date +%s.%N)
  "$shields" sweep "$here/plan_scaling.toml" --out "$work/j$j" --jobs "$j" --quiet
  t1=$(date +%s.%N)
  wall[$j]=$(/usr/bin/python3 -c "print($t1 - $t0)")
  printf 'jobs=%d wall=%.2f s\n' "$j" "${wall[$j]}"
done
printf 'speed-up (jobs 2 vs 1): %.2f\n' "$(/usr/bin/python3 -c "print(${wall[1]} / ${wall[2]})")"
