#!/usr/bin/python3
"""Convert a shields state CSV (final_state.csv) into a LAMMPS data file for atom_style sphere.

Columns of the CSV: id,species,diameter,x,y,vx,vy; comment lines '# width = W' give the period.
Atom types: 1 small, 2 large. LAMMPS computes a sphere's mass from its density with the 3-D formula
m = density * (4/3) pi (d/2)^3 even in 2-D, so the density is chosen per atom as 6 / (pi d) to give
the shields disk mass m = d^2 (units m_s, D_s).

usage: make_data.py final_state.csv out.data
"""
import math
import sys


def main(argv):
    if len(argv) != 3:
        sys.exit("usage: make_data.py final_state.csv out.data")
    width = None
    rows = []
    header = None
    with open(argv[1]) as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            if line.startswith("#"):
                parts = line[1:].split("=")
                if len(parts) == 2 and parts[0].strip() == "width":
                    width = float(parts[1])
                continue
            cells = line.split(",")
            if header is None:
                header = cells
                continue
            rows.append(dict(zip(header, cells)))
    if width is None:
        sys.exit(f"{argv[1]}: no '# width = W' line")
    ymax = max(float(r["y"]) for r in rows)
    with open(argv[2], "w") as out:
        out.write(f"LAMMPS data file from {argv[1]} (shields state, {len(rows)} grains)\n\n")
        out.write(f"{len(rows)} atoms\n2 atom types\n\n")
        out.write(f"0 {width:.17g} xlo xhi\n")
        # Grains may be thrown high; the y boundary is shrink-wrapped (boundary p fm p) above.
        out.write(f"0 {ymax + 5.0:.17g} ylo yhi\n")
        out.write("-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n")
        for k, r in enumerate(rows, start=1):
            d = float(r["diameter"])
            t = 2 if r["species"] in ("large", "1") else 1
            density = 6.0 / (math.pi * d)
            x = float(r["x"]) % width
            out.write(f"{k} {t} {d:.17g} {density:.17g} {x:.17g} {float(r['y']):.17g} 0\n")
        out.write("\nVelocities\n\n")
        for k, r in enumerate(rows, start=1):
            out.write(f"{k} {float(r['vx']):.17g} {float(r['vy']):.17g} 0 0 0 0\n")


if __name__ == "__main__":
    main(sys.argv)
