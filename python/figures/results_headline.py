"""The study's numbers of each family (Γ, b), one row each, from the tables of `shields analyze`
(docs/analysis.md §6): Θ_c of protocol A, Θ_0 with the estimator that gave it and the regime the
data decided (§1c), α of the Θ_f collapse at the location the regime calls for and with the
location fitted (§1b), the exponent of the mobilisation time's divergence (§2b) and ξ or its
bound (§4). A cell whose fit is missing or unresolved says why instead of giving a number."""
import math

from results_format import g, interval, num, read, short, table


def _value(r, digits=3):
    """The row's value with its interval, or why there is none."""
    if r is None:
        return "—"
    if not math.isnan(num(r.get("value"))):
        return interval(r["value"], r["ci_lo"], r["ci_hi"], digits)
    return short(r.get("note", ""), 70) or "—"


def _alpha(r):
    if r is None:
        return "—"
    if math.isnan(num(r["alpha"])):
        return short(r["note"], 70) or "—"
    lr = "" if math.isnan(num(r["lr_p_value"])) else f", LR p = {g(r['lr_p_value'], 2)}"
    return (f"{interval(r['alpha'], r['alpha_lo'], r['alpha_hi'])} at Θ_loc "
            f"{interval(r['location'], r['location_lo'], r['location_hi'])}{lr}")


def _xi(r):
    if r is None:
        return "—"
    if not math.isnan(num(r["xi"])):
        return interval(r["xi"], r["xi_lo"], r["xi_hi"])
    if not math.isnan(num(r["xi_hi"])):
        return f"unresolved: ξ < {g(r['xi_hi'])} (a bound)"
    return short(r["note"], 70) or "—"


def _exponent(r):
    if r is None:
        return "—"
    if math.isnan(num(r["exponent"])):
        return short(r["note"], 70) or "—"
    return (f"{interval(r['exponent'], r['exponent_lo'], r['exponent_hi'])} at x_c "
            f"{interval(r['critical'], r['critical_lo'], r['critical_hi'])}")


def headline(tables):
    bounds = read(tables, "boundaries.csv")
    fam = {r["system"]: {} for r in bounds if r["quantity"] == "theta_0_family"}
    key = {}  # (gamma, b) of each family
    for r in bounds:
        if r["system"] in fam:
            fam[r["system"]][r["quantity"]] = r
            key[r["system"]] = (r["gamma"], r["b"])
    # Θ_c and the bed's own Θ_0 of the family's protocol-A system (the most A runs)
    bed = {}
    for r in bounds:
        if r["quantity"] == "theta_c" and r["system"] not in fam:
            k = (r["gamma"], r["b"])
            if k not in bed or num(r["n_runs"]) > num(bed[k]["theta_c"]["n_runs"]):
                bed[k] = {"theta_c": r}
    for r in bounds:
        k = (r["gamma"], r["b"])
        if k in bed and r["system"] == bed[k]["theta_c"]["system"]:
            bed[k][r["quantity"]] = r
    collapse = {(r["system"], r["location_kind"]): r for r in read(tables, "weibull_family.csv")
                if r["sample"] == "theta_f" and r["size_measure"] == "W H_eff"}
    tm = {r["system"]: r for r in read(tables, "power_law_means.csv")
          if r["scope"] == "family" and r["quantity"] == "mobilization_time"}
    xi = {(r["gamma"], r["b"]): r for r in read(tables, "finite_size_fit.csv")}
    rows = []
    for system, q in fam.items():
        k = key[system]
        regime = q.get("regime", {}).get("method", "undecided")
        # at high Re_p Θ_0 is the fitted collapse's location: α there is the fitted-location α
        where = {"low_re_p": "theta_c", "high_re_p": "fitted"}.get(regime)
        b = bed.get(k, {})
        theta_0 = _value(q["theta_0_family"])
        if not math.isnan(num(q["theta_0_family"]["value"])):
            theta_0 += f" ({q['theta_0_family']['method']})"
        own = b.get("theta_0")
        own_text = "—" if own is None else f"{_value(own)} (W = {g(own['width'])})"
        at = collapse.get((system, where))
        if where == "theta_c" and (at is None or math.isnan(num(at["alpha"]))) and \
                (system, "theta_c_profiled") in collapse:
            # a Θ_f below Θ_c's value: Θ_loc profiled within Θ_c's interval (docs/analysis.md §1b)
            at = collapse[(system, "theta_c_profiled")]
        rows.append([system, regime, _value(b.get("theta_c")), theta_0, own_text,
                     (_alpha(at) + (" (profiled within Θ_c's interval)"
                                    if at and at["location_kind"] == "theta_c_profiled" else ""))
                     if where else "no regime decided: no location to fit at",
                     _alpha(collapse.get((system, "fitted"))), _exponent(tm.get(system)),
                     _xi(xi.get(k))])
    return table(["family", "regime", "Θ_c (A) [95 %]", "Θ_0 of the family (estimator)",
                  "Θ_0 of the A bed (lower quartile)", "α at the regime's location (Θ_c low "
                  "Re_p, Θ_0 high Re_p)", "α, location fitted", "t_m exponent", "ξ (D)"], rows)
