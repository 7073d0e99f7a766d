"""The finite-size figure: mean Θ_f against size, the collapse with ξ, the study's ζ(W)."""
from figures_common import by, finite, no_data, read, save, with_interval

import math

import matplotlib.pyplot as plt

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
