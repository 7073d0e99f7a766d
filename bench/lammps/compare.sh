#!/bin/bash
# Contact-only throughput, shields against LAMMPS, on the same settled 800-grain bed, one thread each.
#   bench/lammps/compare.sh SHIELDS_BINARY [NSTEPS] [WORKDIR]
# LAMMPS_INPUT=in.contact_only_granhooke picks the gran/hooke variant (default in.contact_only).
# Builds nothing. Needs `lmp` (or lmp_serial) on PATH and /usr/bin/python3.
# Prints particle-steps per second (wall and CPU) of both and the ratio shields / LAMMPS.
set -euo pipefail
if [ $# -lt 1 ]; then
  echo "usage: $0 SHIELDS_BINARY [NSTEPS=20000] [WORKDIR=mktemp]" >&2
  exit 2
fi
shields=$(realpath "$1")
nsteps=${2:-20000}
here=$(cd "$(dirname "$0")" && pwd)
work=${3:-$(mktemp -d -t shields-lammps.XXXXXX)}
mkdir -p "$work"
lmp=$(command -v lmp_serial || command -v lmp || true)
[ -n "$lmp" ] || { echo "compare.sh: no lmp or lmp_serial on PATH" >&2; exit 2; }
export OMP_NUM_THREADS=1

echo "work directory: $work" >&2
# (a) the bed
rm -rf "$work/settle"
"$shields" run "$here/settle.toml" --out "$work/settle" --quiet
# (b) the data file
/usr/bin/python3 "$here/make_data.py" "$work/settle/final_state.csv" "$work/bed.data"
# (c) LAMMPS
"$lmp" -in "$here/${LAMMPS_INPUT:-in.contact_only}" -var data "$work/bed.data" -var nsteps "$nsteps" \
  -log "$work/log.lammps" -screen none
loop=$(grep -E '^Loop time of' "$work/log.lammps" | tail -1)
[ -n "$loop" ] || { echo "compare.sh: no 'Loop time' line in $work/log.lammps" >&2; exit 1; }
cpu_pct=$(grep -E '% CPU use' "$work/log.lammps" | tail -1 | awk '{print $1}' | tr -d '%' || true)
# (d) shields
"$shields" bench --json --case contact_only > "$work/shields_bench.json"

/usr/bin/python3 - "$loop" "${cpu_pct:-100}" "$work/shields_bench.json" <<'PY'
import json, re, sys
loop, cpu_pct, path = sys.argv[1], float(sys.argv[2]), sys.argv[3]
m = re.match(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", loop)
if not m:
    sys.exit(f"cannot parse: {loop}")
t, procs, steps, atoms = float(m[1]), int(m[2]), int(m[3]), int(m[4])
lmp_wall = atoms * steps / t
lmp_cpu = atoms * steps / (t * cpu_pct / 100.0)
case = json.load(open(path))["cases"][0]
sh_wall = case["particle_steps_per_second"]
sh_cpu = case.get("particle_steps_per_cpu_second", float("nan"))
print(f"LAMMPS : {atoms} atoms, {steps} steps in {t:.3f} s on {procs} proc ({cpu_pct:.1f}% CPU)")
print(f"LAMMPS  particle-steps/s: wall {lmp_wall:.4e}   cpu {lmp_cpu:.4e}")
print(f"shields particle-steps/s: wall {sh_wall:.4e}   cpu {sh_cpu:.4e}")
print(f"ratio shields/LAMMPS    : wall {sh_wall / lmp_wall:.3f}   cpu {sh_cpu / lmp_cpu:.3f}")
PY
