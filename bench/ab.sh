#!/usr/bin/env bash
# Interleaved best-of timing of several commands on a noisy machine (docs/performance.md).
# Each command must print a last line whose second field is a rate (bench_step's "best R ...").
#   bench/ab.sh ROUNDS "name|command" ["name|command" ...]
# runs every command once per round, in turn, and prints each name with its best rate: slow
# phases of a shared host then hit every variant alike instead of one of them.
set -euo pipefail
rounds=$1
shift
declare -A best
for ((r = 1; r <= rounds; ++r)); do
  for spec in "$@"; do
    name=${spec%%|*}
    cmd=${spec#*|}
    v=$(eval "$cmd" 2>/dev/null | tail -1 | awk '{print $2}')
    best[$name]=$(awk -v a="${best[$name]:-0}" -v b="$v" 'BEGIN { print (b + 0 > a + 0) ? b : a }')
  done
done
for spec in "$@"; do
  name=${spec%%|*}
  printf '%-12s %s\n' "$name" "${best[$name]}"
done
