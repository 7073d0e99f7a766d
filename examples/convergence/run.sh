#!/bin/bash
# Protocol B's convergence study (docs/protocols.md, "Convergence"):
#
#   examples/convergence/run.sh OUTDIR [--jobs N] [--replicas R] [--dry-run]
#
# writes OUTDIR/plans/<setting>.toml from protocol_b.toml for the reference setting and for
# ramp_fraction, check_window and t_hold_max each halved and doubled; prints their cost estimate
# (`shields plan --cost`); with --dry-run stops there. Otherwise runs cessation.toml and every
# setting (`shields sweep`, resumable: run the same command again), analyses each setting with
# the cessation sweep (`shields analyze`, Θ_loc = Θ_c of that sweep) into OUTDIR/tables/<setting>,
# and writes OUTDIR/convergence.csv and .md (examples/convergence/table.py): per setting the number
# of Θ_f samples, their mean, standard deviation and standard error, and the Weibull α with its
# 95 % interval for the fitted location and for Θ_loc = Θ_c.
# --replicas R replaces the plans' 100 replicas (a reduced-scale run; say so with its numbers).
# SHIELDS names the binary (default: build/bin/shields of this tree, else `shields` on PATH).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
if [ $# -lt 1 ]; then
  echo "usage: $0 OUTDIR [--jobs N] [--replicas R] [--dry-run]" >&2
  exit 2
fi
out=$1
shift
jobs=()
replicas=""
dry=0
while [ $# -gt 0 ]; do
  case $1 in
    --jobs) jobs=(--jobs "$2"); shift 2 ;;
    --replicas) replicas=$2; shift 2 ;;
    --dry-run) dry=1; shift ;;
    *) echo "$0: unknown option $1" >&2; exit 2 ;;
  esac
done
shields=${SHIELDS:-$here/../../build/bin/shields}
[ -x "$shields" ] || shields=shields

# setting name -> "key value" (empty: the reference)
settings=("reference:" "ramp_half:ramp_fraction 0.005" "ramp_double:ramp_fraction 0.02"
          "window_half:check_window 0.5" "window_double:check_window 2.0"
          "hold_half:t_hold_max 100.0" "hold_double:t_hold_max 400.0")
mkdir -p "$out/plans" "$out/sweeps" "$out/tables"
names=()
for s in "${settings[@]}"; do
  name=${s%%:*}
  change=${s#*:}
  plan="$out/plans/$name.toml"
  sed_args=(-e "s/^name = \"convergence-b\"/name = \"convergence-b-$name\"/")
  if [ -n "$change" ]; then
    key=${change% *}
    value=${change#* }
    sed_args+=(-e "s/^$key = .*/$key = $value/")
  fi
  [ -n "$replicas" ] && sed_args+=(-e "s/^replicas = .*/replicas = $replicas/")
  sed "${sed_args[@]}" "$here/protocol_b.toml" > "$plan.new"
  # Keep the existing plan file when nothing changed (a resumed study).
  if [ -f "$plan" ] && cmp -s "$plan" "$plan.new"; then rm "$plan.new"; else mv "$plan.new" "$plan"; fi
  names+=("$name")
done
cessation="$out/plans/cessation.toml"
if [ -n "$replicas" ] && [ "$replicas" -lt 4 ]; then
  sed "s/^replicas = .*/replicas = $replicas/" "$here/cessation.toml" > "$cessation"
else
  cp "$here/cessation.toml" "$cessation"
fi

plans=("$cessation")
for n in "${names[@]}"; do plans+=("$out/plans/$n.toml"); done
"$shields" plan --cost "${plans[@]}" --cores 2
[ "$dry" -eq 1 ] && exit 0

"$shields" sweep "$cessation" --out "$out/sweeps/cessation" "${jobs[@]}"
for n in "${names[@]}"; do
  "$shields" sweep "$out/plans/$n.toml" --out "$out/sweeps/$n" "${jobs[@]}" || [ $? -eq 4 ]
  "$shields" analyze "$out/sweeps/$n" "$out/sweeps/cessation" --out "$out/tables/$n" --force --quiet
done
/usr/bin/python3 "$here/table.py" "$out" "${names[@]}"
