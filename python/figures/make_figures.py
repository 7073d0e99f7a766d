#!/usr/bin/python3
"""Draw the figures of docs/reproduction.md from the tidy tables of `shields analyze`.

    make_figures.py --tables DIR --out DIR [FIGURE ...]

FIGURE is one of profiles, phase, flow, forces, failure, weibull, finite_size (default: all).
Each figure is written as FIGURE.png (150 dpi) and FIGURE.pdf. The script reads only the CSV
tables written by `shields analyze` (docs/analysis.md §6); a panel whose table has no rows says so
in the panel instead of drawing anything. Exit status: 0 on success, 2 on bad input.
"""

import argparse
import os
import sys

import figures_common  # noqa: F401 (sets the Agg back end before any figure module loads)
import fig_failure
import fig_finite_size
import fig_flow
import fig_forces
import fig_phase
import fig_profiles
import fig_weibull
from figures_common import FIGURES, InputError

# One module per figure (python/figures/fig_<name>.py), each with its draw function.
DRAW = {"profiles": fig_profiles.fig_profiles, "phase": fig_phase.fig_phase,
        "flow": fig_flow.fig_flow, "forces": fig_forces.fig_forces,
        "failure": fig_failure.fig_failure, "weibull": fig_weibull.fig_weibull,
        "finite_size": fig_finite_size.fig_finite_size}
assert list(DRAW) == FIGURES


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
        DRAW[n](a.tables, a.out)
        print(f"figure {n}: {os.path.join(a.out, n)}.png, .pdf")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except InputError as e:
        print(f"make_figures.py: error: {e}", file=sys.stderr)
        sys.exit(2)
