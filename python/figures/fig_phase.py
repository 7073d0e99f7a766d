"""The phase diagram: Θ against Re_p per b, the runs' marks, Θ_c, Θ_0 and their intervals."""
from figures_common import finite, legend_beside, no_data, read, save

import matplotlib.pyplot as plt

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
