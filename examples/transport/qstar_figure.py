#!/usr/bin/env python3
"""q*(Θ) of a sweep with the coupled fluid against Meyer-Peter–Müller (docs/transport.md).

    python3 examples/transport/qstar_figure.py SWEEP_DIR OUT.png [--from T]

For every run under SWEEP_DIR/runs/, the mean and the standard error of q* over t >= T (default
100 τ_s) from its timeseries.csv (the error from blocks of 10 τ_s, to allow for the correlation
in time); Θ from its config.toml. Prints the table and draws the figure.
"""
import argparse
import pathlib
import sys
import tomllib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402


def run_points(sweep: pathlib.Path, t_from: float):
    rows = []
    for run in sorted((sweep / "runs").iterdir()):
        ts, cfg = run / "timeseries.csv", run / "config.toml"
        if not ts.exists() or not cfg.exists():
            continue
        theta = tomllib.loads(cfg.read_text())["model"]["theta"]
        d = pd.read_csv(ts)
        if "q_star" not in d:
            sys.exit(f"{ts}: no q_star column (not a coupled-fluid run)")
        d = d[d.t >= t_from]
        if d.empty:
            continue
        blocks = d.groupby(((d.t - t_from) // 10.0).astype(int)).q_star.mean()
        err = blocks.std(ddof=1) / np.sqrt(len(blocks)) if len(blocks) > 1 else float("nan")
        rows.append((theta, d.q_star.mean(), err))
    return sorted(rows)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep", type=pathlib.Path)
    ap.add_argument("out", type=pathlib.Path)
    ap.add_argument("--from", dest="t_from", type=float, default=100.0)
    a = ap.parse_args()
    rows = run_points(a.sweep, a.t_from)
    if not rows:
        sys.exit(f"{a.sweep}: no finished runs")
    print("theta    q_star     stderr     MPM 8(theta-0.047)^1.5")
    for th, q, e in rows:
        mpm = 8 * max(th - 0.047, 0) ** 1.5
        print(f"{th:<8.3f} {q:<10.4f} {e:<10.4f} {mpm:.4f}")
    th, q, e = (np.array(c) for c in zip(*rows))
    fig, ax = plt.subplots(figsize=(5, 3.8))
    ax.errorbar(th, q, yerr=e, fmt="o", color="C0", label="shields, coupled fluid (2D disks)")
    grid = np.linspace(0.047, max(th) * 1.05, 200)
    ax.plot(grid, 8 * (grid - 0.047) ** 1.5, "k-", label="Meyer-Peter–Müller 8(Θ − 0.047)$^{3/2}$")
    ax.set_xlabel("Θ")
    ax.set_ylabel("q*")
    ax.set_xlim(0, max(th) * 1.05)
    ax.set_ylim(bottom=0)
    ax.legend(frameon=False, fontsize=8)
    fig.tight_layout()
    fig.savefig(a.out, dpi=150)


if __name__ == "__main__":
    main()
