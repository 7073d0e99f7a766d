"""python/figures/make_figures.py on tables it cannot draw: a table of an older `shields analyze`
(without the role column the figures dispatch on) is refused with exit 2 and a message naming the
table and what to do, not a traceback; an unknown figure likewise."""
import os
import subprocess
import sys

from conftest import SOURCE

SCRIPT = os.path.join(SOURCE, "python", "figures", "make_figures.py")


def run(*args):
    return subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True,
                          timeout=120)


def test_a_table_without_the_role_column_is_refused_with_what_to_do(tmp_path):
    tables = tmp_path / "tables"
    tables.mkdir()
    (tables / "profiles.csv").write_text("system,gamma,b,n,width,density_ratio,galileo,state,"
                                         "protocol,run,t,theta,y,count\n")
    p = run("--tables", str(tables), "--out", str(tmp_path / "fig"), "profiles")
    assert p.returncode == 2, p.stderr
    assert "profiles.csv has no column role" in p.stderr
    assert "run it again" in p.stderr
    assert "Traceback" not in p.stderr


def test_an_unknown_figure_is_refused(tmp_path):
    p = run("--tables", str(tmp_path), "--out", str(tmp_path / "fig"), "nosuch")
    assert p.returncode == 2
    assert "unknown figure 'nosuch'" in p.stderr
