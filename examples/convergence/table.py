#!/usr/bin/python3
"""The table of protocol B's convergence study (examples/convergence/run.sh, docs/protocols.md).

    table.py OUTDIR SETTING [SETTING ...]

reads OUTDIR/tables/<setting>/{runs,weibull}.csv (written by `shields analyze`) and writes
OUTDIR/convergence.csv and OUTDIR/convergence.md: per setting the protocol-B runs that failed
(permanent motion), the mean, standard deviation and standard error of their Θ_f, and the Weibull
α [95 % interval] with Θ_loc fitted and with Θ_loc = Θ_c. Every setting ramps the same settled
beds (replica r is the same bed in every setting), so each later setting is also compared with the
first (the reference) pair by pair: the mean of Θ_f(setting) − Θ_f(reference) over the replicas
that failed in both, with its 95 % t interval, and the change of the standard deviation of Θ_f
with a 95 % interval from a paired bootstrap (2000 resamples of the pairs, fixed seed).
"""
import csv
import math
import random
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


def t_quantile(p, dof):
    """Student's t quantile (Cornish-Fisher expansion about the normal; |error| < 1e-4 for dof >= 10)."""
    lo, hi = -10.0, 10.0
    for _ in range(100):  # the normal quantile by bisection on erf
        mid = 0.5 * (lo + hi)
        if 0.5 * (1 + math.erf(mid / math.sqrt(2))) < p:
            lo = mid
        else:
            hi = mid
    z = 0.5 * (lo + hi)
    return (z + (z ** 3 + z) / (4 * dof) + (5 * z ** 5 + 16 * z ** 3 + 3 * z) / (96 * dof ** 2)
            + (3 * z ** 7 + 19 * z ** 5 + 17 * z ** 3 - 15 * z) / (384 * dof ** 3))


def sd_of(xs):
    m = sum(xs) / len(xs)
    return math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1))


def failures(tables):
    """Θ_f of the protocol-B runs that failed, by replica."""
    out = {}
    for r in read(tables / "runs.csv"):
        if r["protocol"] == "B" and r["status"] == "failed" and math.isfinite(num(r["theta_failure"])):
            out[int(r["replica"])] = num(r["theta_failure"])
    return out


def paired(setting, reference):
    """Paired changes against the reference: mean of the differences (t interval) and of the sd
    (bootstrap interval), over the replicas that failed in both."""
    keys = sorted(set(setting) & set(reference))
    row = {"n_pairs": len(keys)}
    if len(keys) < 3:
        return row
    d = [setting[k] - reference[k] for k in keys]
    m, se = sum(d) / len(d), sd_of(d) / math.sqrt(len(d))
    q = t_quantile(0.975, len(d) - 1)
    row.update(d_mean=m, d_mean_lo=m - q * se, d_mean_hi=m + q * se)
    a, b = [setting[k] for k in keys], [reference[k] for k in keys]
    rng = random.Random(2024)
    boot = []
    for _ in range(2000):
        idx = [rng.randrange(len(keys)) for _ in keys]
        boot.append(sd_of([a[i] for i in idx]) - sd_of([b[i] for i in idx]))
    boot.sort()
    row.update(d_sd=sd_of(a) - sd_of(b), d_sd_lo=boot[49], d_sd_hi=boot[1949])
    return row


def summarise(tables, name):
    runs = [r for r in read(tables / "runs.csv") if r["protocol"] == "B"]
    theta_f = list(failures(tables).values())
    n = len(theta_f)
    mean = sum(theta_f) / n if n else math.nan
    sd = sd_of(theta_f) if n > 1 else math.nan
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
    reference = failures(out / "tables" / sys.argv[2])
    for name, r in zip(sys.argv[3:], rows[1:]):
        r.update(paired(failures(out / "tables" / name), reference))
    cols = ["setting", "runs_B", "failed", "theta_f_mean", "theta_f_sd", "theta_f_se", "n_pairs",
            "d_mean", "d_mean_lo", "d_mean_hi", "d_sd", "d_sd_lo", "d_sd_hi"]
    for kind in ("fitted", "theta_c"):
        cols += [f"{kind}_{c}" for c in ("location", "alpha", "alpha_lo", "alpha_hi", "note")]
    with open(out / "convergence.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols, restval="")
        w.writeheader()
        w.writerows(rows)
    lines = ["| setting | B runs | failed | mean Θ_f ± se | sd Θ_f | paired Δ mean [95 %] | "
             "paired Δ sd [95 %] | α (fitted Θ_loc) [95 %] | α (Θ_loc = Θ_c) [95 %] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        def alpha(kind):
            a = r.get(f"{kind}_alpha", math.nan)
            return (f"{fmt(a)} [{fmt(r.get(f'{kind}_alpha_lo', math.nan))}, "
                    f"{fmt(r.get(f'{kind}_alpha_hi', math.nan))}], Θ_loc "
                    f"{fmt(r.get(f'{kind}_location', math.nan))}")
        def change(q):
            if f"d_{q}" not in r:
                return "—" if "n_pairs" not in r else f"— ({r['n_pairs']} pairs)"
            return (f"{r[f'd_{q}']:+.3f} [{r[f'd_{q}_lo']:+.3f}, {r[f'd_{q}_hi']:+.3f}]"
                    + (f" ({r['n_pairs']} pairs)" if q == "mean" else ""))
        lines.append(f"| {r['setting']} | {r['runs_B']} | {r['failed']} | "
                     f"{fmt(r['theta_f_mean'])} ± {fmt(r['theta_f_se'], 2)} | "
                     f"{fmt(r['theta_f_sd'])} | {change('mean')} | {change('sd')} | "
                     f"{alpha('fitted')} | {alpha('theta_c')} |")
    (out / "convergence.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
