"""`pip install .` without SHIELDS_CMAKE_BUILD_DIR: setup.py configures and builds its own CMake
tree (build-pip/ in the copied source; only the targets the package needs, shields and _core,
tests and benchmarks off), then the same checks as test_pip_install.py. It compiles the whole
library, about as long as a build of the project without its tests, so CTest labels it `long`
(tests/CMakeLists.txt): `ctest -L long` runs it, `make test` does not."""
import pytest

from pip_support import BUILD, SOURCE, install_and_check


@pytest.mark.skipif(not BUILD or not SOURCE, reason="needs the CTest environment")
def test_pip_install_builds_its_own_cmake_tree(tmp_path):
    install_and_check(tmp_path, reuse_build=False)
