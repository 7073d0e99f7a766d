"""The flow figure: protocol A flow curves and stopping times against Θ_c − Θ."""
from figures_common import by, finite, legend_beside, limit, no_data, read, save, system_label, with_interval

import math

import matplotlib.lines
import matplotlib.pyplot as plt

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
          if r["role"] == "cessation" and finite(r["t_stop_excess"], r["theta"]) and r["theta"] > 0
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
