#!/usr/bin/env bash
# Sweep speed-up on local cores: the same 8-run plan with --jobs 1 and --jobs 2, wall time of each.
# Usage: bench/sweep/scaling.sh [SHIELDS_BIN] [WORKDIR]
# ROUNDS=3 (default) alternates the two that many times and compares the shortest wall time of
# each: on a shared host a slow phase then hits both alike rather than one of them.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
shields=${1:-build/bin/shields}
work=${2:-$(mktemp -d)}
rounds=${ROUNDS:-3}
declare -A best
for ((r = 1; r <= rounds; ++r)); do
  for j in 1 2; do
    rm -rf "$work/j$j"
    t0=$(date +%s.%N)
    "$shields" sweep "$here/plan_scaling.toml" --out "$work/j$j" --jobs "$j" --quiet
    t1=$(date +%s.%N)
    wall=$(/usr/bin/python3 -c "print($t1 - $t0)")
    best[$j]=$(/usr/bin/python3 -c "print(min($wall, ${best[$j]:-1e30}))")
    printf 'round %d jobs=%d wall=%.2f s\n' "$r" "$j" "$wall"
  done
done
printf 'best wall: jobs=1 %.2f s, jobs=2 %.2f s\n' "${best[1]}" "${best[2]}"
printf 'speed-up (jobs 2 vs 1, best of %d): %.2f\n' "$rounds" \
  "$(/usr/bin/python3 -c "print(${best[1]} / ${best[2]})")"
