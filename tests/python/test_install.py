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
