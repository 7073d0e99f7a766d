#!/usr/bin/python3
"""The factor study's table and figure (docs/factors.md): from the tables `shields analyze` wrote
for examples/factors/, per Γ and arm (the study's model, + friction, + fluctuations, + both) the
boundaries Θ_c (bracket and t_s fit) and Θ_0, the t_s exponent and the mean Θ_f, each with its
interval, and each arm minus the model: boundaries and exponent by interval arithmetic (no
assumption on how the two intervals are distributed), the mean Θ_f paired by seed (the arms share
their seeds). An interval that holds 0 reads "no effect resolved"; a bound (Θ_0's interval
reaching 0, Θ_c outside the sampled Θ) is printed as a bound, never as a value. The figure: the
phase diagram Θ against Re_p per arm, and the shifts against Γ.

    factors.py --tables DIR --out DIR     writes factors.csv, factors.md, factors_summary.md (one
                                          row per Γ and quantity: the model and each shift),
                                          factors.png and .pdf
"""

import argparse
import math
import os
import re
import sys
from collections import defaultdict

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import figures_common as fc  # noqa: E402

ARMS = ["model", "friction", "fluctuations", "both"]
ARM_LABEL = {"model": "the study's model", "friction": "+ friction",
             "fluctuations": "+ fluctuations", "both": "+ both"}
LABEL = re.compile(r"^(?P<base>.*?)(?P<mu>_mu[0-9.eE+-]+)?(?P<turb>_turb)?$")
# Two-sided 95 % quantiles of Student's t for 1 ... 30 degrees of freedom (normal beyond).
T975 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179,
        2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
        2.060, 2.056, 2.052, 2.048, 2.045, 2.042]
QUANTITIES = [("theta_c", "Θ_c (bracket)"), ("theta_c_fit", "Θ_c (t_s fit)"),
              ("theta_0", "Θ_0"), ("ts_exponent", "t_s exponent"), ("theta_f_mean", "mean Θ_f")]


def num(v):
    """A cell: 12 significant digits, empty for NaN."""
    return "" if not fc.finite(v) else f"{v:.12g}"


def split_label(label):
    """(base system, arm) of a system label of `shields analyze`."""
    m = LABEL.match(label)
    arm = {(False, False): "model", (True, False): "friction", (False, True): "fluctuations",
           (True, True): "both"}[(bool(m.group("mu")), bool(m.group("turb")))]
    return m.group("base"), arm


def mean_interval(values):
    """Mean and its 95 % interval (Student's t); NaN interval below two values."""
    n = len(values)
    if n == 0:
        return math.nan, math.nan, math.nan
    mean = sum(values) / n
    if n < 2:
        return mean, math.nan, math.nan
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    half = (T975[n - 2] if n - 1 <= len(T975) else 1.96) * sd / math.sqrt(n)
    return mean, mean - half, mean + half


