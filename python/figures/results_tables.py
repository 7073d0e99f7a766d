#!/usr/bin/python3
"""Markdown tables of a reproduction's results, read from the tables of `shields analyze`.

    results_tables.py --tables DIR/tables [--out FILE]

prints (or writes to FILE) the study's numbers per family (results_headline.py), the boundaries (Θ_c from protocol A and from the t_s fit, Θ_0, its
bound and the mean first-mobilising Θ of protocol B), the Weibull fits per system and the collapse
of each family, the power-law fits (per run and on replica means), the finite-size fits (joint and
as the study),
the effective heights, the failure depths and the velocity ratios, every number with the interval
`shields analyze` computed (docs/analysis.md §6); docs/reproduction.md's Results are made with
it. Only the standard library is used. Exit status: 0; 2 when a table is missing or unreadable.
"""
import argparse
import math
import sys
from pathlib import Path

from results_format import fail, g, interval, num, read, short, table
from results_headline import headline


def boundaries(tables):
    by = {}
    for r in read(tables, "boundaries.csv"):
        by.setdefault(r["system"], {})[r["quantity"]] = r
    rows = []
    for system, q in by.items():
        def cell(name, with_method=False):
            r = q.get(name)
            if r is None:
                return "—"
            if math.isnan(num(r["value"])):
                return short(r["note"], 60) if r["note"] else "—"
            text = interval(r["value"], r["ci_lo"], r["ci_hi"])
            return f"{text}, {r['method']}" if with_method else text
        mean = q.get("theta_first_mobile_mean")
        mean_text = "—" if mean is None else f"{g(mean['value'])} ± {g(mean['std_error'], 2)}"
        n_a = q["theta_c"]["n_runs"] if "theta_c" in q else "—"
        if "theta_0_family" in q:
            regime = q.get("regime", {}).get("method", "")
            text = cell("theta_0_family", True) + (f"; regime {regime}" if regime else "")
            rows.append([system, "—", "—", "—", text, "—", "—"])
            continue
        rows.append([system, cell("theta_c", True), n_a, cell("theta_c_power_law"),
                     cell("theta_0"), cell("theta_0_min"), mean_text])
    return table(["system", "Θ_c (A) [95 %], method", "A runs", "Θ_c from the t_s fit [95 %]",
                  "Θ_0 (B) [95 %]: a bed's lower quartile, a family's large-system value",
                  "lowest mobilising Θ (a bound)",
                  "mean first-mobilising Θ ± se"], rows)


def families(tables):
    rows = []
    for r in read(tables, "weibull_family.csv"):
        if math.isnan(num(r["alpha"])):
            rows.append([r["system"], r["sample"], r["location_kind"], r["size_measure"], "—", "—",
                         r["n_sizes"], r["n_samples"], "—", short(r["note"], 80)])
            continue
        rows.append([r["system"], r["sample"], r["location_kind"], r["size_measure"],
                     interval(r["alpha"], r["alpha_lo"], r["alpha_hi"]),
                     interval(r["location"], r["location_lo"], r["location_hi"]), r["n_sizes"],
                     r["n_samples"], f"{g(r['lr_statistic'])} ({r['lr_dof']}), p = {g(r['lr_p_value'], 2)}",
                     short(r["note"], 60)])
    return table(["family", "sample", "location", "sizes M", "α [95 %]", "Θ_loc [95 %]", "sizes",
                  "n", "LR vs free β (dof)", "note"], rows)


def means_power_laws(tables):
    rows = []
    for r in read(tables, "power_law_means.csv"):
        if math.isnan(num(r["exponent"])):
            rows.append([r["system"], r["quantity"], r["critical_kind"], "—", "—", "—", "—", "—",
                         short(r["note"], 80)])
            continue
        same = "—" if math.isnan(num(r["same_p"])) else f"p = {g(r['same_p'], 2)} ({r['n_beds']} beds)"
        rows.append([r["system"], r["quantity"], r["critical_kind"],
                     interval(r["critical"], r["critical_lo"], r["critical_hi"]),
                     interval(r["exponent"], r["exponent_lo"], r["exponent_hi"]),
                     interval(r["offset"], r["offset_lo"], r["offset_hi"]),
                     f"{r['n_points']} ({r['n_excluded_points']} out, {r['n_censored_runs']} censored)",
                     same, short(r["note"], 60)])
    return table(["system or family", "quantity", "x_c", "x_c [95 %]", "exponent [95 %]",
                  "offset [95 %]", "means used", "same curves", "note"], rows)


def study_xi(tables):
    rows = []
    for r in read(tables, "finite_size_study.csv"):
        rows.append([f"Γ = {g(r['gamma'])}, b = {g(r['b'])}", r["location_kind"], g(r["location"]),
                     g(r["alpha"]), r["n_sizes"],
                     interval(r["prefactor"], r["prefactor_lo"], r["prefactor_hi"]),
                     g(r["prefactor_width"]), interval(r["xi"], r["xi_lo"], r["xi_hi"]),
                     g(r["chi2"]), r["dof"], short(r["note"])])
    return table(["family", "location", "Θ_loc", "α", "sizes", "C [95 %]", "C from W", "ξ [95 %]",
                  "χ²", "dof", "note"], rows)


