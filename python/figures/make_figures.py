#!/usr/bin/python3
"""Draw the figures of docs/reproduction.md from the tidy tables of `shields analyze`.

    make_figures.py --tables DIR --out DIR [FIGURE ...]

FIGURE is one of profiles, phase, flow, forces, failure, weibull, finite_size (default: all).
Each figure is written as FIGURE.png (150 dpi) and FIGURE.pdf. The script reads only the CSV
tables written by `shields analyze` (docs/analysis.md §6); a panel whose table has no rows says so
in the panel instead of drawing anything. Exit status: 0 on success, 2 on bad input.
"""

import argparse
import csv
import math
import os
import sys
import textwrap
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.lines  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402

FIGURES = ["profiles", "phase", "flow", "forces", "failure", "weibull", "finite_size"]
MAX_SYSTEMS = 6  # curves per panel; the rest are left out (and the panel says so)


class InputError(Exception):
    pass


def read(tables, name):
    path = os.path.join(tables, name)
    if not os.path.exists(path):
        raise InputError(f"missing table {path} (run `shields analyze` first)")
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    out = []
    for r in rows:
        d = {}
        for k, v in r.items():
            if v is None:
                d[k] = v
                continue
            try:
                d[k] = float(v) if v != "" else math.nan
            except ValueError:
                d[k] = v
        out.append(d)
    return out


def finite(*v):
    return all(isinstance(x, float) and math.isfinite(x) for x in v)


def with_interval(value, lo, hi, digits=2):
    """'v [lo, hi]' with its interval; '(no interval)' where none was computed, and the bound
    alone where the interval is open (a bound, not a value)."""
    if not finite(value):
        return "—"
    if math.isinf(lo) and lo < 0:
        return f"≤ {hi:.{digits}f} (open below)"
    if math.isinf(hi):
        return f"≥ {lo:.{digits}f} (open above)" if finite(lo) else "(open)"
    if not finite(lo, hi):
        return f"{value:.{digits}f} (no interval)"
    return f"{value:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def by(rows, *keys):
    g = defaultdict(list)
    for r in rows:
        g[tuple(r[k] for k in keys)].append(r)
    return dict(sorted(g.items(), key=lambda kv: tuple(str(x) for x in kv[0])))


def no_data(ax, why):
    """Says in the panel why it is empty; its axes keep their labels but lose the ticks of a
    scale that nothing was drawn on."""
    lines = [textwrap.fill(part, 48) for part in why.replace("; ", "\n").split("\n")]
    ax.text(0.5, 0.5, "no data:\n" + "\n".join(lines), ha="center", va="center",
            transform=ax.transAxes, fontsize=8, color="0.4", clip_on=True)
    ax.set_xticks([])
    ax.set_yticks([])


def legend_below(ax):
    """The panel's legend under its axis label, in one column (tight_layout makes room)."""
    ax.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.17), borderaxespad=0.0)


def legend_beside(ax, **kwargs):
    """The panel's legend to the right of it, where it covers no data (tight_layout makes room)."""
    ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
              **kwargs)


def system_label(r):
    return f"Γ={r['gamma']:g}, b={r['b']:g}, N={r['n']:g}, W={r['width']:g}"


def limit(groups, ax):
    items = list(groups.items())
    if len(items) > MAX_SYSTEMS:
        ax.text(0.01, 0.01, f"{len(items) - MAX_SYSTEMS} more systems not drawn", fontsize=7,
                transform=ax.transAxes, color="0.4")
    return items[:MAX_SYSTEMS]


def plain_number(value, _position=None):
    return f"{value:g}"


def two_and_five(value):
    """Whether a minor tick is at 2 or 5 of its decade (0.2, 0.5, 2, 5, ...)."""
    mantissa = value / 10 ** math.floor(math.log10(value) + 1e-9)
    return round(mantissa) in (2, 5) and abs(mantissa - round(mantissa)) < 1e-6


def label_log_ticks(axis, lim, minor_ok):
    """Plain labels ("0.3", "20") on a log axis: every major tick, and the minor ticks that
    minor_ok allows, each at least 10 % of the axis from a labelled neighbour (so 0.09 goes
    unlabelled beside 0.1)."""
    lo, hi = math.log10(min(lim)), math.log10(max(lim))
    gap = 0.1 * (hi - lo)

    def inside(v):
        return v > 0 and lo - 1e-9 <= math.log10(v) <= hi + 1e-9

    kept = [math.log10(v) for v in axis.get_majorticklocs() if inside(v)]
    labelled = set()
    for v in sorted(axis.get_minorticklocs()):
        if inside(v) and minor_ok(v) and all(abs(math.log10(v) - k) >= gap for k in kept):
            kept.append(math.log10(v))
            labelled.add(round(math.log10(v), 9))
    axis.set_major_formatter(matplotlib.ticker.FuncFormatter(plain_number))
    axis.set_minor_formatter(matplotlib.ticker.FuncFormatter(
        lambda v, _position=None: plain_number(v) if v > 0 and round(math.log10(v), 9) in labelled
        else ""))


