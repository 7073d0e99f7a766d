#!/usr/bin/python3
"""The factor study's second stage (docs/factors.md, "What it can resolve"): from the tables of
`shields analyze` over the first stage, a protocol-A plan that adds Θ values `--step` apart
inside each arm's Θ_c interval, per Γ and arm, on the first stage's beds.

    refine.py TABLES --base examples/factors/cessation.toml --out PLAN [--step 0.01]

For every protocol-A system of TABLES/boundaries.csv with a Θ_c (quantity theta_c) the new Θ
are the multiples of STEP strictly inside the range where Θ_c can lie that the system has not
run yet: between the sampled neighbours where the stopped and mobile runs are separated (methods
gap_midpoint and tie: value ± std_error), its 95 % interval where they overlap (logistic)
(TABLES/runs.csv); its arm comes from the label's suffix (docs/factors.md: `_mu<μ>` sets
model.friction, `_turb` turbulence.fluctuations = "random_walk"). PLAN is BASE's text up to its
first [[axis]] (so the same seed, seeds = "shared", replicas, bed and horizon: replica r starts
from the same placement as in the first stage) with `-refine` added to the sweep's name and one
axis over (model.friction, turbulence.fluctuations, model.gamma, model.theta) holding the new
points. Where Θ_c lies above every sampled Θ (an interval open above: every bed stopped), the
grid is extended upward instead, by 4 values 10 STEP apart, to bracket it (a later stage can
refine that bracket); a system with no interval at all is named in a comment. Sweep PLAN into a directory of its
own and analyse it together with the first stage's:
    shields analyze runs/factors/cessation runs/factors/refine runs/factors/onset -o ...
Where no interval holds an untried Θ, nothing is written and the exit status is 0 (the first
stage resolves Θ_c to STEP already). Exit status 0; 2 when a table or BASE cannot be read, BASE has no [[axis]] or keys after its
axes, a label has an unknown suffix, or PLAN exists (nothing is overwritten)."""
import argparse
import math
import re
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "protocol_b"))
from compare_permanence import InputError, read_csv  # noqa: E402

SEPARATED = ("gap_midpoint", "tie")  # Θ_c's methods whose classes do not overlap
EXTEND = 4  # values added above a Θ_c that lies above every sampled Θ
LABEL = re.compile(r"^G(?P<gamma>[0-9.eE+-]+)_b[^_]+_n[0-9]+_W[0-9.eE+-]+"
                   r"(?:_mu(?P<mu>[0-9.eE+-]+))?(?P<turb>_turb)?$")


def arm(label):
    m = LABEL.match(label)
    if m is None:
        raise InputError(f"system {label}: not a prescribed-fluid label with the factor "
                         "study's suffixes (docs/factors.md)")
    return float(m.group("mu") or 0.0), "random_walk" if m.group("turb") else "off"


def new_thetas(lo, hi, done, step):
    """Multiples of step strictly inside (lo, hi), rounded to 12 digits, not in done."""
    k0, k1 = math.floor(lo / step) + 1, math.ceil(hi / step) - 1
    out = []
    for k in range(max(k0, 1), k1 + 1):
        theta = float(f"{k * step:.12g}")
        if lo < theta < hi and all(abs(theta - d) > 1e-9 for d in done):
            out.append(theta)
    return out


def points(tables, step):
    """([(μ, fluctuations, Γ, Θ)], [labels without Θ_c], [labels extended upward]) from the
    first stage's tables."""
    done = {}
    for r in read_csv(tables, "runs.csv"):
        if r["protocol"] == "A" and r["role"] == "cessation":
            done.setdefault(r["system"], set()).add(float(r["theta"]))
    out, missing, extended = [], [], []
    for r in read_csv(tables, "boundaries.csv"):
        if r["quantity"] != "theta_c":
            continue
        mu, fluctuations = arm(r["system"])
        lo, hi = (float(r[k]) if r[k] else math.nan for k in ("ci_lo", "ci_hi"))
        if r.get("method") in SEPARATED and r.get("std_error") and r.get("value"):
            # Classes separated: Θ_c lies between the sampled neighbours, value ± std_error
            # (docs/analysis.md §3), narrower than the 95 % interval drawn from that half-gap.
            value, se = float(r["value"]), float(r["std_error"])
            lo, hi = value - se, value + se
        spacing = step
        if math.isfinite(lo) and not math.isfinite(hi):
            # Θ_c above every sampled Θ (every bed stopped): extend the grid upward instead,
            # EXTEND values 10 steps apart, to bracket it first.
            spacing = 10 * step
            hi = lo + (EXTEND + 0.5) * spacing
            extended.append(r["system"])
        elif not (math.isfinite(lo) and math.isfinite(hi)):
            missing.append(r["system"])
            continue
        out += [(mu, fluctuations, float(r["gamma"]), t)
                for t in new_thetas(lo, hi, done.get(r["system"], ()), spacing)]
    return out, missing, extended


def plan_text(base, new, missing, extended):
    try:
        text = Path(base).read_text(encoding="utf-8")
    except OSError as e:
        raise InputError(f"cannot read {base}: {e.strerror}")
    head, sep, axes = text.partition("\n[[axis]]")
    if not sep:
        raise InputError(f"{base}: no [[axis]] to replace")
    if re.search(r"^\[(?!\[axis\]\])", axes, re.M):
        raise InputError(f"{base}: a section follows its axes; put the axes last")
    head, n = re.subn(r'^(name\s*=\s*")([^"]*)(")', r"\1\2-refine\3", head, count=1, flags=re.M)
    if n != 1:
        raise InputError(f"{base}: no [sweep] name")
    lines = [head.rstrip("\n"), ""]
    lines += [f"# no Θ_c in the first stage, not refined: {m}" for m in missing]
    lines += [f"# Θ_c above every sampled Θ, the grid extended upward: {m}" for m in extended]
    lines += ["[[axis]]",
              'params = ["model.friction", "turbulence.fluctuations", "model.gamma", "model.theta"]',
              "values = ["]
    lines += [f'  [{mu:g}, "{f}", {g:g}, {t:g}],' for mu, f, g, t in sorted(new)]
    lines += ["]", ""]
    return "\n".join(lines)


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("tables")
    p.add_argument("--base", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--step", type=float, default=0.01)
    a = p.parse_args(argv)
    if not a.step > 0:
        print("refine.py: --step must be positive", file=sys.stderr)
        return 2
    try:
        if Path(a.out).exists():
            raise InputError(f"{a.out} exists; not overwritten")
        new, missing, extended = points(a.tables, a.step)
        if not new:
            print(f"refine.py: no Θ to add (no Θ_c interval in {a.tables} holds an untried "
                  f"multiple of {a.step:g}); no plan written", file=sys.stderr)
            return 0
        text = plan_text(a.base, new, missing, extended)
        with open(a.out, "x", encoding="utf-8") as f:
            f.write(text)
    except (InputError, FileExistsError) as e:
        print(f"refine.py: {e}", file=sys.stderr)
        return 2
    print(f"refine.py: {len(new)} points into {a.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
