"""The failure figure: failure depths against the fluid-force profile."""
from figures_common import by, finite, legend_beside, limit, no_data, read, save, system_label

import matplotlib.pyplot as plt

def fig_failure(t, out):
    hist = read(t, "failure_depth.csv")
    prof = [r for r in read(t, "profiles.csv") if r["state"] == "static" and r["role"] == "onset"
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