def save(fig, out, name):
    for ax in fig.axes:  # crowded minor-tick labels of log axes
        for axis, scale, lim in ((ax.xaxis, ax.get_xscale(), ax.get_xlim()),
                                 (ax.yaxis, ax.get_yscale(), ax.get_ylim())):
            if scale != "log" or not min(lim) > 0:
                continue
            span = max(lim) / min(lim)
            if span > 100:  # more than two decades: the powers of ten suffice
                axis.set_minor_formatter(matplotlib.ticker.NullFormatter())
            elif span > 10:  # one to two decades: plain powers of ten, and 2 and 5 between
                label_log_ticks(axis, lim, two_and_five)
            else:  # a short axis: plain numbers ("3", "0.4"), not "3×10⁰" labels that collide
                label_log_ticks(axis, lim, lambda v: True)
    fig.tight_layout()
    for ext in ("png", "pdf"):
        fig.savefig(os.path.join(out, f"{name}.{ext}"), dpi=150)
    plt.close(fig)


def fig_profiles(t, out):
    rows = read(t, "profiles.csv")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 4.5), sharey=True)
    # Static and mobile beds of protocol A (the cessation sweep) when there are any, else of B;
    # up to three systems, each with both states.
    proto = "A" if any(r["protocol"] == "A" for r in rows) else "B"
    rows = [r for r in rows if r["protocol"] == proto]
    keep = sorted({r["system"] for r in rows})[:3]
    rows = [r for r in rows if r["system"] in keep]
    groups = by(rows, "system", "state", "protocol")
    if not rows:
        no_data(a1, "profiles.csv is empty")
        no_data(a2, "profiles.csv is empty")
    for (_, state, proto), rs in limit(groups, a1):
        rs = [r for r in rs if r["count"] > 0]
        if not rs:
            continue
        ls = "-" if state == "static" else "--"
        lab = f"{system_label(rs[0])}, {state} ({proto}, Θ={rs[0]['theta']:.3g})"
        line, = a1.plot([r["fluid_velocity"] for r in rs], [r["y"] for r in rs], ls, marker=".",
                        label=lab)
        a2.plot([r["grain_velocity"] for r in rs], [r["y"] for r in rs], ls, marker=".",
                color=line.get_color(), label=lab)
    a1.set_xlabel(r"fluid velocity $v_0 f(\phi)$ / $V_s$")
    a2.set_xlabel(r"grain velocity $\langle v_x \rangle$ / $V_s$")
    a1.set_ylabel(r"height $y$ / $D_s$")
    a1.set_title("fluid velocity (layer means)")
    a2.set_title("grain velocity (layer means)")
    if rows:
        a1.legend(fontsize=6, loc="best")
    save(fig, out, "profiles")


