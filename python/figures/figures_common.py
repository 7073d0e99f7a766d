#!/usr/bin/python3
"""What every figure of make_figures.py shares: reading the tables of `shields analyze`, grouping
rows, panels that say why they are empty, legends, log ticks and saving."""

import csv
import math
import os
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


# Columns the figures read that older `shields analyze` builds did not write.
REQUIRED = {"runs.csv": ("role",), "profiles.csv": ("role",)}


def read(tables, name):
    path = os.path.join(tables, name)
    if not os.path.exists(path):
        raise InputError(f"missing table {path} (run `shields analyze` first)")
    with open(path, newline="") as handle:
        reader = csv.DictReader(handle)
        rows = list(reader)
        missing = [c for c in REQUIRED.get(name, ()) if c not in (reader.fieldnames or [])]
    if missing:
        raise InputError(f"table {path} has no column {', '.join(missing)}: it was written by an "
                         "older `shields analyze`; run it again on the sweeps")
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
