"""The Weibull figure: Θ_f with its fits, the family collapse, effective sizes and t_m."""
from figures_common import MAX_SYSTEMS, by, finite, legend_below, limit, no_data, read, save, system_label, with_interval

import math

import matplotlib.pyplot as plt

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
