#!/usr/bin/python3
"""Protocol B under two permanence rules on the same beds (docs/protocols.md, Permanence): two
sweeps of one plan that differ only in the rule (for instance the early verdict run.t_hold_max =
50 against the horizon rule), paired by run id (same seeds, so the same beds, identical until the
early verdict), from the runs.csv of `shields analyze` of each.

    compare_permanence.py EARLY/runs.csv HORIZON/runs.csv [--gamma G]

prints a markdown table per system: the beds in both, how many early failures came back to rest
under the horizon rule (Θ_f higher), the mean Θ_f of each with the paired mean difference and its
95 % t interval, how many Θ_f lie below a given Θ_c (--theta-c), and the mobilisation times
(median, and the paired median ratio). Only the standard library is used."""
import argparse
import csv
import math
import statistics
import sys
from pathlib import Path


class InputError(Exception):
    """Bad input of the comparison scripts beside this one (a table that cannot be read)."""


def read_csv(folder, name):
    """The rows of FOLDER/NAME as dicts; InputError naming the file when it cannot be read."""
    path = Path(folder) / name
    try:
        with open(path, newline="", encoding="utf-8") as f:
            return list(csv.DictReader(f))
    except OSError as e:
        raise InputError(f"cannot read {path}: {e.strerror}")


def read(path):
    with open(path, newline="") as f:
        return {r["id"]: r for r in csv.DictReader(f) if r["protocol"] == "B"}


def num(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


T975 = {1: 12.71, 2: 4.30, 3: 3.18, 4: 2.78, 5: 2.57, 6: 2.45, 7: 2.36, 8: 2.31, 9: 2.26,
        10: 2.23, 12: 2.18, 15: 2.13, 19: 2.09, 20: 2.09, 25: 2.06, 30: 2.04, 40: 2.02}


def t975(dof):
    keys = sorted(k for k in T975 if k <= dof)
    return T975[keys[-1]] if keys else math.inf


def paired_delta(d):
    """The mean of paired differences with its 95 % Student t interval, "—" below two pairs."""
    if len(d) < 2:
        return "—"
    m = statistics.mean(d)
    half = t975(len(d) - 1) * statistics.stdev(d) / math.sqrt(len(d))
    return f"{m:+.4f} [{m - half:+.4f}, {m + half:+.4f}]"


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("early")
    p.add_argument("horizon")
    p.add_argument("--gamma", type=float)
    p.add_argument("--theta-c", type=float, help="count the Θ_f below this Θ_c")
    a = p.parse_args(argv)
    early, horizon = read(a.early), read(a.horizon)
    systems = {}
    for rid, e in early.items():
        h = horizon.get(rid)
        if h is None or (a.gamma is not None and abs(num(e["gamma"]) - a.gamma) > 1e-12):
            continue
        systems.setdefault((e["gamma"], e["width"], e["n"]), []).append((e, h))
    print("| system | beds | early failed | horizon failed | came back to rest | mean Θ_f early | "
          "mean Θ_f horizon | paired Δ [95 %] | Θ_f < Θ_c early / horizon | median t_m early | "
          "median t_m horizon | median t_m ratio |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for (g, w, n), pairs in sorted(systems.items()):
        fe = [num(e["theta_failure"]) for e, _ in pairs]
        fh = [num(h["theta_failure"]) for _, h in pairs]
        both = [(x, y) for x, y in zip(fe, fh) if math.isfinite(x) and math.isfinite(y)]
        back = sum(1 for x, y in both if y > x)
        delta = paired_delta([y - x for x, y in both])
        below = "—"
        if a.theta_c is not None:
            below = (f"{sum(1 for x in fe if x < a.theta_c)} / "
                     f"{sum(1 for y in fh if y < a.theta_c)}")
        te = [num(e["mobilization_time"]) for e, _ in pairs]
        th = [num(h["mobilization_time"]) for _, h in pairs]
        ratio = [y / x for x, y in zip(te, th) if math.isfinite(x) and math.isfinite(y) and x > 0]
        med = lambda v: f"{statistics.median(v):.3g}" if v else "—"
        print(f"| G{g} W{w} N{n} | {len(pairs)} | {sum(map(math.isfinite, fe))} | "
              f"{sum(map(math.isfinite, fh))} | {back} | "
              f"{statistics.mean([x for x in fe if math.isfinite(x)]):.4f} | "
              f"{statistics.mean([y for y in fh if math.isfinite(y)]):.4f} | {delta} | {below} | "
              f"{med([x for x in te if math.isfinite(x)])} | {med([y for y in th if math.isfinite(y)])} | "
              f"{med(ratio)} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
