#!/usr/bin/python3
"""Temporary motion below Θ_c, per bed size: whether protocol B mobilises beds below the
cessation threshold of protocol A, and how that changes with the width (docs/reproduction.md,
medium; docs/analysis.md §1c: Θ_0 at low and high Re_p).

    below_theta_c.py TABLES

TABLES is the output of `shields analyze` over the onset, cessation and size sweeps. For every
protocol-B system whose (Γ, b) has a Θ_c from protocol A (boundaries.csv, quantity theta_c), a
markdown row: the width and N, the runs that mobilised, how many first mobilised below Θ_c's
interval (below its lower end: below Θ_c whatever its value in the interval), how many below its
value, and the lowest first-mobilising Θ. Only the standard library is used. Exit status 0;
2 when a table is missing."""
import csv
import math
import sys
from pathlib import Path


def read(tables, name):
    try:
        with open(Path(tables) / name, newline="", encoding="utf-8") as f:
            return list(csv.DictReader(f))
    except OSError as e:
        print(f"below_theta_c.py: cannot read {Path(tables) / name}: {e.strerror}", file=sys.stderr)
        sys.exit(2)


def num(s):
    try:
        return float(s)
    except (TypeError, ValueError):
        return math.nan


def main(argv):
    if len(argv) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    theta_c = {}
    for r in read(argv[0], "boundaries.csv"):
        if r["quantity"] == "theta_c" and not math.isnan(num(r["value"])):
            theta_c[(num(r["gamma"]), r["b"])] = (num(r["value"]), num(r["ci_lo"]), num(r["ci_hi"]))
    systems = {}
    for r in read(argv[0], "runs.csv"):
        if r["protocol"] != "B" or (num(r["gamma"]), r["b"]) not in theta_c:
            continue
        systems.setdefault((num(r["gamma"]), r["b"], num(r["width"]), r["n"]), []).append(
            num(r["theta_first_mobile"]))
    print("| Γ | b | W | N | Θ_c [95 %] | B runs | mobilised | first below Θ_c's interval | "
          "first below Θ_c | lowest first-mobilising Θ |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for (gamma, b, width, n), firsts in sorted(systems.items()):
        c, lo, hi = theta_c[(gamma, b)]
        moved = [t for t in firsts if not math.isnan(t)]
        low = min(moved) if moved else math.nan
        print(f"| {gamma:g} | {b} | {width:g} | {n} | {c:.3g} [{lo:.3g}, {hi:.3g}] | {len(firsts)} | "
              f"{len(moved)} | {sum(t < lo for t in moved)} | {sum(t < c for t in moved)} | "
              f"{low:.3g} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
