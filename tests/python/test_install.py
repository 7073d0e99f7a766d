"""`cmake --install` installs the package with the binary; the installed package imports, finds
that binary (for sweeps) and runs."""
import os
import subprocess
import sys

import pytest

BUILD = os.environ.get("SHIELDS_BUILD_DIR")
PYDIR = os.environ.get("SHIELDS_PYTHON_INSTALL_DIR")


@pytest.mark.skipif(not BUILD or not PYDIR, reason="needs the CTest environment")
def test_cmake_install_gives_an_importable_package(tmp_path):
    prefix = tmp_path / "prefix"
    subprocess.run([os.environ.get("CMAKE_COMMAND", "cmake"), "--install", BUILD, "--prefix",
                    str(prefix)], check=True, capture_output=True)
    site = prefix / PYDIR
    code = """
import os, shields
print(shields.__file__)
print(shields.executable())
sim = shields.Simulation(set={"system.n": 20, "system.width": 8.0})
sim.step(10)
print(sim.step_count)
"""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "SHIELDS_EXECUTABLE")}
    env["PYTHONPATH"] = str(site)
    p = subprocess.run([sys.executable, "-c", code], env=env, cwd=tmp_path, capture_output=True,
                       text=True)
    assert p.returncode == 0, p.stderr
    module, exe, steps = p.stdout.split()
    assert module == str(site / "shields" / "__init__.py")
    assert exe == str(prefix / "bin" / "shields") and os.access(exe, os.X_OK)
    assert steps == "10"


@pytest.mark.skipif(not BUILD or not PYDIR, reason="needs the CTest environment")
def test_the_installed_binary_renders_and_finds_its_plans_without_the_source_tree(tmp_path):
    # `shields render` runs share/shields/python/render.py and `shields reproduce` reads
    # share/shields/examples/reproduce beside the installed binary, from anywhere.
    prefix = tmp_path / "prefix"
    subprocess.run([os.environ.get("CMAKE_COMMAND", "cmake"), "--install", BUILD, "--prefix",
                    str(prefix)], check=True, capture_output=True)
    share = prefix / "share" / "shields"
    for f in ("python/render.py", "python/figures/make_figures.py",
              "python/figures/figures_common.py", "python/figures/fig_weibull.py",
              "python/figures/results_tables.py", "examples/reproduce/figures.toml",
              "examples/reproduce/smoke/onset.toml"):
        assert (share / f).is_file(), f
    exe = str(prefix / "bin" / "shields")
    env = {k: v for k, v in os.environ.items() if k not in ("SHIELDS_PYTHON_DIR",
                                                          "SHIELDS_REPRODUCE_DIR")}
    run = tmp_path / "run"
    (tmp_path / "tiny.toml").write_text("[system]\nn = 20\nwidth = 8.0\n[run]\nt_max = 0.5\n")
    subprocess.run([exe, "run", str(tmp_path / "tiny.toml"), "--out", str(run), "-q"], check=True,
                   env=env, cwd=tmp_path)
    png = tmp_path / "bed.png"
    p = subprocess.run([exe, "render", str(run), "--out", str(png)], env=env, cwd=tmp_path,
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert png.stat().st_size > 1000
    p = subprocess.run([exe, "reproduce", "all", "--scale", "smoke", "--dry-run"], env=env,
                       cwd=tmp_path, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert str(share / "examples" / "reproduce" / "smoke") in p.stdout + p.stderr
    # An explicit SHIELDS_PYTHON_DIR that holds no render.py is an error naming where it looked.
    p = subprocess.run([exe, "render", str(run), "--out", str(tmp_path / "b2.png")],
                       env=dict(env, SHIELDS_PYTHON_DIR="/nonexistent"), cwd=tmp_path,
                       capture_output=True, text=True)
    assert p.returncode == 2 and "/nonexistent/render.py" in p.stderr, p.stderr
