"""The formatting the results tables share (results_tables.py, results_headline.py): reading a
table of `shields analyze`, numbers with their intervals (a bound where the interval is open,
never a value), markdown tables. Only the standard library is used."""
import csv
import math
import sys


def fail(message):
    print(f"results_tables.py: {message}", file=sys.stderr)
    sys.exit(2)


def read(tables, name):
    path = tables / name
    try:
        with open(path, newline="", encoding="utf-8") as f:
            return list(csv.DictReader(f))
    except OSError as e:
        fail(f"cannot read {path}: {e.strerror}")


def num(s):
    try:
        return float(s)
    except (TypeError, ValueError):
        return math.nan


def g(s, digits=3):
    x = num(s)
    if math.isinf(x):
        return "∞" if x > 0 else "−∞"
    return "—" if math.isnan(x) else f"{x:.{digits}g}"


def interval(value, lo, hi, digits=3):
    """A value with its interval; an interval open on a side gives the bound it is, never a
    value (docs/analysis.md: a fit whose interval is open gives a bound)."""
    v, l, h = num(value), num(lo), num(hi)
    if math.isinf(l) and math.isinf(h):
        return "unresolved (interval open on both sides)"
    if math.isinf(l):
        return f"≤ {g(hi, digits)} (open below)"
    if math.isinf(h):
        return "—" if math.isnan(l) else f"≥ {g(lo, digits)} (open above)"
    if math.isnan(v):
        return "—"
    if math.isnan(l) and math.isnan(h):
        return g(value, digits)
    return f"{g(value, digits)} [{g(lo, digits)}, {g(hi, digits)}]"


def table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def short(note, limit=90):
    note = (note or "").replace("|", "/").replace("\n", " ")
    return note if len(note) <= limit else note[: limit - 1] + "…"