def weibull(tables):
    rows = []
    for r in read(tables, "weibull.csv"):
        if math.isnan(num(r["alpha"])):
            rows.append([r["system"], r["location_kind"], g(r["location"]), "—", "—",
                         r["n_samples"], "—", short(r["note"], 110)])
            continue
        rows.append([r["system"], r["location_kind"], g(r["location"]),
                     interval(r["alpha"], r["alpha_lo"], r["alpha_hi"]),
                     interval(r["beta"], r["beta_lo"], r["beta_hi"]), r["n_samples"],
                     g(r["ks_statistic"], 2), ""])
    return table(["system", "location", "Θ_loc", "α [95 %]", "β [95 %]", "n", "KS D", "note"],
                 rows)


def power_laws(tables):
    rows = []
    for r in read(tables, "power_laws.csv"):
        if math.isnan(num(r["exponent"])):
            continue
        crit = f"{r['critical_kind']} = {g(r['critical'])}"
        lo = num(r["exponent_lo"])
        if r["critical_kind"] == "fitted" and num(r["critical"]) < 0:
            fit = "no divergence resolved: x_c fitted below 0"
        elif not lo > 0:  # the interval holds k = 0 (no divergence) or is open below
            fit = (f"no divergence resolved: the exponent's interval [{g(r['exponent_lo'])}, "
                   f"{g(r['exponent_hi'])}] holds 0")
        else:
            fit = interval(r["exponent"], r["exponent_lo"], r["exponent_hi"])
        rows.append([r["system"], r["quantity"], crit, fit,
                     r.get("n_points", r.get("points", ""))])
    return table(["system", "quantity", "x_c", "exponent [95 %]", "points"], rows)


def finite_size(tables):
    rows = []
    for r in read(tables, "finite_size_fit.csv"):
        xi = (interval(r["xi"], r["xi_lo"], r["xi_hi"]) if not math.isnan(num(r["xi"]))
              else (f"in [{g(r['xi_lo'])}, {g(r['xi_hi'])}]" if r["xi_lo"] else "—"))
        rows.append([f"Γ = {g(r['gamma'])}, b = {g(r['b'])}", r["location_kind"],
                     g(r["location"]), g(r["alpha"]), r["n_sizes"], xi,
                     interval(r["prefactor"], r["prefactor_lo"], r["prefactor_hi"]),
                     g(r["chi2"]), r["dof"], short(r["note"])])
    return table(["family", "location", "Θ_loc", "α", "sizes", "ξ [95 %]", "C [95 %]", "χ²",
                  "dof", "note"], rows)


def sizes(tables):
    rows = []
    for r in read(tables, "effective_size.csv"):
        rows.append([r["system"], f"{g(r['h_eff'])} ± {g(r['h_eff_se'], 2)}",
                     f"{g(r['mean_theta_f'])} ± {g(r['theta_f_se'], 2)}", r["n_samples"],
                     g(r["m_eff"])])
    return table(["system", "H_eff ± se (D)", "mean Θ_f ± se", "n", "M_eff"], rows)


def failure_depths(tables):
    by = {}
    for r in read(tables, "failure_depth.csv"):
        lo, hi, count = num(r["bin_lo"]), num(r["bin_hi"]), num(r["count"])
        s = by.setdefault(r["system"], [0.0, 0.0])
        s[0] += count
        s[1] += count * 0.5 * (lo + hi)
    rows = [[system, int(n), g(total / n) if n else "—"] for system, (n, total) in by.items()]
    return table(["system", "failures", "mean depth from the bins (D)"], rows)


def velocity_ratios(tables):
    rows = []
    for r in read(tables, "velocity_ratios.csv"):
        rows.append([r["system"], r["source"], r["n_profiles"], g(r["surface_over_above"]),
                     g(r["bulk_over_above"]), g(r["bulk_over_surface"]), g(r["phi_surface"]),
                     g(r["phi_bulk"])])
    return table(["system", "source", "profiles", "v_a/v_0", "v_b/v_0", "v_b/v_a", "φ_surface",
                  "φ_bulk"], rows)


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--tables", required=True, type=Path)
    p.add_argument("--out", type=Path)
    a = p.parse_args(argv)
    parts = [("The study's numbers per family", headline), ("Boundaries", boundaries), ("Weibull fits of Θ_f", weibull),
             ("Weibull collapse of each family", families),
             ("Power laws", power_laws), ("Power laws on replica means", means_power_laws),
             ("Finite-size fits (C and ξ together)", finite_size),
             ("ξ as the study (C from the largest width)", study_xi),
             ("Effective sizes", sizes), ("Failure depths", failure_depths),
             ("Velocity ratios (v_0: fluid above the bed, v_a: surface, v_b: bulk)",
              velocity_ratios)]
    text = "\n\n".join(f"**{title}**\n\n{fn(a.tables)}" for title, fn in parts) + "\n"
    if a.out:
        a.out.write_text(text, encoding="utf-8")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except KeyError as e:
        fail(f"a table lacks the column {e}")
