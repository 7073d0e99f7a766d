"""The check of `pip install .` into a fresh venv, shared by test_pip_install.py (the CMake build
is this test's build tree, SHIELDS_CMAKE_BUILD_DIR) and test_pip_install_fresh.py (setup.py runs
CMake itself, in the copied source's build-pip/: label `long`)."""
import os
import shutil
import subprocess
import sys

BUILD = os.environ.get("SHIELDS_BUILD_DIR")
SOURCE = os.environ.get("SHIELDS_SOURCE_DIR")


def install_and_check(tmp_path, reuse_build):
    src = tmp_path / "src"
    shutil.copytree(SOURCE, src, ignore=shutil.ignore_patterns(".git", "build", "build-*", "out",
                                                               "__pycache__"))
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True)
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "SHIELDS_EXECUTABLE", "SHIELDS_PYTHON_DIR",
                        "SHIELDS_REPRODUCE_DIR", "SHIELDS_CMAKE_BUILD_DIR")}
    pip_env = {**env, "SHIELDS_CMAKE_BUILD_DIR": BUILD} if reuse_build else env
    p = subprocess.run([str(venv / "bin" / "pip"), "install", "--no-build-isolation", "--no-index",
                        "--no-deps", str(src)], env=pip_env,
                       cwd=tmp_path, capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr
    work = tmp_path / "work"
    work.mkdir()
    code = """
import os, shields
print(shields.__file__)
print(shields.executable())
r = shields.run(set={"system.n": 20, "system.width": 8.0, "run.t_max": 0.5}, out="r", quiet=True)
print(r.completed)
"""
    p = subprocess.run([str(venv / "bin" / "python"), "-c", code], env=env, cwd=work,
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    module, exe, completed = p.stdout.split()
    package = os.path.dirname(module)
    assert package.startswith(str(venv)) and exe == os.path.join(package, "bin", "shields")
    assert completed == "True"
    assert os.path.isfile(os.path.join(package, "share", "shields", "python", "render.py"))
    script = str(venv / "bin" / "shields")
    p = subprocess.run([script, "--version"], env=env, cwd=work, capture_output=True, text=True)
    assert p.returncode == 0 and p.stdout.split()[-1] == __import__("shields").__version__, p.stderr
    p = subprocess.run([script, "render", "r", "--out", "bed.png"], env=env, cwd=work,
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert (work / "bed.png").stat().st_size > 1000
    # The test's own build tree was used, or setup.py's own one in the copied source.
    assert (src / "build-pip").exists() != reuse_build
