#!/usr/bin/env bash
# Wall time of the whole chain at the smoke scale (sweeps, analysis, figures; docs/performance.md):
#   bench/reproduce/smoke.sh [SHIELDS=build/bin/shields] [ROUNDS=1] [JOBS=2]
# prints each round's seconds and the best. The smoke scale is sized to take well under three
# minutes on 2 cores; tests/analysis/test_reproduce_smoke.cpp checks what it writes, not how fast.
set -euo pipefail
shields=$(realpath "${1:-build/bin/shields}")
rounds=${2:-1}
jobs=${3:-2}
src=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
best=
for ((r = 1; r <= rounds; ++r)); do
  rm -rf "$work/out"
  t0=$(date +%s.%N)
  (cd "$src" && "$shields" reproduce all --scale smoke --out "$work/out" --jobs "$jobs" --quiet \
     --python /usr/bin/python3 --plans "$src/examples/reproduce" > "$work/log" 2>&1) ||
    { cat "$work/log"; exit 1; }
  s=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
  echo "round $r: $s s"
  best=$(awk -v a="${best:-1e99}" -v b="$s" 'BEGIN { print (b < a) ? b : a }')
done
echo "best $best s (reproduce all --scale smoke, --jobs $jobs)"
