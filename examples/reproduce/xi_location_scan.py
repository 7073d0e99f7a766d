#!/usr/bin/python3
"""How the finite-size length ξ of one (Γ, b) family depends on the Weibull location.

`shields analyze` fits ξ at one location per family (Θ_c where it lies below every Θ_f, else
Θ_0: docs/analysis.md, "Finite size"). This script repeats that fit at locations you give, from
a reproduce DIR's tables, so that one can see whether ξ is resolved at any plausible location:

    /usr/bin/python3 examples/reproduce/xi_location_scan.py medium/tables --gamma 0.25 \\
        --locations 0.158,0.30,0.35,0.375,0.39

For each location: α of every width by maximum likelihood with that location (runs.csv,
protocol B, the failed runs' theta_failure), their sample-size-weighted mean, then χ²(ξ) of
Θ̄_f − Θ_loc = C (W_eff H_eff / D²)^(−1/α), W_eff = W (1 − exp(−W/ξ)), with C at its weighted
least squares for each ξ (effective_size.csv: H_eff, Θ̄_f and its standard error per width), on
the grid and with the interval rule of fit_finite_size: every ξ whose χ² is within
(q · s)² of the least, s² = max(1, χ²/dof), q the t quantile (dof) when χ²/dof > 1, else the
normal one (95 % only). An interval reaching the grid's smallest ξ is an upper bound.
"""
import argparse
import csv
import math
import sys
from pathlib import Path

import numpy as np

# Two-sided 95 % quantiles of Student's t, dof 1 ... 30 (beyond: the normal 1.96).
T975 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179,
        2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
        2.060, 2.056, 2.052, 2.048, 2.045, 2.042]


def weibull_shape(z):
    """Maximum-likelihood shape α of a two-parameter Weibull sample z > 0 (bisection on the
    score Σ z^α ln z / Σ z^α − 1/α − mean(ln z), which increases with α)."""
    lz = np.log(z)
    zs = z / z.max()  # scale-free: the score does not depend on the scale of z

    def score(a):
        w = zs ** a
        return (w * lz).sum() / w.sum() - 1.0 / a - lz.mean()

    lo, hi = 1e-3, 1e3
    if not (score(lo) < 0 < score(hi)):
        raise ValueError("no maximum-likelihood shape in [1e-3, 1e3]")
    for _ in range(200):
        mid = math.sqrt(lo * hi)
        if score(mid) > 0:
            hi = mid
        else:
            lo = mid
    return math.sqrt(lo * hi)


def read_family(tables, gamma, b):
    """Per width: (H_eff, Θ̄_f, se) from effective_size.csv and the Θ_f samples from runs.csv."""
    def same(value, want):
        return value != "" and math.isclose(float(value), want, rel_tol=1e-12)

    sizes = {}
    with open(tables / "effective_size.csv", newline="") as f:
        for r in csv.DictReader(f):
            if same(r["gamma"], gamma) and same(r["b"], b) and r["mean_theta_f"]:
                sizes[float(r["width"])] = (float(r["h_eff"]), float(r["mean_theta_f"]),
                                            float(r["theta_f_se"]))
    samples = {w: [] for w in sizes}
    with open(tables / "runs.csv", newline="") as f:
        for r in csv.DictReader(f):
            if (r["protocol"] == "B" and same(r["gamma"], gamma) and same(r["b"], b)
                    and r["theta_failure"] not in ("", "nan") and float(r["width"]) in samples):
                samples[float(r["width"])].append(float(r["theta_failure"]))
    if len(sizes) < 3:
        raise SystemExit(f"xi_location_scan: {len(sizes)} widths at Γ = {gamma}, b = {b} in "
                         f"{tables / 'effective_size.csv'}; the fit needs at least 3")
    return sizes, {w: np.array(v) for w, v in samples.items()}


def scan(sizes, samples, location):
    widths = sorted(sizes)
    shapes = []
    for w in widths:
        z = samples[w] - location
        if len(z) < 3 or (z <= 0).any():
            return {"location": location, "note": f"a Θ_f at W = {w:g} is not above the location"}
        shapes.append(weibull_shape(z))
    n = np.array([len(samples[w]) for w in widths], dtype=float)
    alpha = float(np.dot(shapes, n) / n.sum())
    W = np.array(widths)
    H, mean, se = (np.array([sizes[w][k] for w in widths]) for k in range(3))
    y, wt = mean - location, 1.0 / se ** 2
    if (y <= 0).any():
        return {"location": location, "note": "a mean Θ_f is not above the location"}
    # The grid of fit_finite_size: 1e-3 min(W) ... 1e3 max(W), log-spaced.
    xis = np.exp(np.linspace(math.log(1e-3 * W.min()), math.log(1e3 * W.max()), 4001))
    chi2 = np.empty_like(xis)
    for k, xi in enumerate(xis):
        x = (W * (1 - np.exp(-W / xi)) * H) ** (-1.0 / alpha)
        c = (wt * x * y).sum() / (wt * x * x).sum()
        chi2[k] = (wt * (y - c * x) ** 2).sum()
    best = int(chi2.argmin())
    dof = len(W) - 2
    reduced = chi2[best] / dof
    q = (T975[dof - 1] if dof <= len(T975) else 1.96) if reduced > 1 else 1.96
    inside = xis[chi2 <= chi2[best] + q * q * max(1.0, reduced)]
    return {"location": location, "alpha": alpha, "shapes": shapes, "xi_best": xis[best],
            "chi2": chi2[best], "chi2_0": chi2[0], "dof": dof,
            "lo": None if inside.min() <= xis[0] else inside.min(),
            "hi": None if inside.max() >= xis[-1] else inside.max(), "note": ""}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("tables", type=Path, help="a reproduce DIR's tables/ (runs.csv, effective_size.csv)")
    ap.add_argument("--gamma", type=float, required=True)
    ap.add_argument("--b", type=float, default=4.0)
    ap.add_argument("--locations", required=True, help="comma-separated Weibull locations Θ_loc")
    a = ap.parse_args(argv)
    for name in ("runs.csv", "effective_size.csv"):
        if not (a.tables / name).is_file():
            raise SystemExit(f"xi_location_scan: {a.tables / name} not found")
    sizes, samples = read_family(a.tables, a.gamma, a.b)
    print(f"Γ = {a.gamma:g}, b = {a.b:g}, widths {', '.join(f'{w:g}' for w in sorted(sizes))}\n")
    print("| Θ_loc | α (per width) | least-χ² ξ (D) | χ² / dof | χ² at ξ → 0 | ξ, 95 % |")
    print("|---|---|---|---|---|---|")
    for text in a.locations.split(","):
        r = scan(sizes, samples, float(text))
        if r["note"]:
            print(f"| {r['location']:g} | — | — | — | — | {r['note']} |")
            continue
        lo = "0" if r["lo"] is None else f"{r['lo']:.3g}"
        hi = "∞" if r["hi"] is None else f"{r['hi']:.3g}"
        kind = " (upper bound)" if r["lo"] is None and r["hi"] is not None else ""
        shapes = ", ".join(f"{s:.2f}" for s in r["shapes"])
        print(f"| {r['location']:g} | {r['alpha']:.2f} ({shapes}) | {r['xi_best']:.3g} | "
              f"{r['chi2']:.3g} / {r['dof']} | {r['chi2_0']:.3g} | [{lo}, {hi}]{kind} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
