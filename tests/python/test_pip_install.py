"""`pip install .` (pyproject.toml, setup.py) into a venv made with --system-site-packages, offline:
the installed package imports from anywhere, runs, finds the binary installed inside it, and that
binary (also as the `shields` console script) renders with the render.py installed beside it.
The source is copied first so that the build leaves nothing in the checkout; the CMake build is
this test's own build tree (SHIELDS_CMAKE_BUILD_DIR), up to date, so pip only packages it."""
import pytest

from pip_support import BUILD, SOURCE, install_and_check


@pytest.mark.skipif(not BUILD or not SOURCE, reason="needs the CTest environment")
def test_pip_install_into_a_venv(tmp_path):
    install_and_check(tmp_path, reuse_build=True)
