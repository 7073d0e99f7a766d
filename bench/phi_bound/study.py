#!/usr/bin/env python3
"""How tight can a rigorous bound on the change of φ_i be on a moving bed? (docs/performance.md,
"φ only where it changes").

`model.phi_tolerance` = ε evaluates φ_i again when a rigorous bound on |φ_i − φ_i,used| passes ε
(docs/model.md §4). This script steps a bed with the exact model and, from the step at which every
φ_i is evaluated, compares the true change |φ_i(t_k) − φ_i(t_0)| with four rigorous bounds on it,
all first order in the pair distances (the lens area A(R_i, r_j, d) changes with d at the rate of
its chord c(d) ≤ 2 min(R_i, r_j); a_i = π R_i²):

  path          Σ_steps Σ_j 2 min(R_i, r_j)/a_i · |step of (r_i − r_j)|_1  (the engine's bound)
  displacement  Σ_j 2 min(R_i, r_j)/a_i · |(r_i − r_j)(t_k) − (r_i − r_j)(t_0)|_1
  flat          displacement, without the pairs wholly inside or wholly outside the φ circle at
                both ends (A is constant there)
  chord         Σ_j max over [d_0, d_k] of c(d)/a_i · |d_k − d_0|: the tightest bound of this kind
                (each pair's own distance change and the largest chord on its way)

Every bound takes the absolute value pair by pair; the truth lets the pairs' changes cancel. The
table gives, after k steps, the fraction of the grains whose truth or bound passes ε (a bound
passing ε means a re-evaluation, at least every k steps), and the median of bound / truth. Grains
that travel beyond half a diameter (the saltating surface) are left out and counted.

    PYTHONPATH=build/python /usr/bin/python3 bench/phi_bound/study.py \\
        --start ~/.cache/shields/bench/developed_n800_w50_b4_theta0.5_gamma0.25_mu0_t300.csv \\
        --theta 0.5

The bed files are those `shields bench` caches ($SHIELDS_BENCH_CACHE, default
~/.cache/shields/bench): `mobile_developed` (Θ = 0.5 after 300 τ_s) and `ramp_static` (a bed come
to rest under the flow at Θ = 0.35). The φ geometry (D_s = 1, D_l = size ratio, R_i = D_i/2 + D_l)
is the default model's (docs/model.md §4).
"""
import argparse
import math
import sys
import numpy as np

import shields


def pairs_in_reach(x, y, diam, width, reach):
    """Ordered pairs (i, j), i != j, with the x image of each, within R_i + r_j + reach."""
    n = len(x)
    dx = x[:, None] - x[None, :]
    dx -= width * np.round(dx / width)
    dy = y[:, None] - y[None, :]
    d = np.hypot(dx, dy)
    lim = diam[:, None] / 2 + DL + diam[None, :] / 2 + reach
    np.fill_diagonal(d, np.inf)
    i, j = np.nonzero(d < lim)
    return i, j


def lens_area(R, r, d):
    """Area of the disk of radius r at distance d inside the circle of radius R (r <= R)."""
    d = np.asarray(d, dtype=float)
    out = np.zeros_like(d)
    inside = d <= R - r
    out[inside] = math.pi * r[inside] ** 2 if np.ndim(r) else math.pi * r ** 2
    part = (d > R - r) & (d < R + r)
    dd, RR, rr = d[part], R[part], r[part]
    a1 = rr ** 2 * np.arccos(np.clip((dd ** 2 + rr ** 2 - RR ** 2) / (2 * dd * rr), -1, 1))
    a2 = RR ** 2 * np.arccos(np.clip((dd ** 2 + RR ** 2 - rr ** 2) / (2 * dd * RR), -1, 1))
    a3 = 0.5 * np.sqrt(np.clip((-dd + rr + RR) * (dd + rr - RR) * (dd - rr + RR) * (dd + rr + RR),
                               0, None))
    out[part] = a1 + a2 - a3
    return out