def fig_phase(t, out):
    marks = read(t, "phase_marks.csv")
    bounds = read(t, "boundaries.csv")
    bs = sorted({r["b"] for r in marks} | {r["b"] for r in bounds if finite(r["b"])})
    n = max(1, len(bs))
    fig, axes = plt.subplots(1, n, figsize=(6.2 * n, 4.3), squeeze=False)
    style = {"stopped": ("o", "tab:blue", "A: stopped"), "mobile": ("x", "tab:red", "A: never stopped"),
             "temporary": ("^", "tab:orange", "B: temporary motion"),
             "permanent": ("s", "k", "B: permanent motion (Θ_f)")}
    if not bs:
        no_data(axes[0][0], "no runs")
    for ax, b in zip(axes[0], bs):
        for kind, (m, c, lab) in style.items():
            pts = [r for r in marks if r["b"] == b and r["kind"] == kind and finite(r["re_p"], r["theta"])
                   and r["theta"] > 0 and r["re_p"] > 0]
            if pts:
                ax.scatter([r["re_p"] for r in pts], [r["theta"] for r in pts], marker=m,
                           facecolors="none" if m in "os^" else c, edgecolors=c if m in "os^" else None,
                           color=c, s=22, alpha=0.7, label=lab)
        # Θ_0 where it is estimated (enough runs, docs/analysis.md §6), else its bound: the lowest
        # mobilising Θ of any run, drawn apart so that a bound is not read as an estimate.
        estimated = {r["system"] for r in bounds if r["quantity"] == "theta_0" and finite(r["value"])}
        for q, c, lab in (("theta_c", "tab:blue", r"$\Theta_c$ (protocol A)"),
                          ("theta_0", "tab:green", r"$\Theta_0$ of the bed (lower quartile)"),
                          ("theta_0_min", "tab:olive", r"$\Theta_0$ bound: lowest mobilising Θ")):
            # the largest system of each Γ
            best = {}
            for r in bounds:
                if r["b"] != b or r["quantity"] != q or not finite(r["value"], r["re_p"]):
                    continue
                if q == "theta_0_min" and r["system"] in estimated:
                    continue
                k = r["gamma"]
                if k not in best or (r["n"], r["width"]) > (best[k]["n"], best[k]["width"]):
                    best[k] = r
            pts = sorted(best.values(), key=lambda r: r["re_p"])
            if pts:
                lo = [max(r["value"] - r["ci_lo"], 0) if finite(r["ci_lo"]) else 0 for r in pts]
                hi = [max(r["ci_hi"] - r["value"], 0) if finite(r["ci_hi"]) else 0 for r in pts]
                ax.errorbar([r["re_p"] for r in pts], [r["value"] for r in pts], yerr=[lo, hi],
                            color=c, lw=2, capsize=3, marker="D", ms=5, label=lab)
        # Each Γ is a diagonal Θ ∝ Re_p (Re_p = rep_factor Θ/Γ²): name it at its lowest mark.
        low = {}
        for r in marks:
            if r["b"] == b and finite(r["re_p"], r["theta"], r["gamma"]) and r["theta"] > 0 \
                    and r["re_p"] > 0 and (r["gamma"] not in low or r["theta"] < low[r["gamma"]]["theta"]):
                low[r["gamma"]] = r
        for gam, r in sorted(low.items()):
            ax.annotate(f"Γ = {gam:g}", (r["re_p"], r["theta"]), textcoords="offset points",
                        xytext=(5, -3), fontsize=7, color="0.3", ha="left", va="top")
        # The family's large-system Θ_0 (docs/analysis.md §1c) where it is resolved.
        fam = sorted((r for r in bounds if r["b"] == b and r["quantity"] == "theta_0_family"
                      and finite(r["value"], r["re_p"], r["ci_lo"], r["ci_hi"])),
                     key=lambda r: r["re_p"])
        if fam:
            ax.errorbar([r["re_p"] for r in fam], [r["value"] for r in fam],
                        yerr=[[max(r["value"] - r["ci_lo"], 0) for r in fam],
                              [max(r["ci_hi"] - r["value"], 0) for r in fam]],
                        color="tab:purple", lw=0, elinewidth=2, capsize=4, marker="*", ms=10,
                        label=r"$\Theta_0$, large-system value of the family")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"particle Reynolds number $\mathrm{Re}_p \propto \Theta/\Gamma^2$ "
                      "(docs/model.md)")
        ax.set_ylabel(r"Shields number $\Theta$")
        ax.set_title(f"b = {b:g}")
        legend_beside(ax)
    save(fig, out, "phase")


def stopping_fit(means, sysname):
    """The replica-mean fit of t_s − t_s0 of one bed (power_law_means.csv): x_c = Θ_c, else fitted;
    None where neither has an exponent."""
    for kind in ("theta_c", "fitted"):
        for f in means:
            if (f["system"] == sysname and f["scope"] == "system" and f["quantity"] == "t_stop_excess"
                    and f["critical_kind"] == kind and finite(f["exponent"], f["critical"], f["amplitude"])):
                return f
    return None


