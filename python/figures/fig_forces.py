"""The forces figure: the static beds' fluid-force and pressure profiles."""
from figures_common import by, limit, no_data, read, save, system_label

import matplotlib.pyplot as plt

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
