#!/usr/bin/python3
"""A markdown table of the results the study's estimators changed (docs/analysis.md §1b, §2b, §4),
from two analyses of the same sweeps: OLD made by `shields analyze` before them (at ab6b686), NEW
by the current one.

    compare_estimators.py OLD_TABLES NEW_TABLES

Rows: Θ_0 (the minimum over runs before; the Weibull location and the family's after), α (the
size-weighted mean of the per-size fits before; the family collapse after), the power laws
(single runs before; replica means after) and ξ (C and ξ together before and after; the study's
ξ after). Only the standard library is used."""
import csv, math, sys
from pathlib import Path

def read(d, n):
    p = Path(d) / n
    return list(csv.DictReader(open(p))) if p.exists() else []

def f(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan

def g(x, d=3):
    v = f(x)
    if math.isnan(v): return "—"
    if math.isinf(v): return "∞" if v > 0 else "−∞"
    return f"{v:.{d}g}"

def iv(r, v, lo, hi):
    if r is None or math.isnan(f(r.get(v))): return "—"
    return f"{g(r[v])} [{g(r[lo])}, {g(r[hi])}]"

old, new = sys.argv[1], sys.argv[2]
rows = []
ob = {(r["system"], r["quantity"]): r for r in read(old, "boundaries.csv")}
nb = {(r["system"], r["quantity"]): r for r in read(new, "boundaries.csv")}
for (s, q), r in sorted(nb.items()):
    if q == "theta_0":
        rows.append([f"Θ_0, {s}", iv(ob.get((s, "theta_0")), "value", "ci_lo", "ci_hi") + " (minimum)",
                     iv(r, "value", "ci_lo", "ci_hi") + f" ({r['method']})", r["note"][:60] if math.isnan(f(r["value"])) else ""])
    if q == "theta_0_family":
        rows.append([f"Θ_0, family {s}", "— (none)", iv(r, "value", "ci_lo", "ci_hi"), r["note"][:60] if math.isnan(f(r["value"])) else ""])
# α: per-system fits averaged (old finite-size α) against the collapse
ofs = {(r["gamma"], r["b"]): r for r in read(old, "finite_size_fit.csv")}
nfs = {(r["gamma"], r["b"]): r for r in read(new, "finite_size_fit.csv")}
fam = read(new, "weibull_family.csv")
for k, r in sorted(nfs.items()):
    o = ofs.get(k, {})
    rows.append([f"α, Γ = {k[0]} (finite-size location {r['location_kind']})",
                 f"{g(o.get('alpha'))} at {o.get('location_kind', '—')} = {g(o.get('location'))} (size-weighted mean of per-size fits, no interval)",
                 f"{g(r['alpha'])} at {r['location_kind']} = {g(r['location'])} (collapse)", ""])
for r in fam:
    if r["sample"] != "theta_f": continue
    rows.append([f"collapse α, {r['system']}, Θ_loc {r['location_kind']}, M = {r['size_measure']}", "—",
                 f"{iv(r, 'alpha', 'alpha_lo', 'alpha_hi')}, Θ_loc {iv(r, 'location', 'location_lo', 'location_hi')}, LR p = {g(r['lr_p_value'], 2)} ({r['n_sizes']} sizes, {r['n_samples']} runs)",
                 r["note"][:60]])
# power laws
opl = {(r["system"], r["quantity"], r["critical_kind"]): r for r in read(old, "power_laws.csv")}
for r in read(new, "power_law_means.csv"):
    kind = r["critical_kind"]
    o = opl.get((r["system"], r["quantity"], "fitted" if kind == "fitted" else ("theta_c" if kind == "theta_c" else "theta_0")))
    old_text = "—" if o is None else f"{iv(o, 'exponent', 'exponent_lo', 'exponent_hi')} (single runs, x_c {o['critical_kind']} = {g(o['critical'])}, {o['n_points']} points)"
    if math.isnan(f(r["exponent"])):
        new_text = r["note"][:80]
    else:
        new_text = f"{iv(r, 'exponent', 'exponent_lo', 'exponent_hi')} (means, x_c = {iv(r, 'critical', 'critical_lo', 'critical_hi')}, {r['n_points']} means, {r['n_excluded_points']} left out, {r['n_censored_runs']} censored)"
        if r["offset"]: new_text += f", t_m0 = {iv(r, 'offset', 'offset_lo', 'offset_hi')}"
        if r["same_p"]: new_text += f", same curves p = {g(r['same_p'], 2)}"
    rows.append([f"{r['quantity']} exponent, {r['system']}, x_c {kind}", old_text, new_text, ""])
# ξ
for k, r in sorted(nfs.items()):
    o = ofs.get(k, {})
    rows.append([f"ξ (C and ξ together), Γ = {k[0]}", iv(o, 'xi', 'xi_lo', 'xi_hi') if o else "—",
                 iv(r, 'xi', 'xi_lo', 'xi_hi') if not math.isnan(f(r['xi'])) else f"in [{g(r['xi_lo'])}, {g(r['xi_hi'])}]", r["note"][:70]])
for r in read(new, "finite_size_study.csv"):
    rows.append([f"ξ as the study, Γ = {r['gamma']}", "— (none)",
                 f"{iv(r, 'xi', 'xi_lo', 'xi_hi')}, C = {iv(r, 'prefactor', 'prefactor_lo', 'prefactor_hi')} from W = {g(r['prefactor_width'])}", r["note"][:70]])
print("| result | before | after | note |\n|---|---|---|---|")
for r in rows:
    print("| " + " | ".join(c.replace("|", "/") for c in r) + " |")