def estimates(tables):
    """{(base, arm): {quantity: (value, lo, hi)}}, {(base, arm): gamma}, {(base, arm): {seed: Θ_f}}."""
    est = defaultdict(dict)
    gamma = {}
    for r in fc.read(tables, "boundaries.csv"):
        if not r["system"] or "_n" not in r["system"]:
            continue  # family rows
        key = split_label(r["system"])
        gamma[key] = r["gamma"]
        name = {"theta_c": "theta_c", "theta_c_power_law": "theta_c_fit",
                "theta_0": "theta_0"}.get(r["quantity"])
        if name:
            est[key][name] = (r["value"], r["ci_lo"], r["ci_hi"])
            if fc.finite(r["re_p"], r["value"], r["gamma"]) and r["value"] > 0:
                est[key]["rep_factor"] = r["re_p"] * r["gamma"] ** 2 / r["value"]
    for r in fc.read(tables, "power_laws.csv"):
        if r["quantity"] == "t_stop_excess" and r["critical_kind"] == "fitted":
            key = split_label(r["system"])
            est[key]["ts_exponent"] = (r["exponent"], r["exponent_lo"], r["exponent_hi"])
    for key, e in est.items():
        exponent = e.get("ts_exponent")
        if "theta_c_fit" in e and not (exponent and fc.finite(exponent[1]) and exponent[1] > 0):
            # An exponent whose interval holds 0 locates no divergence, so neither Θ_c.
            e["why"] = {"ts_exponent": "no divergence resolved",
                        "theta_c_fit": "no divergence resolved"}
    failures, ramps, stuck = defaultdict(dict), defaultdict(int), defaultdict(int)
    for r in fc.read(tables, "runs.csv"):
        if r["role"] == "onset":
            key = split_label(r["system"])
            gamma.setdefault(key, r["gamma"])
            ramps[key] += 1
            if fc.finite(r["theta_failure"]):
                failures[key][r["seed"]] = r["theta_failure"]
            elif r["status"] == "t_max" and not fc.finite(r.get("theta_first_mobile")):
                stuck[key] += 1  # a hold neither at rest nor mobile before any mobilisation
    for key, k in stuck.items():
        # Its first mobilising Θ is censored at a Θ the ramp never passed: Θ_0 is unknown.
        est[key].setdefault("why", {})["theta_0"] = (
            f"{k} of {ramps[key]} ramps held neither at rest nor mobile to the horizon "
            "before any mobilisation")
    for key, n in ramps.items():
        k = len(failures[key])
        if k < n:  # the failures alone are a censored sample: their mean is biased low
            est[key].setdefault("why", {})["theta_f_mean"] = \
                f"{n - k} of {n} ramps never failed (censored)"
        else:
            est[key]["theta_f_mean"] = mean_interval(list(failures[key].values()))
    return est, gamma, failures


def difference(a, m):
    """arm − model by interval arithmetic: (value, lo, hi); NaN where either is missing."""
    va, la, ha = a
    vm, lm, hm = m
    return va - vm, la - hm, ha - lm


def verdict(lo, hi):
    """The reading of a difference's interval; an end not known is open (±∞)."""
    if not (fc.finite(lo) or fc.finite(hi)):
        return "no interval"
    lo = lo if fc.finite(lo) else -math.inf
    hi = hi if fc.finite(hi) else math.inf
    return "no effect resolved" if lo <= 0 <= hi else ("raises it" if lo > 0 else "lowers it")