def draw_stopping_times(ax, t, runs):
    """t_s − t_s0 against Θ_c − Θ on log–log, as the literature plots it: each run (small), the
    replica means with their standard deviations, and the power law on the means (x_c = Θ_c, else
    fitted; docs/analysis.md §2b)."""
    means = read(t, "power_law_means.csv")
    mpts = read(t, "power_law_mean_points.csv")
    bounds = read(t, "boundaries.csv")
    theta_c = {r["system"]: r["value"] for r in bounds if r["quantity"] == "theta_c" and finite(r["value"])}
    ex = [dict(r, system=f"G{r['gamma']:g}_b{r['b']:g}_n{r['n']:g}_W{r['width']:g}") for r in runs
          if r["protocol"] == "A" and finite(r["t_stop_excess"], r["theta"]) and r["theta"] > 0
          and r["t_stop_excess"] > 0]  # system: the label of shields analyze's Key
    drawn, why = 0, set()
    for (sysname,), rs in limit(by(ex, "system"), ax):
        fit = stopping_fit(means, sysname)
        xc = fit["critical"] if fit else theta_c.get(sysname, math.nan)
        if not finite(xc):
            why.add(f"{sysname}: no Θ_c")
            continue
        below = [r for r in rs if r["theta"] < xc]
        if not below:
            why.add(f"{sysname}: no stopped run below Θ_c")
            continue
        drawn += 1
        p = ax.plot([xc - r["theta"] for r in below], [r["t_stop_excess"] for r in below], ".",
                    ms=3, alpha=0.4)
        colour = p[0].get_color()
        m = [r for r in mpts if r["system"] == sysname and r["quantity"] == "t_stop_excess"
             and r["scope"] == "system" and finite(r["mean"], r["x"]) and r["x"] < xc and r["mean"] > 0]
        if m:
            ax.errorbar([xc - r["x"] for r in m], [r["mean"] for r in m],
                        yerr=[r["sd"] if finite(r["sd"]) else 0 for r in m], fmt="o", ms=5,
                        capsize=3, color=colour, mfc="none")
        label = rs[0]["system"] + (f": x_c = Θ_c = {xc:.3g}, no power-law fit" if not fit else "")
        if fit:
            d = sorted(xc - r["theta"] for r in below)
            grid = [d[0] * (d[-1] / d[0]) ** (k / 50) for k in range(51)] if d[0] > 0 else []
            ax.plot(grid, [fit["amplitude"] * x ** (-fit["exponent"]) for x in grid], "-",
                    color=colour)
            label = (f"{rs[0]['system']}: x_c = {xc:.3g} ({fit['critical_kind']}), exponent "
                     + with_interval(fit["exponent"], fit["exponent_lo"], fit["exponent_hi"]))
        ax.plot([], [], "-o", ms=4, mfc="none", color=colour, label=label)
    if not drawn:
        no_data(ax, "; ".join(sorted(why)) or "no stopped runs with a Θ = 0 reference")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"$\Theta_c - \Theta$")
    ax.set_ylabel(r"$t_s - t_{s0}$ / $\tau_s$ (runs; replica means ± sd)")
    ax.set_title("stopping times (protocol A)")
    if drawn:
        legend_beside(ax)


def fig_flow(t, out):
    flow = read(t, "flow_curves.csv")
    runs = read(t, "runs.csv")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(13, 4.3))
    if not flow:
        no_data(a1, "no protocol-A runs at Θ > 0")
    # A system is a line style and marker, a time a colour: two short legends, not one per curve.
    cmap = plt.get_cmap("viridis")
    markers = "osD^v<>"
    all_times = sorted({r["t"] for r in flow})
    colour = {tt: cmap(i / max(1, len(all_times) - 1)) for i, tt in enumerate(all_times)}
    systems = []
    for si, ((sysname,), rs) in enumerate(limit(by(flow, "system"), a1)):
        style = {"marker": markers[si % len(markers)], "ls": ["-", "--", ":", "-."][si % 4]}
        for tt in sorted({r["t"] for r in rs}):
            pts = [r for r in rs if r["t"] == tt]
            # mean over replicas at each Θ
            th = sorted({r["theta"] for r in pts})
            q = [sum(r["q"] for r in pts if r["theta"] == x) / sum(1 for r in pts if r["theta"] == x)
                 for x in th]
            a1.plot(th, q, ms=4, color=colour[tt], **style)
        systems.append(matplotlib.lines.Line2D([], [], color="0.3", ms=4, label=system_label(rs[0]),
                                               **style))
    a1.set_xlabel(r"Shields number $\Theta$")
    a1.set_ylabel(r"$\bar v_g N D / W$  (flux per width, $V_s$)")
    a1.set_title("protocol A flow curves")
    if flow:
        # The systems inside, top left: the flux rises with Θ, so that corner holds no data (a
        # second legend beside the panel would not be counted by tight_layout and would run
        # into the next panel).
        a1.add_artist(a1.legend(handles=systems, title="system", title_fontsize=6, fontsize=6,
                                loc="upper left"))
        a1.legend(handles=[matplotlib.lines.Line2D([], [], color=colour[tt], lw=2,
                                                   label=f"t = {tt:g} τ_s") for tt in all_times],
                  fontsize=6, loc="lower left", bbox_to_anchor=(1.02, 0.0), borderaxespad=0.0,
                  title="time of the flux", title_fontsize=6)
    draw_stopping_times(a2, t, runs)
    save(fig, out, "flow")


