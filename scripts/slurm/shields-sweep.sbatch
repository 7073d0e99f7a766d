#!/bin/bash
# One sweep plan on Slurm, resumed across time limits: docs/cluster.md.
#
#   sbatch scripts/slurm/shields-sweep.sbatch PLAN.toml OUTDIR [extra `shields sweep` options]
#
# Runs `$SHIELDS_LAUNCH $SHIELDS sweep PLAN --out OUTDIR ...` (default: `mpirun shields`, one rank
# per Slurm task). Slurm sends SIGTERM to this script 5 minutes before the limit (--signal below);
# the script passes it on to the launcher, every run in flight writes its checkpoint, the sweep
# exits with status 3 and the script submits itself again with the same arguments; the next job
# skips every finished run and resumes the others. Outside Slurm (no SLURM_JOB_ID) it runs the same
# way and does not resubmit: that is how tests/sweep/test_slurm_script.cpp checks it with
# SHIELDS_LAUNCH="mpirun --oversubscribe -np 2".
#
# Environment: SHIELDS (the binary, default `shields` on PATH), SHIELDS_LAUNCH (default `mpirun`;
# `srun --mpi=pmix` where Slurm's PMIx is set up), SHIELDS_MAX_JOBS (resubmissions allowed,
# default 20, counted in OUTDIR/slurm-resubmits).
#SBATCH --job-name=shields-sweep
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=32
#SBATCH --cpus-per-task=1
#SBATCH --time=24:00:00
#SBATCH --signal=B:TERM@300
#SBATCH --output=shields-sweep-%j.log
set -uo pipefail

if [ $# -lt 2 ]; then
  echo "usage: sbatch $0 PLAN.toml OUTDIR [shields sweep options]" >&2
  exit 2
fi
plan=$1
out=$2
shift 2
shields=${SHIELDS:-shields}
launch=${SHIELDS_LAUNCH:-mpirun}

interrupted=0
# shellcheck disable=SC2086  # the launcher is a command line with its own options
$launch "$shields" sweep "$plan" --out "$out" --progress-interval 60 "$@" &
pid=$!
trap 'interrupted=1; kill -TERM "$pid" 2>/dev/null || true' TERM INT
status=0
while :; do
  wait "$pid"
  status=$?
  kill -0 "$pid" 2>/dev/null || break  # the launcher has ended (not only the wait, by the trap)
done
echo "shields-sweep: sweep exited with status $status (0 done, 4 some failed, 3 interrupted)" >&2

# Stopped by the time limit (or interrupted): under Slurm, queue the same job again.
if [ "$interrupted" -eq 1 ] || [ "$status" -eq 3 ]; then
  if [ -n "${SLURM_JOB_ID:-}" ]; then
    count_file="$out/slurm-resubmits"
    count=$(cat "$count_file" 2>/dev/null || echo 0)
    if [ "$count" -lt "${SHIELDS_MAX_JOBS:-20}" ]; then
      echo $((count + 1)) > "$count_file"
      # The submitted script's own path ($0 is Slurm's spooled copy on the compute node).
      script=${SHIELDS_SBATCH_SCRIPT:-$(scontrol show job "$SLURM_JOB_ID" -o 2>/dev/null |
        sed -n 's/.*Command=\([^ ]*\).*/\1/p')}
      sbatch "${script:-$0}" "$plan" "$out" "$@"
    else
      echo "shields-sweep: $count resubmissions, not resubmitting (SHIELDS_MAX_JOBS)" >&2
    fi
  fi
  exit 3
fi
exit "$status"