def chord(R, r, d):
    """Common chord of the circle R and the disk r at distance d (0 where they do not cross)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        a = (d ** 2 + R ** 2 - r ** 2) / (2 * d)
        c = 2 * np.sqrt(np.clip(R ** 2 - a ** 2, 0, None))
    return np.where((d > R - r) & (d < R + r), c, 0.0)


def largest_chord(R, r, d0, d1):
    """max of chord(d) over [min(d0, d1), max(d0, d1)] (unimodal: 2r at sqrt(R² − r²))."""
    lo, hi = np.minimum(d0, d1), np.maximum(d0, d1)
    top = np.sqrt(R ** 2 - r ** 2)
    ends = np.maximum(chord(R, r, lo), chord(R, r, hi))
    return np.where((lo <= top) & (top <= hi), 2 * r, ends)


def pair_vectors(x, y, i, j, width, image):
    dx = x[i] - x[j] + image * width
    return dx, y[i] - y[j]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--start", required=True, help="state CSV of the bed (shields bench cache)")
    ap.add_argument("--theta", type=float, required=True)
    ap.add_argument("--set", action="append", default=[],
                    help="KEY=VALUE model settings (default: n 800, W 50, b 4, Γ 0.25)")
    ap.add_argument("--steps", default="1,2,5,10,20,50,200",
                    help="comma-separated step counts k after t_0")
    ap.add_argument("--tolerances", default="1e-3,1e-2")
    ap.add_argument("--warmup", type=int, default=20, help="steps before t_0")
    args = ap.parse_args()
    ks = sorted({int(v) for v in args.steps.split(",")})
    tols = [float(v) for v in args.tolerances.split(",")]

    settings = ["system.n=800", "system.width=50", "model.b=4", "model.gamma=0.25",
                f"model.theta={args.theta}"] + args.set
    sim = shields.Simulation(set=[tuple(kv.split("=", 1)) for kv in settings],
                             start_from=args.start)
    sim.step(args.warmup)
    width = sim.width
    global DL
    diam = np.asarray(sim.diameters, dtype=float)
    DL = float(diam.max())
    R = diam / 2 + DL  # φ-circle radius of each grain
    pos = np.array(sim.positions, dtype=float)
    x0, y0 = pos[:, 0].copy(), pos[:, 1].copy()
    phi0 = np.array(sim.phi, dtype=float)
    # Every pair that can enter the φ range within the largest k (a generous reach: the check
    # below stops if a grain moved further).
    reach = 1.0
    i, j = pairs_in_reach(x0, y0, diam, width, reach)
    dx0 = x0[i] - x0[j]
    image = -np.round(dx0 / width)
    Ri, rj = R[i], diam[j] / 2
    area = math.pi * R ** 2
    cmax = 2 * np.minimum(Ri, rj) / area[i]
    vx0, vy0 = pair_vectors(x0, y0, i, j, width, image)
    d0 = np.hypot(vx0, vy0)
    flat0_in, flat0_out = d0 <= Ri - rj, d0 >= Ri + rj
    # Positions are unwrapped step by step for the pair vectors (the period moves grains by W).
    ux, uy = x0.copy(), y0.copy()
    prev_vx, prev_vy = vx0.copy(), vy0.copy()
    path = np.zeros(len(x0))
    rows = []
    step = 0
    for k in ks:
        while step < k:
            sim.step(1)
            step += 1
            p = np.array(sim.positions, dtype=float)
            ddx = p[:, 0] - (ux - width * np.floor(ux / width))
            ddx -= width * np.round(ddx / width)
            ux += ddx
            uy = p[:, 1].copy()
            vx, vy = pair_vectors(ux, uy, i, j, width, image)
            path += np.bincount(i, cmax * (np.abs(vx - prev_vx) + np.abs(vy - prev_vy)),
                                minlength=len(x0))
            prev_vx, prev_vy = vx, vy
        vx, vy = prev_vx, prev_vy
        d = np.hypot(vx, vy)
        truth = np.abs(np.array(sim.phi, dtype=float) - phi0)
        disp_pair = cmax * (np.abs(vx - vx0) + np.abs(vy - vy0))
        disp = np.bincount(i, disp_pair, minlength=len(x0))
        flat_pair = (flat0_in & (d <= Ri - rj)) | (flat0_out & (d >= Ri + rj))
        flat = np.bincount(i, np.where(flat_pair, 0.0, disp_pair), minlength=len(x0))
        tight = np.bincount(i, largest_chord(Ri, rj, d0, d) * np.abs(d - d0) / area[i],
                            minlength=len(x0))
        # The lens sum itself from these pairs (a check that the pairs are complete): the change
        # of Σ_j A_ij / a_i must be the engine's change of φ.
        lens = np.bincount(i, lens_area(Ri, rj, d) - lens_area(Ri, rj, d0),
                           minlength=len(x0)) / area
        # Grains that moved beyond half the reach, or whose pairs no longer hold all of φ (a grain
        # from beyond the reach came in), are left out: the surface grains in saltation.
        moved = np.hypot(ux - x0, uy - y0) > reach / 2
        moved_partner = np.bincount(i, moved[j].astype(float), minlength=len(x0)) > 0
        keep = ~moved & ~moved_partner & (np.abs(np.abs(lens) - truth) <= 1e-9)
        bounds = {"path": path, "displacement": disp, "flat": flat, "chord": tight}
        for name, b in bounds.items():  # rigorous: never below the truth (rounding aside)
            low = np.nonzero(keep & (b < truth - 1e-12))[0]
            if len(low):
                sys.exit(f"bound '{name}' below the true change of grain {low[0]} after {k} "
                         f"steps: {b[low[0]]:.3g} < {truth[low[0]]:.3g}")
        rows.append((k, truth[keep], {name: b[keep] for name, b in bounds.items()},
                     int(np.count_nonzero(~keep))))
    print(f"bed {args.start}, Θ = {args.theta}, {len(x0)} grains, t_0 after {args.warmup} steps")
    for tol in tols:
        print(f"\nε = {tol:g}: fraction of grains above ε after k steps (median bound / truth)")
        print("| k | grains left out | truth | path | displacement | flat | chord |")
        print("|---|---|---|---|---|---|---|")
        for k, truth, bounds, out in rows:
            cells = [f"{np.mean(truth > tol):.3f}"]
            for name in ("path", "displacement", "flat", "chord"):
                b = bounds[name]
                ok = truth > 0
                ratio = np.median(b[ok] / truth[ok]) if ok.any() else float("nan")
                cells.append(f"{np.mean(b > tol):.3f} ({ratio:.1f})")
            print(f"| {k} | {out} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