def fig_forces(t, out):
    rows = [r for r in read(t, "profiles.csv") if r["state"] == "static" and r["count"] > 0]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 4.5), sharey=True)
    if not rows:
        no_data(a1, "no static-bed profile")
        no_data(a2, "no static-bed profile")
    for (_, proto), rs in limit(by(rows, "system", "protocol"), a1):
        lab = f"{system_label(rs[0])} ({proto}, Θ={rs[0]['theta']:.3g})"
        line, = a1.plot([r["fluid_force"] for r in rs], [r["depth"] for r in rs], "-o", ms=3, label=lab)
        a2.plot([r["pressure"] for r in rs], [r["depth"] for r in rs], "-o", ms=3,
                color=line.get_color(), label=lab)
    for a in (a1, a2):
        a.axhline(0, color="0.6", lw=0.8, ls=":")
    a1.invert_yaxis()
    a1.set_ylabel(r"depth below the surface $y_{surf} - y$ / $D_s$")
    a1.set_xlabel(r"fluid force per grain $B(v_0 f(\phi) - v_x)$ / $m_s g'$")
    a2.set_xlabel(r"grain pressure $-\mathrm{tr}\,M/2$ / $m_s g'$")
    a1.set_title("fluid-force profile (static beds)")
    a2.set_title("pressure profile (static beds)")
    if rows:
        a1.legend(fontsize=6)
    save(fig, out, "forces")


def fig_failure(t, out):
    hist = read(t, "failure_depth.csv")
    prof = [r for r in read(t, "profiles.csv") if r["state"] == "static" and r["protocol"] == "B"
            and r["count"] > 0 and finite(r["fluid_force_norm"])]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.5), sharey=True)
    if not hist:
        no_data(a1, "no failure depths (protocol B)")
    drawn = limit(by(hist, "system"), a1)
    for k, ((sysname,), rs) in enumerate(drawn):
        # Side by side within each bin (system k in the k-th slice of its height), so that the
        # histograms of several systems neither hide nor tint one another.
        share = 1.0 / len(drawn)
        lo = [r["bin_lo"] + (r["bin_hi"] - r["bin_lo"]) * share * k for r in rs]
        wd = [(r["bin_hi"] - r["bin_lo"]) * share for r in rs]
        a1.barh(lo, [r["density"] for r in rs], height=wd, align="edge",
                label=f"{system_label(rs[0])} ({int(rs[0]['n_inside'])} runs)")
    a1.set_xlabel(r"$p_f(y_f)$ / $D_s^{-1}$")
    a1.set_ylabel(r"failure depth $y_f$ / $D_s$")
    a1.set_title("failure-depth distribution")
    if not prof:
        no_data(a2, "no static protocol-B profile")
    for (sysname,), rs in limit(by(prof, "system"), a2):
        a2.plot([r["fluid_force_norm"] for r in rs], [r["depth"] for r in rs], "-o", ms=3,
                label=system_label(rs[0]))
    a2.set_xlabel(r"fluid force / its surface value $f(y)/f(0)$")
    a2.set_title("fluid-force profile")
    a1.invert_yaxis()
    for a in (a1, a2):
        a.axhline(0, color="0.6", lw=0.8, ls=":")
        if a.get_legend_handles_labels()[0]:
            legend_beside(a)
    save(fig, out, "failure")


def preferred_fits(rows):
    """Per system, the collapse rows of one location kind: theta_c, else theta_0, else fitted."""
    out = {}
    for (sysname,), rs in by(rows, "system").items():
        for kind in ("theta_c", "theta_0", "fitted"):
            sel = [r for r in rs if r["location_kind"] == kind]
            if sel:
                out[sysname] = (kind, sel)
                break
    return out


def family_collapse_rows(t):
    """The samples of one family's Θ_f collapse: the first family, location theta_c, else theta_0,
    else fitted, sizes W_eff H_eff where the study's ξ gave them, else W H_eff; with its fit row."""
    col = [r for r in read(t, "weibull_family_collapse.csv") if r["sample"] == "theta_f"]
    fam = read(t, "weibull_family.csv")
    for (g, b), rs in by(col, "gamma", "b").items():
        for kind in ("theta_c", "theta_0", "fitted"):
            for measure in ("W_eff H_eff", "W H_eff"):
                sel = [r for r in rs if r["location_kind"] == kind and r["size_measure"] == measure]
                fit = [f for f in fam if f["gamma"] == g and f["b"] == b and f["sample"] == "theta_f"
                       and f["location_kind"] == kind and f["size_measure"] == measure]
                if sel and fit:
                    return sel, fit[0]
    return [], None


