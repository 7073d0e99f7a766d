"""The profiles figure: fluid and grain velocity against height, static and mobile beds."""
from figures_common import by, limit, no_data, read, save, system_label

import matplotlib.pyplot as plt

def fig_profiles(t, out):
    rows = read(t, "profiles.csv")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 4.5), sharey=True)
    # Static and mobile beds of the cessation runs (protocol A) when there are any, else of the
    # onset runs (B); up to three systems, each with both states.
    role = "cessation" if any(r["role"] == "cessation" for r in rows) else "onset"
    rows = [r for r in rows if r["role"] == role]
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
