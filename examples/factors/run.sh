#!/bin/bash
# The factor study in one command (docs/factors.md): the study's model, + friction,
# + fluctuations and + both, on the same beds, protocol A and B, then the second stage that
# resolves Θ_c to 0.01, the tables and the figure.
#
#   examples/factors/run.sh OUTDIR [--jobs N] [--dry-run] [--plans DIR] [--step S]
#
# 1. prints the first stage's cost (`shields plan --cost` of cessation.toml and onset.toml); with
#    --dry-run stops there;
# 2. sweeps them into OUTDIR/cessation and OUTDIR/onset;
# 3. analyses both into OUTDIR/tables1 and writes OUTDIR/refine.toml (refine.py: the Θ values
#    S apart (default 0.01) inside each arm's Θ_c interval, on the same seeds; kept once written), prints its
#    cost and sweeps it into OUTDIR/refine (skipped where no interval holds an untried Θ);
# 4. analyses all three into OUTDIR/tables and writes OUTDIR/factors.{csv,md,png,pdf}
#    (python/figures/factors.py).
# Resumable: the same command again continues every sweep where it stopped. Run it niced beside
# other work (nice -n 19 examples/factors/run.sh ...). --plans DIR takes cessation.toml and
# onset.toml from DIR instead (the test's small plans). SHIELDS names the binary (default:
# build/bin/shields of this tree, else `shields` on PATH).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
if [ $# -lt 1 ]; then
  echo "usage: $0 OUTDIR [--jobs N] [--dry-run] [--plans DIR] [--step S]" >&2
  exit 2
fi
out=$1
shift
jobs=()
dry=0
plans=$here
step=0.01
while [ $# -gt 0 ]; do
  case $1 in
    --jobs) jobs=(--jobs "$2"); shift 2 ;;
    --dry-run) dry=1; shift ;;
    --plans) plans=$2; shift 2 ;;
    --step) step=$2; shift 2 ;;
    *) echo "$0: unknown option $1" >&2; exit 2 ;;
  esac
done
for kind in cessation onset; do
  [ -f "$plans/$kind.toml" ] || { echo "$0: no plan $plans/$kind.toml" >&2; exit 2; }
done
shields=${SHIELDS:-$here/../../build/bin/shields}
[ -x "$shields" ] || shields=shields
"$shields" plan --cost "$plans/cessation.toml" "$plans/onset.toml"
[ "$dry" = 1 ] && exit 0
mkdir -p "$out"
for kind in cessation onset; do
  "$shields" sweep "$plans/$kind.toml" --out "$out/$kind" "${jobs[@]}" --quiet
done
"$shields" analyze "$out/cessation" "$out/onset" --out "$out/tables1" --force --quiet
if [ ! -f "$out/refine.toml" ]; then
  /usr/bin/python3 "$here/refine.py" "$out/tables1" --base "$plans/cessation.toml" \
    --out "$out/refine.toml" --step "$step"
fi
sweeps=("$out/cessation" "$out/onset")
if [ -f "$out/refine.toml" ]; then
  "$shields" plan --cost "$out/refine.toml"
  "$shields" sweep "$out/refine.toml" --out "$out/refine" "${jobs[@]}" --quiet
  sweeps+=("$out/refine")
fi
"$shields" analyze "${sweeps[@]}" --out "$out/tables" --force --quiet
/usr/bin/python3 "$here/../../python/figures/factors.py" --tables "$out/tables" --out "$out"
