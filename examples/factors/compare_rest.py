#!/usr/bin/python3
"""The factor study under two tests of rest (docs/factors.md, "The rest test"): per Γ and arm,
Θ_c (bracket), Θ_0 and the mean Θ_f as the tables of one run of the study (rest tested at every
step, model.rest_window = 0) and of another (rest over blocks) give them, and block − step:
Θ_c and Θ_0 by interval arithmetic, as factors.py compares arms, Θ_f paired by bed (the two runs
share their seeds: checked). A quantity either table gives no value for (factors.py's rules)
reads "no value" with the reason. Two block lengths compare the same way (--labels).

    compare_rest.py STEP_TABLES BLOCK_TABLES [--arms model friction ...] [--labels A B]
                    [--out FILE.md]
"""

import argparse
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "python", "figures"))
import factors as fs  # noqa: E402
import figures_common as fc  # noqa: E402

QUANTITIES = [("theta_c", "Θ_c (bracket)"), ("theta_0", "Θ_0"), ("theta_f_mean", "mean Θ_f")]


def fmt(v, lo, hi):
    if not fc.finite(v):
        return "—"
    return f"{v:.3f} [{lo:.3f}, {hi:.3f}]" if fc.finite(lo, hi) else f"{v:.3f}"


def seeds_of(tables):
    """{(base, arm): the seeds of its onset runs} (a seed is a bed)."""
    out = {}
    for r in fc.read(tables, "runs.csv"):
        if r["role"] == "onset":
            out.setdefault(fs.split_label(r["system"]), set()).add(r["seed"])
    return out


def compare(step_tables, block_tables, arms):
    """Rows (gamma, arm, quantity, step, block, diff, reading)."""
    step, gamma, step_f = fs.estimates(step_tables)
    block, gamma_b, block_f = fs.estimates(block_tables)
    gamma.update(gamma_b)
    s_seeds, b_seeds = seeds_of(step_tables), seeds_of(block_tables)
    out = []
    keys = sorted((k for k in set(step) & set(block) if k[1] in arms),
                  key=lambda k: (gamma.get(k, math.nan), fs.ARMS.index(k[1])))
    for key in keys:
        if s_seeds.get(key) != b_seeds.get(key):
            raise fc.InputError(f"{key[0]} {key[1]}: the two runs' onset beds have other seeds "
                                "(run both from the same plan but for model.rest_window)")
        for q, _ in QUANTITIES:
            why = [f"{name}: {e[key]['why'][q]}" for name, e in (("step", step), ("block", block))
                   if q in e[key].get("why", {})]
            if not why and (q not in block[key] or q not in step[key]):
                continue  # measured by one run only (a plan of protocol B alone has no Θ_c)
            a = block[key].get(q, (math.nan,) * 3)
            m = step[key].get(q, (math.nan,) * 3)
            if why:
                diff, reading = (math.nan,) * 3, "no value: " + "; ".join(why)
            else:
                if q == "theta_f_mean":
                    pa, pm = block_f.get(key, {}), step_f.get(key, {})
                    diff = fs.mean_interval([pa[s] - pm[s] for s in pa if s in pm])
                else:
                    diff = fs.difference(a, m)
                reading = fs.verdict(diff[1], diff[2])
            out.append((gamma.get(key, math.nan), key[1], q, m, a, diff, reading))
    return out


def markdown(rows, labels=("rest at each step", "rest over blocks")):
    a, b = labels
    lines = [f"| Γ | arm | quantity | {a} | {b} | second − first | reading |",
             "|---|---|---|---|---|---|---|"]
    label = dict(QUANTITIES)
    for g, arm, q, m, a, d, reading in rows:
        lines.append(f"| {g:g} | {fs.ARM_LABEL[arm]} | {label[q]} | {fmt(*m)} | {fmt(*a)} | "
                     f"{fmt(*d)} | {reading} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("step_tables", help="`shields analyze` of the study with rest at each step")
    p.add_argument("block_tables", help="the same with rest over blocks (model.rest_window)")
    p.add_argument("--arms", nargs="+", default=["model", "friction"], choices=fs.ARMS)
    p.add_argument("--labels", nargs=2, default=["rest at each step", "rest over blocks"],
                   help="the two tables' column heads")
    p.add_argument("--out", help="write the table here (default: standard output)")
    a = p.parse_args(argv)
    try:
        rows = compare(a.step_tables, a.block_tables, a.arms)
    except fc.InputError as e:
        print(f"compare_rest.py: {e}", file=sys.stderr)
        return 2
    if not rows:
        print(f"compare_rest.py: {a.step_tables} and {a.block_tables} share no system of the "
              f"arms {', '.join(a.arms)}", file=sys.stderr)
        return 2
    text = markdown(rows, a.labels)
    if a.out:
        if os.path.exists(a.out):
            print(f"compare_rest.py: {a.out} exists; not overwritten", file=sys.stderr)
            return 2
        with open(a.out, "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