def draw_family_collapse(ax, t, colour_of):
    """Every size of a family on one line: −ln(1 − C) against M ((Θ_f − Θ_loc)/β_1)^α with one α
    and Θ_loc (the collapse fit of weibull_family.csv)."""
    rows, fit = family_collapse_rows(t)
    if not rows:
        no_data(ax, "no family collapse fit")
        return
    spare = [c for c in plt.rcParams["axes.prop_cycle"].by_key()["color"]
             if c not in colour_of.values()]
    for (sysname,), rs in limit(by(rows, "system"), ax):
        if sysname not in colour_of:
            colour_of[sysname] = spare.pop(0) if spare else None
        ax.plot([r["scaled_pow_alpha"] for r in rs], [r["minus_log_survival"] for r in rs], "o",
                ms=4, color=colour_of[sysname], label=system_label(rs[0]))
    xs = [r["scaled_pow_alpha"] for r in rows if r["scaled_pow_alpha"] > 0]
    if xs:
        g = [min(xs) * 0.8, max(xs) * 1.25]
        ax.plot(g, g, "k--", lw=1, label="weakest link: $-\\ln(1-C) = M z^\\alpha$")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.legend(fontsize=6, loc="upper left")
    ax.set_xlabel(r"$M\,((\Theta_f - \Theta_{loc})/\beta_1)^\alpha$, $M$ = " + fit["size_measure"])
    ax.set_ylabel(r"$-\ln(1 - C)$")
    lr = f"LR p={fit['lr_p_value']:.2g}" if finite(fit["lr_p_value"]) else "LR: 1 size"
    ax.set_title(rf"family collapse Γ={fit['gamma']:g}: $\alpha$="
                 + with_interval(fit["alpha"], fit["alpha_lo"], fit["alpha_hi"])
                 + rf", $\Theta_{{loc}}$={fit['location']:.3g} ({fit['location_kind']}), {lr}",
                 fontsize=8)