def rows(est, gamma, failures):
    """One row per (base system, arm, quantity), with the difference from the model's."""
    nan3 = (math.nan, math.nan, math.nan)
    factors = [e["rep_factor"] for e in est.values() if "rep_factor" in e]
    rep_factor = sorted(factors)[len(factors) // 2] if factors else math.nan
    out = []
    for base in sorted({b for b, _ in est}, key=lambda b: gamma.get((b, "model"), math.nan)):
        model = est.get((base, "model"), {})
        for arm in ARMS:
            if (base, arm) not in est:
                continue
            for q, _ in QUANTITIES:
                own = est[(base, arm)].get("why", {}).get(q, "")
                model_why = "" if arm == "model" else model.get("why", {}).get(q, "")
                why = own or (f"the model's: {model_why}" if model_why else "")
                value = nan3 if own else est[(base, arm)].get(q, nan3)
                diff = nan3
                if arm != "model" and not why:
                    if q == "theta_f_mean":  # paired by seed
                        a, m = failures.get((base, arm), {}), failures.get((base, "model"), {})
                        diff = mean_interval([a[s] - m[s] for s in a if s in m])
                    else:
                        diff = difference(value, model.get(q, nan3))
                g = gamma.get((base, arm), math.nan)
                theta = next((v for v in (value[0], value[2], value[1]) if fc.finite(v)),
                             math.nan)  # a bound: at its end
                out.append({"system": base, "gamma": g, "arm": arm,
                            "re_p": rep_factor * theta / g ** 2 if fc.finite(theta, g) else math.nan,
                            "quantity": q, "value": value[0], "lo": value[1], "hi": value[2],
                            "diff": diff[0], "diff_lo": diff[1], "diff_hi": diff[2],
                            "note": own,
                            "verdict": ("" if arm == "model" else
                                        f"no value: {why}" if why else verdict(diff[1], diff[2]))})
    return out


def write_csv(path, table):
    cols = ["system", "gamma", "re_p", "arm", "quantity", "value", "lo", "hi", "diff", "diff_lo",
            "diff_hi", "verdict", "note"]
    with open(path, "w") as f:
        f.write(",".join(cols) + "\n")
        for r in table:
            f.write(",".join(num(r[c]) if isinstance(r[c], float) else str(r[c])
                             for c in cols) + "\n")


def upper_bound(value, lo, hi):
    return not fc.finite(value) and fc.finite(hi) and (not fc.finite(lo) or lo == 0)


def lower_bound(value, lo, hi):
    return not fc.finite(value) and fc.finite(lo) and not fc.finite(hi)


def cell(value, lo, hi):
    """A value with its interval; where only the interval or one end is known (a bound: Θ_0's
    interval reaching 0, Θ_c outside the sampled Θ, a difference involving one) that alone,
    marked as no value."""
    if fc.finite(value) or not (fc.finite(lo) or fc.finite(hi)):
        return fc.with_interval(value, lo, hi, 3)
    if upper_bound(value, lo, hi):
        return f"≤ {hi:.3f}, a bound"
    if lower_bound(value, lo, hi):
        return f"≥ {lo:.3f}, a bound"
    return f"[{lo:+.3f}, {hi:+.3f}], no value"


def write_markdown(path, table):
    with open(path, "w") as f:
        f.write("| system | Γ | arm | quantity | value [95 %] | arm − model [95 %] | reading |\n")
        f.write("|---|---|---|---|---|---|---|\n")
        for r in table:
            label = dict(QUANTITIES)[r["quantity"]]
            d = "" if r["arm"] == "model" else cell(r["diff"], r["diff_lo"], r["diff_hi"])
            v = r["note"] or cell(r["value"], r["lo"], r["hi"])
            f.write(f"| {r['system']} | {num(r['gamma'])} | {ARM_LABEL[r['arm']]} | {label} | "
                    f"{v} | {d} | {r['verdict']} |\n")


SHORT = {"raises it": "↑", "lowers it": "↓", "no effect resolved": "0", "no interval": "?"}


def write_summary(path, table):
    """One row per Γ: per quantity the model's value and each arm's shift with its reading
    (↑ raises it, ↓ lowers it, 0 no effect resolved, ? no interval)."""
    by = {(r["system"], r["arm"], r["quantity"]): r for r in table}
    systems = sorted({r["system"] for r in table},
                     key=lambda b: next(r["gamma"] for r in table if r["system"] == b))
    arms = [a for a in ARMS[1:] if any(r["arm"] == a for r in table)]
    with open(path, "w") as f:
        for q in ("theta_c", "theta_0", "theta_f_mean"):
            label = dict(QUANTITIES)[q]
            f.write(f"| {label}: Γ | the study's model | "
                    + " | ".join(f"{ARM_LABEL[a]} − model" for a in arms) + " |\n")
            f.write("|---" * (2 + len(arms)) + "|\n")
            for base in systems:
                m = by.get((base, "model", q))
                cells = [(m["note"] or cell(m["value"], m["lo"], m["hi"])) if m else "—"]
                for a in arms:
                    r = by.get((base, a, q))
                    if r is not None and r["verdict"].startswith("no value: "):
                        cells.append(r["verdict"])
                        continue
                    d = "—" if r is None else cell(r["diff"], r["diff_lo"], r["diff_hi"])
                    cells.append(d if d == "—" else f"{d} {SHORT[r['verdict']]}")
                gamma = next(r["gamma"] for r in table if r["system"] == base)
                f.write(f"| {gamma:g} | " + " | ".join(cells) + " |\n")
            f.write("\n")


def draw(path, table):
    fig, (ax, dx) = fc.plt.subplots(1, 2, figsize=(12, 4.8))
    colors = dict(zip(ARMS, ["k", "tab:red", "tab:blue", "tab:purple"]))
    offsets = dict(zip(ARMS, [0.97, 0.99, 1.01, 1.03]))  # Γ side by side, readable
    for q, marker in (("theta_c", "o"), ("theta_0", "s")):
        for arm in ARMS:
            mine = [r for r in table if r["arm"] == arm and r["quantity"] == q]
            for test, end, mark, word in ((upper_bound, "hi", "v", "upper"),
                                          (lower_bound, "lo", "^", "lower")):
                bounds = [r for r in mine if test(r["value"], r["lo"], r["hi"])]
                if bounds:  # a bound only: an open marker at it
                    ax.plot([r["re_p"] for r in bounds], [r[end] for r in bounds], mark,
                            mfc="none", color=colors[arm], ms=6,
                            label=f"{dict(QUANTITIES)[q]}, {ARM_LABEL[arm]}: {word} bound")
            pts = [r for r in mine if fc.finite(r["value"])]
            if not pts:
                continue
            pts.sort(key=lambda r: r["re_p"])
            g = [r["re_p"] for r in pts]
            v = [r["value"] for r in pts]
            err = [[max(0, r["value"] - r["lo"]) if fc.finite(r["lo"]) else 0 for r in pts],
                   [max(0, r["hi"] - r["value"]) if fc.finite(r["hi"]) else 0 for r in pts]]
            ax.errorbar(g, v, yerr=err, fmt=marker + "-", color=colors[arm], ms=4, capsize=2,
                        label=f"{dict(QUANTITIES)[q]}, {ARM_LABEL[arm]}")
            d = [r for r in pts if arm != "model" and fc.finite(r["diff"])]
            if d:
                dx.errorbar([r["gamma"] * offsets[arm] for r in d], [r["diff"] for r in d],
                            yerr=[[max(0, r["diff"] - r["diff_lo"]) if fc.finite(r["diff_lo"]) else 0 for r in d],
                                  [max(0, r["diff_hi"] - r["diff"]) if fc.finite(r["diff_hi"]) else 0 for r in d]],
                            fmt=marker, color=colors[arm], ms=4, capsize=2,
                            label=f"{dict(QUANTITIES)[q]}, {ARM_LABEL[arm]} − model")
    for a in (ax, dx):
        a.set_xscale("log")
    ax.set_xlabel("Re_p = rep_factor Θ / Γ² at the boundary")
    dx.set_xlabel("Γ (Re_p ∝ Θ/Γ² falls to the right)")
    ax.set_ylabel("Θ")
    ax.set_title("phase diagram per arm (b = 4), 95 % intervals")
    dx.axhline(0, color="0.5", lw=0.8)
    dx.set_ylabel("arm − model")
    dx.set_title("shifts; an interval across 0: no effect resolved")
    for a in (ax, dx):
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=7)
        else:
            fc.no_data(a, "no boundary with a value in the tables")
    fc.save(fig, os.path.dirname(path), os.path.basename(path))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tables", required=True, help="the tables of `shields analyze`")
    p.add_argument("--out", required=True, help="where factors.csv, factors.md, factors.png go")
    a = p.parse_args(argv)
    try:
        est, gamma, failures = estimates(a.tables)
    except fc.InputError as e:
        print(f"factors.py: {e}", file=sys.stderr)
        return 2
    table = rows(est, gamma, failures)
    if not any(r["arm"] != "model" for r in table):
        print(f"factors.py: the tables in {a.tables} hold no arm besides the study's model "
              "(systems labelled _mu<μ> or _turb: docs/factors.md)", file=sys.stderr)
        return 2
    os.makedirs(a.out, exist_ok=True)
    write_csv(os.path.join(a.out, "factors.csv"), table)
    write_markdown(os.path.join(a.out, "factors.md"), table)
    write_summary(os.path.join(a.out, "factors_summary.md"), table)
    draw(os.path.join(a.out, "factors"), table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
