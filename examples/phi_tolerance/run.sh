#!/bin/bash
# φ only where it changes: the statistics of the exact model and of model.phi_tolerance on the
# same beds (docs/performance.md, "φ only where it changes"):
#
#   examples/phi_tolerance/run.sh OUTDIR [--tolerance E] [--jobs N] [--dry-run]
#
# writes OUTDIR/plans/{exact,tolerance}_{onset,cessation}.toml from onset.toml and cessation.toml
# (the tolerance copies with model.phi_tolerance = E, default 0.001), prints their cost estimate
# (`shields plan --cost`); with --dry-run stops there. Otherwise runs the four sweeps (`shields
# sweep`, resumable: run the same command again), analyses each pair of onset and cessation
# sweeps together (`shields analyze`) into OUTDIR/tables/{exact,tolerance}, and writes
# OUTDIR/comparison.md (compare.py): Θ_f of the ramps and t_s of the cessation runs, paired by
# run id, with two-sample KS tests and the mean differences' 95 % intervals, and the Θ_c brackets.
# SHIELDS names the binary (default: build/bin/shields of this tree, else `shields` on PATH).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
if [ $# -lt 1 ]; then
  echo "usage: $0 OUTDIR [--tolerance E] [--jobs N] [--dry-run]" >&2
  exit 2
fi
out=$1
shift
tolerance=0.001
jobs=()
dry=0
while [ $# -gt 0 ]; do
  case $1 in
    --tolerance) tolerance=$2; shift 2 ;;
    --jobs) jobs=(--jobs "$2"); shift 2 ;;
    --dry-run) dry=1; shift ;;
    *) echo "$0: unknown option $1" >&2; exit 2 ;;
  esac
done
shields=${SHIELDS:-$here/../../build/bin/shields}
[ -x "$shields" ] || shields=shields
mkdir -p "$out/plans" "$out/sweeps" "$out/tables"
plans=()
for arm in exact tolerance; do
  for kind in onset cessation; do
    plan="$out/plans/${arm}_$kind.toml"
    value=0.0
    [ "$arm" = tolerance ] && value=$tolerance
    sed -e "s/^phi_tolerance = .*/phi_tolerance = $value/" \
        -e "s/^name = \"phi-tolerance-$kind\"/name = \"phi-tolerance-$kind-$arm\"/" \
        "$here/$kind.toml" > "$plan.new"
    # Keep the existing plan file when nothing changed (a resumed study).
    if [ -f "$plan" ] && cmp -s "$plan" "$plan.new"; then rm "$plan.new"; else mv "$plan.new" "$plan"; fi
    plans+=("$plan")
  done
done
"$shields" plan --cost "${plans[@]}"
[ "$dry" = 1 ] && exit 0
for plan in "${plans[@]}"; do
  name=$(basename "$plan" .toml)
  "$shields" sweep "$plan" --out "$out/sweeps/$name" "${jobs[@]}" --quiet
done
for arm in exact tolerance; do
  "$shields" analyze "$out/sweeps/${arm}_onset" "$out/sweeps/${arm}_cessation" \
    --out "$out/tables/$arm" --force --quiet --n-boot 200
done
/usr/bin/python3 "$here/compare.py" "$out/tables/exact" "$out/tables/tolerance" \
  --tolerance "$tolerance" | tee "$out/comparison.md"