def fig_weibull(t, out):
    col = read(t, "weibull_collapse.csv")
    wt = read(t, "weibull.csv")
    es = read(t, "effective_size.csv")
    pts = [r for r in read(t, "power_law_points.csv") if r["quantity"] == "mobilization_time"]
    pls = read(t, "power_laws.csv")
    bounds = read(t, "boundaries.csv")
    fig, axes = plt.subplots(2, 2, figsize=(10, 11))
    (a1, a2), (a3, a4) = axes
    fits = preferred_fits(col)
    if not fits:
        no_data(a1, "no Weibull fit")
        no_data(a2, "no Weibull fit")
    # One colour per system in every panel; the legends of the first panel and of t_m name them.
    colour_of = {}
    for sysname, (kind, rs) in list(fits.items())[:MAX_SYSTEMS]:
        rs = sorted(rs, key=lambda r: r["theta_f"])
        w = [f for f in wt if f["system"] == sysname and f["location_kind"] == kind][0]
        p = a1.plot([r["theta_f"] for r in rs], [r["empirical_cdf"] for r in rs], "o", ms=4)
        colour_of[sysname] = p[0].get_color()
        lo, hi = w["location"], max(r["theta_f"] for r in rs) * 1.3
        grid = [lo + (hi - lo) * k / 200 for k in range(1, 201)]
        a1.plot(grid, [1 - math.exp(-(((x - w["location"]) / w["beta"]) ** w["alpha"])) for x in grid],
                "-", marker="o", ms=4, markevery=[], color=p[0].get_color(),
                label=rf"{system_label(rs[0])}: $\Theta_{{loc}}$={w['location']:.3g} ({kind}), "
                      + r"$\alpha$=" + with_interval(w["alpha"], w["alpha_lo"], w["alpha_hi"]))
    a1.set_xlabel(r"failure Shields number $\Theta_f$")
    a1.set_ylabel(r"$C(\Theta_f)$ (median ranks)")
    a1.set_title("Θ_f: data (points), Weibull ML fits (lines)")
    if fits:
        legend_below(a1)
    draw_family_collapse(a2, t, colour_of)
    good = [r for r in es if finite(r["m_eff"], r["excess"]) and r["excess"] > 0]
    if not good:
        why = {r["note"] for r in es if isinstance(r.get("note"), str) and r["note"]}
        no_data(a3, "; ".join(sorted(why)) or "no effective size (needs a ξ fit)")
    for (g, b), rs in by(good, "gamma", "b").items():
        rs = sorted(rs, key=lambda r: r["m_eff"])
        p = a3.errorbar([r["m_eff"] for r in rs], [r["excess"] for r in rs],
                        yerr=[r["theta_f_se"] if finite(r["theta_f_se"]) else 0 for r in rs], fmt="o",
                        capsize=3, label=rf"Γ={g:g}, b={b:g}, $\Theta_{{loc}}$ = {rs[0]['location_kind']}")
        a3.plot([r["m_eff"] for r in rs], [r["model_excess"] for r in rs], "-", color=p[0].get_color(),
                label=rf"$C M_{{eff}}^{{-1/\alpha}}$, $\alpha$={rs[0]['alpha']:.2f}")
    if good:
        a3.set_xscale("log")
        a3.set_yscale("log")
        a3.legend(fontsize=6)
    a3.set_xlabel(r"$M_{eff} = W_{eff} H_{eff} / D^2$")
    a3.set_ylabel(r"$\bar\Theta_f - \Theta_{loc}$")
    a3.set_title("effective-size scaling")
    theta0 = {r["system"]: r["value"] for r in bounds if r["quantity"] == "theta_0"}
    tm = [r for r in pts if finite(theta0.get(r["system"], math.nan)) and r["x"] > theta0[r["system"]]]
    if not tm:
        no_data(a4, "no t_m above Θ_0")
    for (sysname,), rs in limit(by(tm, "system"), a4):
        t0 = theta0[sysname]
        p = a4.plot([r["x"] - t0 for r in rs], [r["y"] for r in rs], "o", ms=4,
                    color=colour_of.get(sysname))
        label = system_label(rs[0]) + ": no power-law fit"
        for f in pls:
            if (f["system"] == sysname and f["quantity"] == "mobilization_time"
                    and f["critical_kind"] == "theta_0" and finite(f["exponent"])):
                xs = sorted(r["x"] - t0 for r in rs)
                grid = [xs[0] * (xs[-1] / xs[0]) ** (k / 50) for k in range(51)]
                a4.plot(grid, [f["amplitude"] * x ** (-f["exponent"]) for x in grid], "-",
                        color=p[0].get_color())
                label = (f"{system_label(rs[0])}: exponent "
                         + with_interval(f["exponent"], f["exponent_lo"], f["exponent_hi"]))
        # one entry per system: its points (marker) and fit (line)
        a4.plot([], [], "-o", ms=4, color=p[0].get_color(), label=label)
    if tm:
        a4.set_xscale("log")
        a4.set_yscale("log")
        legend_below(a4)
    a4.set_xlabel(r"$\Theta_f - \Theta_0$")
    a4.set_ylabel(r"mobilisation time $t_m$ / $\tau_s$")
    a4.set_title("divergence of t_m")
    save(fig, out, "weibull")


def draw_zeta(ax, t):
    """The study's ξ: ζ = W_eff/W from each size with C fixed by the largest width, against W, and
    1 − exp(−W/(ξD)) (finite_size_study.csv, finite_size_zeta.csv)."""
    zs = [r for r in read(t, "finite_size_zeta.csv") if finite(r["zeta"])]
    fits = read(t, "finite_size_study.csv")
    ax.set_xlabel(r"$W/D$")
    ax.set_ylabel(r"$\zeta = C^\alpha (\bar\Theta_f - \Theta_{loc})^{-\alpha} D^2/(H_{eff} W)$")
    ax.set_title("ξ as the study: C fixed, ζ(W) = 1 − exp(−W/ξD)")
    if not zs:
        notes = [f"Γ={f['gamma']:g}: {f['note']}" for f in fits if isinstance(f["note"], str)]
        no_data(ax, "; ".join(notes) or "no study ξ fit")
        return
    for (g, b), rs in by(zs, "gamma", "b").items():
        rs = sorted(rs, key=lambda r: r["width"])
        f = [x for x in fits if x["gamma"] == g and x["b"] == b][0]
        p = ax.errorbar([r["width"] for r in rs], [r["zeta"] for r in rs],
                        yerr=[r["zeta_se"] for r in rs], fmt="o", capsize=3,
                        label=rf"Γ={g:g}, b={b:g}: C from W={f['prefactor_width']:g}")
        if finite(f["xi"]) and f["xi"] > 0:
            w = [rs[0]["width"] * (f["prefactor_width"] / rs[0]["width"]) ** (k / 50) for k in range(51)]
            ax.plot(w, [1 - math.exp(-x / f["xi"]) for x in w], "-", color=p[0].get_color(),
                    label=r"$\xi$=" + with_interval(f["xi"], f["xi_lo"], f["xi_hi"], 3))
        elif finite(f["xi_lo"], f["xi_hi"]):
            ax.plot([], [], "-", color=p[0].get_color(),
                    label=rf"$\xi$ unresolved, in [{f['xi_lo']:.3g}, {f['xi_hi']:.3g}]")
    ax.axhline(1, color="0.6", lw=0.8, ls=":")
    ax.set_xscale("log")
    ax.legend(fontsize=6)


