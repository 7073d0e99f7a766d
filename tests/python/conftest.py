"""Shared fixtures of the Python module's tests (run by CTest with PYTHONPATH=build/python)."""
import csv
import json
import os
import subprocess
import sys

import pytest

SOURCE = os.environ.get("SHIELDS_SOURCE_DIR",
                        os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
BINARY = os.environ.get("SHIELDS_BINARY", os.path.join(SOURCE, "build", "bin", "shields"))


def example(*parts):
    return os.path.join(SOURCE, "examples", *parts)


def cli(*args, check=True):
    """Runs the shields binary; returns the CompletedProcess (text)."""
    p = subprocess.run([BINARY, *map(str, args)], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"shields {' '.join(map(str, args))}: exit {p.returncode}\n{p.stderr}")
    return p


def cli_error(*args):
    """The message `shields` prints for bad input (exit status 2), without its prefix."""
    p = cli(*args, check=False)
    assert p.returncode == 2, (p.returncode, p.stderr)
    line = p.stderr.strip().splitlines()[-1]
    assert line.startswith("shields: error: "), line
    return line[len("shields: error: "):]


def write_csv(path, columns, rows):
    """A CSV table with a header; keys of a row outside columns are left out."""
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(r)


def read_bytes(path):
    with open(path, "rb") as f:
        return f.read()


def summary_without_timing(run_dir):
    with open(os.path.join(run_dir, "summary.json")) as f:
        s = json.load(f)
    s.pop("performance")
    return s


def assert_same_run(a, b, files=("config.toml", "timeseries.csv", "profiles.csv",
                                 "final_state.csv")):
    """Two run directories hold the same results, byte for byte (summary.json apart from its
    performance block)."""
    for f in files:
        assert read_bytes(os.path.join(a, f)) == read_bytes(os.path.join(b, f)), f
    assert summary_without_timing(a) == summary_without_timing(b)


def schedule_function(table, theta0):
    """A schedule=(every, fn) function giving the Θ of a run.theta_schedule table [t0, Θ0, t1, Θ1,
    ...] (theta0 before t0): None where Θ is already that."""
    def theta_of(state):
        want = theta0
        for t, theta in zip(table[::2], table[1::2]):
            if state.time >= t:
                want = theta
        return want if want != state.theta else None
    return theta_of


def run_python(code, **kw):
    """Starts `python3 -c code` with this process's environment (PYTHONPATH included)."""
    return subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


@pytest.fixture
def small_config(tmp_path):
    """A 120-grain bed at fixed Θ, short: a few thousand steps."""
    p = tmp_path / "small.toml"
    p.write_text("""
[system]
n = 120
width = 12.0
seed = 5

[model]
theta = 0.3
gamma = 0.25

[run]
protocol = "fixed"
t_max = 3.0

[output]
timeseries_interval = 0.5
profile_interval = 1.0
""")
    return str(p)
