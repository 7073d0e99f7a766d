#!/usr/bin/python3
"""The table of protocol B's convergence study (examples/convergence/run.sh, docs/protocols.md).

    table.py OUTDIR SETTING [SETTING ...]

reads OUTDIR/tables/<setting>/{runs,weibull}.csv (written by `shields analyze`) and writes
OUTDIR/convergence.csv and OUTDIR/convergence.md: per setting the protocol-B runs that failed
(permanent motion), the mean, standard deviation and standard error of their Θ_f, and the Weibull
α [95 % interval] with Θ_loc fitted and with Θ_loc = Θ_c.
"""
import csv
import math
import sys
from pathlib import Path


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def num(s):
    try:
        return float(s)
    except (TypeError, ValueError):
        return math.nan


def fmt(x, digits=3):
    return "—" if not math.isfinite(x) else f"{x:.{digits}g}"


def summarise(tables, name):
    runs = [r for r in read(tables / "runs.csv") if r["protocol"] == "B"]
    theta_f = [num(r["theta_failure"]) for r in runs if r["status"] == "failed"]
    theta_f = [x for x in theta_f if math.isfinite(x)]
    n = len(theta_f)
    mean = sum(theta_f) / n if n else math.nan
    sd = math.sqrt(sum((x - mean) ** 2 for x in theta_f) / (n - 1)) if n > 1 else math.nan
    row = {"setting": name, "runs_B": len(runs), "failed": n, "theta_f_mean": mean,
           "theta_f_sd": sd, "theta_f_se": sd / math.sqrt(n) if n > 1 else math.nan}
    for w in read(tables / "weibull.csv"):
        kind = w["location_kind"]
        if kind not in ("fitted", "theta_c"):
            continue
        for col in ("location", "alpha", "alpha_lo", "alpha_hi"):
            row[f"{kind}_{col}"] = num(w[col])
        row[f"{kind}_note"] = w.get("note", "")
    return row


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    out = Path(sys.argv[1])
    rows = [summarise(out / "tables" / name, name) for name in sys.argv[2:]]
    cols = ["setting", "runs_B", "failed", "theta_f_mean", "theta_f_sd", "theta_f_se"]
    for kind in ("fitted", "theta_c"):
        cols += [f"{kind}_{c}" for c in ("location", "alpha", "alpha_lo", "alpha_hi", "note")]
    with open(out / "convergence.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols, restval="")
        w.writeheader()
        w.writerows(rows)
    lines = ["| setting | B runs | failed | mean Θ_f ± se | sd Θ_f | α (fitted Θ_loc) [95 %] | "
             "α (Θ_loc = Θ_c) [95 %] |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        def alpha(kind):
            a = r.get(f"{kind}_alpha", math.nan)
            return (f"{fmt(a)} [{fmt(r.get(f'{kind}_alpha_lo', math.nan))}, "
                    f"{fmt(r.get(f'{kind}_alpha_hi', math.nan))}], Θ_loc "
                    f"{fmt(r.get(f'{kind}_location', math.nan))}")
        lines.append(f"| {r['setting']} | {r['runs_B']} | {r['failed']} | "
                     f"{fmt(r['theta_f_mean'])} ± {fmt(r['theta_f_se'], 2)} | "
                     f"{fmt(r['theta_f_sd'])} | {alpha('fitted')} | {alpha('theta_c')} |")
    (out / "convergence.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