def fig_finite_size(t, out):
    es = read(t, "effective_size.csv")
    fs = read(t, "finite_size_fit.csv")
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(15, 4.3))
    draw_zeta(a3, t)
    good = [r for r in es if finite(r["mean_theta_f"], r["location"]) and r["mean_theta_f"] > r["location"]]
    if not good:
        no_data(a1, "no system with Θ̄_f above Θ_loc")
        no_data(a2, "no system with Θ̄_f above Θ_loc")
    notes = []
    for (g, b), rs in by(good, "gamma", "b").items():
        rs = sorted(rs, key=lambda r: r["width"])
        se = [r["theta_f_se"] if finite(r["theta_f_se"]) else 0 for r in rs]
        raw = [r["width"] * r["h_eff"] for r in rs]
        p = a1.errorbar(raw, [r["mean_theta_f"] - r["location"] for r in rs], yerr=se, fmt="o",
                        capsize=3, label=rf"Γ={g:g}, b={b:g}")
        for r, x in zip(rs, raw):
            a1.annotate(f"W={r['width']:g}", (x, r["mean_theta_f"] - r["location"]), fontsize=6,
                        xytext=(5, -3), textcoords="offset points", ha="left", va="top")
        fit = [f for f in fs if f["gamma"] == g and f["b"] == b]
        if any(finite(r["m_eff"]) for r in rs) and fit and finite(fit[0]["prefactor"]):
            f = fit[0]
            # A resolved ξ with its interval; else the ξ → 0 limit (W_eff = W) the fit admits.
            xi_text = (rf"$\xi$={f['xi']:.3g} [{f['xi_lo']:.3g}, {f['xi_hi']:.3g}]"
                       if finite(f["xi"]) else
                       (rf"$\xi$ < {f['xi_hi']:.3g} (W$_{{eff}}$ = W)" if finite(f["xi_hi"])
                        else r"$\xi$ unconstrained (W$_{eff}$ = W)"))
            a2.errorbar([r["m_eff"] for r in rs], [r["mean_theta_f"] - r["location"] for r in rs],
                        yerr=se, fmt="o", capsize=3, color=p[0].get_color(), label=rf"Γ={g:g}, b={b:g}")
            ms = sorted(r["m_eff"] for r in rs)
            grid = [ms[0] * (ms[-1] / ms[0]) ** (k / 50) for k in range(51)] if ms[-1] > ms[0] else ms
            a2.plot(grid, [f["prefactor"] * m ** (-1 / f["alpha"]) for m in grid], "-",
                    color=p[0].get_color(),
                    label=rf"fit: {xi_text}, "
                          rf"$\alpha$={f['alpha']:.2f}, $\Theta_{{loc}}$={f['location_kind']}")
        else:
            note = fit[0]["note"] if fit else "no fit"
            notes.append(f"ξ not fitted for Γ={g:g}, b={b:g}:\n{note}")
    if good and not a2.get_legend_handles_labels()[0]:
        no_data(a2, "\n".join(notes))
    for a in (a1, a2):
        if a.get_legend_handles_labels()[0]:
            a.set_xscale("log")
            a.set_yscale("log")
            a.legend(fontsize=6)
        a.set_ylabel(r"$\bar\Theta_f - \Theta_{loc}$")
    a1.set_xlabel(r"$W H_{eff} / D^2$ (no width correction)")
    a2.set_xlabel(r"$M_{eff} = W (1 - e^{-W/\xi D}) H_{eff} / D^2$")
    a1.set_title("mean failure Θ against bed size")
    a2.set_title("finite-size collapse (fitted ξ, or ξ → 0)")
    save(fig, out, "finite_size")


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--tables", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("figures", nargs="*", default=[])
    a = p.parse_args(argv)
    names = a.figures or FIGURES
    for n in names:
        if n not in FIGURES:
            raise InputError(f"unknown figure '{n}' (one of {', '.join(FIGURES)})")
    os.makedirs(a.out, exist_ok=True)
    for n in names:
        globals()["fig_" + n](a.tables, a.out)
        print(f"figure {n}: {os.path.join(a.out, n)}.png, .pdf")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except InputError as e:
        print(f"make_figures.py: error: {e}", file=sys.stderr)
        sys.exit(2)
