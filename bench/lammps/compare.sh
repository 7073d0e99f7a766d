#!/bin/bash
# Contact-only throughput, shields against LAMMPS, on the same settled 800-grain bed, one thread
# each, and the full model (shields bench full_static: φ every step) against the same LAMMPS figure,
# and the developed mobile bed (shields bench mobile_developed) against full_static.
#   bench/lammps/compare.sh SHIELDS_BINARY [NSTEPS] [WORKDIR]
# ROUNDS=3 (default) runs LAMMPS, shields contact_only, full_static and mobile_developed in turn that many
# times and compares the best of each: on a shared host slow phases then hit all three alike.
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
rounds=${ROUNDS:-3}
loops=()
for ((r = 1; r <= rounds; ++r)); do
  "$lmp" -in "$here/${LAMMPS_INPUT:-in.contact_only}" -var data "$work/bed.data" -var nsteps "$nsteps" \
    -log "$work/log.lammps" -screen none
  loop=$(grep -E '^Loop time of' "$work/log.lammps" | tail -1)
  [ -n "$loop" ] || { echo "compare.sh: no 'Loop time' line in $work/log.lammps" >&2; exit 1; }
  loops+=("$loop")
  "$shields" bench --json --case contact_only > "$work/contact_$r.json"
  "$shields" bench --json --case full_static > "$work/full_$r.json"
  "$shields" bench --json --case mobile_developed > "$work/developed_$r.json"
done

/usr/bin/python3 - "$work" "$rounds" "${loops[@]}" <<'PY'
import json, re, sys
work, rounds, loops = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
lmp = []
for loop in loops:
    m = re.match(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", loop)
    if not m:
        sys.exit(f"cannot parse: {loop}")
    t, steps, atoms = float(m[1]), int(m[3]), int(m[4])
    lmp.append(atoms * steps / t)
def rates(kind):
    return [json.load(open(f"{work}/{kind}_{r}.json"))["cases"][0]["particle_steps_per_second"]
            for r in range(1, rounds + 1)]
contact, full, developed = rates("contact"), rates("full"), rates("developed")
fmt = lambda v: " ".join(f"{x:.3e}" for x in v)
print(f"rounds {rounds}, {atoms} atoms, {steps} LAMMPS steps per round (particle-steps/s, wall)")
print(f"LAMMPS contact-only  : {fmt(lmp)}  best {max(lmp):.4e}")
print(f"shields contact_only : {fmt(contact)}  best {max(contact):.4e}")
print(f"shields full_static  : {fmt(full)}  best {max(full):.4e}")
print(f"shields mobile_developed: {fmt(developed)}  best {max(developed):.4e}")
rc = [c / l for c, l in zip(contact, lmp)]
rf = [f / l for f, l in zip(full, lmp)]
print(f"per round contact_only / LAMMPS: {' '.join(f'{x:.2f}' for x in rc)}")
print(f"per round full_static / LAMMPS : {' '.join(f'{x:.2f}' for x in rf)}")
print(f"ratio contact_only / LAMMPS (best): {max(contact) / max(lmp):.2f}   (target >= 4)")
print(f"ratio full_static / LAMMPS (best) : {max(full) / max(lmp):.2f}   (target >= 2)")
print(f"ratio mobile_developed / full_static (best): {max(developed) / max(full):.2f}   (target >= 0.9)")
PY
