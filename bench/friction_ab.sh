#!/usr/bin/env bash
# Friction against the frictionless full model, and a frictionless build against another
# (docs/performance.md "Friction"): interleaved best-of rounds of `shields bench` cases.
#   bench/friction_ab.sh ROUNDS NEW_SHIELDS [OLD_SHIELDS]
# prints the best rate of full_static, full_mobile, friction_static and friction_mobile for NEW,
# and of full_static and full_mobile for OLD when given (the build before a change).
set -euo pipefail
rounds=$1
new=$2
old=${3:-}
here=$(cd "$(dirname "$0")" && pwd)
rate='| tail -1 | awk '"'"'{print "best", $(NF-1)}'"'"
specs=()
for c in full_static full_mobile; do
  [[ -n $old ]] && specs+=("old_${c}|$old bench --case $c $rate")
  specs+=("${c}|$new bench --case $c $rate")
done
for c in friction_static friction_mobile; do specs+=("${c}|$new bench --case $c $rate"); done
"$here/ab.sh" "$rounds" "${specs[@]}"
