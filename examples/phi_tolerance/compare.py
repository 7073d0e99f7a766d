#!/usr/bin/python3
"""The exact model against model.phi_tolerance on the same beds (docs/performance.md, "φ only
where it changes"), from the tables of `shields analyze` of each arm (examples/phi_tolerance/run.sh):

    compare.py EXACT_TABLES TOLERANCE_TABLES [--tolerance E]

prints markdown: for protocol B the failure Θ_f (and the mobilisation time t_m) of the ramps
paired by run id, with each arm's mean and standard deviation, the paired mean difference with its
95 % t interval and whether that interval lies inside ±0.01, and the two-sample Kolmogorov-Smirnov
statistic with its asymptotic p-value; for protocol A the stopping times t_s of the runs stopped in
both arms and, per Θ, how many stopped in each; and each arm's Θ_c bracket (boundaries.csv).
Only the standard library is used."""
import argparse
import csv
import math
import os
import statistics
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "protocol_b"))
from compare_permanence import num, t975  # noqa: E402


def rows(tables):
    with open(os.path.join(tables, "runs.csv"), newline="") as f:
        return {r["id"]: r for r in csv.DictReader(f)}


def ks_two_sample(a, b):
    """Two-sample KS statistic D and its asymptotic p-value (Kolmogorov's series with the
    small-sample correction of Stephens, ne = n1 n2 / (n1 + n2))."""
    a, b = sorted(a), sorted(b)
    n1, n2 = len(a), len(b)
    if n1 == 0 or n2 == 0:
        return math.nan, math.nan
    i = j = 0
    d = 0.0
    while i < n1 and j < n2:
        x = min(a[i], b[j])
        while i < n1 and a[i] <= x:
            i += 1
        while j < n2 and b[j] <= x:
            j += 1
        d = max(d, abs(i / n1 - j / n2))
    ne = n1 * n2 / (n1 + n2)
    lam = (math.sqrt(ne) + 0.12 + 0.11 / math.sqrt(ne)) * d
    if lam < 1e-3:
        return d, 1.0
    p = 2 * sum((-1) ** (k - 1) * math.exp(-2 * k * k * lam * lam) for k in range(1, 101))
    return d, min(1.0, max(0.0, p))


def paired(pairs):
    """Mean difference (second − first) and its 95 % t interval."""
    diffs = [b - a for a, b in pairs]
    n = len(diffs)
    if n < 2:
        return math.nan, math.nan, math.nan
    m = statistics.fmean(diffs)
    half = t975(n - 1) * statistics.stdev(diffs) / math.sqrt(n)
    return m, m - half, m + half


def describe(values):
    return (f"{statistics.fmean(values):.4f} ± {statistics.stdev(values):.4f}"
            if len(values) > 1 else "—")


def compare_row(label, pairs, width=None):
    a = [x for x, _ in pairs]
    b = [y for _, y in pairs]
    m, lo, hi = paired(pairs)
    d, p = ks_two_sample(a, b)
    inside = "" if width is None else (" yes" if -width <= lo and hi <= width else " no")
    return (f"| {label} | {len(pairs)} | {describe(a)} | {describe(b)} | {m:+.4f} [{lo:+.4f}, "
            f"{hi:+.4f}]{inside} | {d:.3f} | {p:.3f} |")


def bracket(tables):
    path = os.path.join(tables, "boundaries.csv")
    out = []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            if r["quantity"] == "theta_c":
                out.append(f"{r['system']}: {r['value']} [{r['ci_lo']}, {r['ci_hi']}] "
                           f"({r['method']})")
    return "; ".join(out) or "none"


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("exact")
    p.add_argument("tolerance")
    p.add_argument("--tolerance", dest="value", default="?", help="the tolerance (for the title)")
    a = p.parse_args(argv)
    ex, tol = rows(a.exact), rows(a.tolerance)
    common = [i for i in ex if i in tol]
    if not common:
        sys.exit("compare.py: the two tables share no run ids (not the same plans?)")
    head = ("| quantity | pairs | exact: mean ± sd | tolerance: mean ± sd | paired Δ [95 %] | KS D | "
            "KS p |\n|---|---|---|---|---|---|---|")
    print(f"## model.phi_tolerance = {a.value} against the exact model, same beds\n")
    print(head)
    b_ids = [i for i in common if ex[i]["protocol"] == "B" and tol[i]["protocol"] == "B"]
    failed = [(num(ex[i]["theta_failure"]), num(tol[i]["theta_failure"])) for i in b_ids]
    failed = [(x, y) for x, y in failed if math.isfinite(x) and math.isfinite(y)]
    print(compare_row("B: Θ_f", failed, width=0.01))
    tm = [(num(ex[i]["mobilization_time"]), num(tol[i]["mobilization_time"])) for i in b_ids]
    tm = [(x, y) for x, y in tm if math.isfinite(x) and math.isfinite(y)]
    print(compare_row("B: t_m (τ_s)", tm))
    a_ids = [i for i in common if ex[i]["protocol"] == "A" and num(ex[i]["theta"]) > 0
             and ex[i]["step"] != "settle"]
    ts = [(num(ex[i]["t_stop"]), num(tol[i]["t_stop"])) for i in a_ids
          if ex[i]["status"] == "stopped" and tol[i]["status"] == "stopped"]
    print(compare_row("A: t_s (τ_s), stopped in both", ts))
    print()
    thetas = sorted({num(ex[i]["theta"]) for i in a_ids})
    print("| Θ (protocol A) | runs | stopped: exact | stopped: tolerance | stopped in one arm only |")
    print("|---|---|---|---|---|")
    for th in thetas:
        ids = [i for i in a_ids if num(ex[i]["theta"]) == th]
        se = sum(ex[i]["status"] == "stopped" for i in ids)
        st = sum(tol[i]["status"] == "stopped" for i in ids)
        one = sum((ex[i]["status"] == "stopped") != (tol[i]["status"] == "stopped") for i in ids)
        print(f"| {th:g} | {len(ids)} | {se} | {st} | {one} |")
    print()
    print(f"Θ_c exact: {bracket(a.exact)}  ")
    print(f"Θ_c tolerance: {bracket(a.tolerance)}")
    b_status = [(ex[i]["status"], tol[i]["status"]) for i in b_ids]
    print(f"\nprotocol B runs: {len(b_ids)} pairs, {len(failed)} failed in both, "
          f"{sum(x != y for x, y in b_status)} with a different status")


if __name__ == "__main__":
    main(sys.argv[1:])
