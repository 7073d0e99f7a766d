#!/usr/bin/python3
"""The first mobilising Θ under two mobile criteria on the same beds (docs/protocols.md, "What
mobile measures"): protocol-B sweeps of one plan that differ only in run.mobile_measure (the
study's bed-wide "mean_speed" against the width-local "local_flux"), paired by run id (same
seeds and axes, so the same settled beds), from the tables of `shields analyze` of each.

    compare_criteria.py BED_WIDE_TABLES LOCAL_TABLES

Each is an output folder of `shields analyze` (runs.csv and boundaries.csv) over all of that
criterion's sweeps at once (for instance the medium size sweep with bed_wide_w25.toml's), so
that its family Θ_0 is fitted over all its widths. Prints a markdown table per system
(Γ, W, N): the beds in both, how many mobilised under each, Θ_0 of each (the analysis's per-size
estimate with its 95 % interval, docs/analysis.md §6), the mean first mobilising Θ of each, the
paired mean difference local − bed-wide with its 95 % t interval, the beds whose first mobilising
Θ is lower under the local criterion, and the lowest first mobilising Θ of each; then, per Γ,
each side's family Θ_0 (value or bound, and the method). Only the standard library is used.
Exit status 0; 2 when a table is missing or a paired run has another seed."""
import argparse
import math
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "protocol_b"))
from compare_permanence import InputError, num, paired_delta, read_csv  # noqa: E402


def read_side(folder):
    """Protocol-B runs by id, boundary rows by (system, quantity)."""
    runs = {r["id"]: r for r in read_csv(folder, "runs.csv") if r["protocol"] == "B"}
    bounds = {(r["system"], r["quantity"]): r for r in read_csv(folder, "boundaries.csv")}
    return runs, bounds


def interval(row):
    """"value [lo, hi]" of a boundaries.csv row; a bound or "—" where the value is missing."""
    if row is None:
        return "—"
    v, lo, hi = num(row["value"]), num(row["ci_lo"]), num(row["ci_hi"])
    if math.isfinite(v):
        return f"{v:.3f} [{lo:.3f}, {hi:.3f}]"
    if math.isfinite(hi):
        return f"≤ {hi:.3f}, a bound"
    return "—"


def mean_or_dash(values):
    return f"{statistics.mean(values):.3f}" if values else "—"


def system_row(system, pairs, bed_bounds, loc_bounds):
    fb = [num(b["theta_first_mobile"]) for b, _ in pairs]
    fl = [num(l["theta_first_mobile"]) for _, l in pairs]
    both = [(x, y) for x, y in zip(fb, fl) if math.isfinite(x) and math.isfinite(y)]
    d = [y - x for x, y in both]
    delta = "0 (identical)" if d and all(v == 0 for v in d) else paired_delta(d)
    mb = [x for x in fb if math.isfinite(x)]
    ml = [y for y in fl if math.isfinite(y)]
    b = pairs[0][0]
    lowest = lambda v: f"{min(v):.3f}" if v else "—"
    return (f"| {num(b['gamma']):g} | {num(b['width']):g} | {b['n']} | {len(pairs)} | "
            f"{len(mb)} / {len(ml)} | {interval(bed_bounds.get((system, 'theta_0')))} | "
            f"{interval(loc_bounds.get((system, 'theta_0')))} | {mean_or_dash(mb)} | "
            f"{mean_or_dash(ml)} | {delta} | {sum(1 for x, y in both if y < x)} | "
            f"{lowest(mb)} / {lowest(ml)} |")


def family_rows(bounds):
    out = {}
    for (system, quantity), r in bounds.items():
        if quantity == "theta_0_family":
            out[system] = f"{interval(r)} ({r['method']})"
    return out


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("bed_wide", metavar="BED_WIDE_TABLES")
    p.add_argument("local", metavar="LOCAL_TABLES")
    a = p.parse_args(argv)
    try:
        bed_runs, bed_bounds = read_side(a.bed_wide)
        loc_runs, loc_bounds = read_side(a.local)
        systems = {}
        for rid, lr in loc_runs.items():
            br = bed_runs.get(rid)
            if br is None:
                continue
            if br["seed"] != lr["seed"]:
                raise InputError(f"run {rid} has seed {br['seed']} bed-wide and {lr['seed']} local")
            systems.setdefault(lr["system"], []).append((br, lr))
    except InputError as e:
        print(f"compare_criteria.py: {e}", file=sys.stderr)
        return 2
    print("| Γ | W | N | beds | mobilised bed-wide / local | Θ_0 bed-wide | Θ_0 local | "
          "mean first Θ bed-wide | mean first Θ local | paired Δ local − bed-wide [95 %] | "
          "lower under local | lowest bed-wide / local |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    order = lambda s: (num(systems[s][0][0]["gamma"]), num(systems[s][0][0]["width"]))
    for system in sorted(systems, key=order):
        print(system_row(system, systems[system], bed_bounds, loc_bounds))
    bed_family, loc_family = family_rows(bed_bounds), family_rows(loc_bounds)
    print()
    print("| family | Θ_0 bed-wide | Θ_0 local |")
    print("|---|---|---|")
    for family in sorted(set(bed_family) | set(loc_family)):
        print(f"| {family} | {bed_family.get(family, '—')} | {loc_family.get(family, '—')} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
