"""Builds the wheel of `pip install .` (pyproject.toml) with CMake: configures a build directory
(SHIELDS_CMAKE_BUILD_DIR, or build-pip/ in the source tree) for this interpreter, builds the
extension and the binary, installs them with `cmake --install` into a staging prefix, and lays the
package out as shields/ (the module), shields/bin/shields (the binary, which the module runs for
sweeps) and shields/share/shields (render.py, the figure scripts and the reproduction plans,
which that binary finds beside itself). No source-tree path is compiled in."""
import glob
import os
import re
import shutil
import subprocess
import sys

from setuptools import setup
from setuptools.command.build_py import build_py
from setuptools.dist import Distribution

SOURCE = os.path.dirname(os.path.abspath(__file__))


def version():
    with open(os.path.join(SOURCE, "CMakeLists.txt")) as f:
        return re.search(r"project\(shields VERSION ([0-9.]+)", f.read()).group(1)


class BuildWithCMake(build_py):
    def run(self):
        build = os.path.abspath(os.environ.get("SHIELDS_CMAKE_BUILD_DIR")
                                or os.path.join(SOURCE, "build-pip"))
        jobs = os.environ.get("SHIELDS_JOBS", str(os.cpu_count() or 1))
        if not os.path.exists(os.path.join(build, "CMakeCache.txt")):
            subprocess.check_call(["cmake", "-S", SOURCE, "-B", build, "-DCMAKE_BUILD_TYPE=Release",
                                   f"-DPYTHON_EXECUTABLE={sys.executable}",
                                   "-DSHIELDS_BUILD_TESTS=OFF", "-DSHIELDS_BUILD_BENCH=OFF"])
        subprocess.check_call(["cmake", "--build", build, "-j", jobs, "--target", "shields",
                               "shields_python_core"])
        stage = os.path.join(os.path.abspath(self.build_lib), os.pardir, "shields-stage")
        shutil.rmtree(stage, ignore_errors=True)
        subprocess.check_call(["cmake", "--install", build, "--prefix", stage],
                              stdout=subprocess.DEVNULL)
        found = glob.glob(os.path.join(stage, "lib", "python*", "*-packages", "shields"))
        if len(found) != 1:
            raise RuntimeError(f"cmake --install put no shields package under {stage}/lib "
                               "(was the build configured without the Python module?)")
        package = os.path.join(self.build_lib, "shields")
        shutil.rmtree(package, ignore_errors=True)
        shutil.copytree(found[0], package)
        os.makedirs(os.path.join(package, "bin"))
        shutil.copy2(os.path.join(stage, "bin", "shields"), os.path.join(package, "bin"))
        shutil.copytree(os.path.join(stage, "share", "shields"),
                        os.path.join(package, "share", "shields"))
        with open(os.path.join(package, "_build_info.py"), "w") as f:
            f.write(f'# Written by setup.py (pip install): the binary installed with the package.\n'
                    f'VERSION = "{version()}"\nEXECUTABLE = "bin/shields"  # relative to this package\n')


class BinaryDistribution(Distribution):
    def has_ext_modules(self):  # a platform wheel: the package holds a compiled module and binary
        return True


setup(version=version(), packages=["shields"], package_dir={"shields": "python/shields"},
      cmdclass={"build_py": BuildWithCMake}, distclass=BinaryDistribution, zip_safe=False)
