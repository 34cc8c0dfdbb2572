"""pip install . : the _mcgim extension built by the project's CMake, packed with python/mcgim/__init__.py.

The extension is the CMake target _mcgim (python/CMakeLists.txt). By default a fresh build directory under
setuptools' build_temp is configured with the apps and tests off; MCGIM_CMAKE_BUILD_DIR=DIR instead builds the
target in DIR, a directory already configured with -DMCGIM_BUILD_PYTHON=ON for the same Python (no reconfigure,
nothing rebuilt that is up to date). MCGIM_JOBS sets the parallel jobs (default 2).
"""

import glob
import os
import shutil
import subprocess
import sys
import sysconfig

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = os.path.dirname(os.path.abspath(__file__))


class CMakeExtension(Extension):
    """An extension whose sources CMake knows."""

    def __init__(self, name):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    """Builds the _mcgim target with CMake and copies the module to where setuptools packs it."""

    def build_extension(self, ext):
        jobs = os.environ.get("MCGIM_JOBS", "2")
        build_dir = os.environ.get("MCGIM_CMAKE_BUILD_DIR")
        if build_dir:
            build_dir = os.path.abspath(build_dir)
            if not os.path.isfile(os.path.join(build_dir, "CMakeCache.txt")):
                sys.exit("setup.py: MCGIM_CMAKE_BUILD_DIR=" + build_dir + " is not a configured CMake build directory")
        else:
            build_dir = os.path.abspath(os.path.join(self.build_temp, "cmake"))
            os.makedirs(build_dir, exist_ok=True)
            subprocess.check_call([
                "cmake", "-S", ROOT, "-B", build_dir,
                "-DCMAKE_BUILD_TYPE=Release",
                "-DMCGIM_BUILD_TESTS=OFF",
                "-DMCGIM_BUILD_APPS=OFF",
                "-DMCGIM_BUILD_PYTHON=ON",
                "-DPython_EXECUTABLE=" + sys.executable,
            ])
        subprocess.check_call(["cmake", "--build", build_dir, "--target", "_mcgim", "-j" + jobs])
        suffix = sysconfig.get_config_var("EXT_SUFFIX")
        built = glob.glob(os.path.join(build_dir, "python", "mcgim", "_mcgim" + suffix))
        if not built:
            found = glob.glob(os.path.join(build_dir, "python", "mcgim", "_mcgim*"))
            sys.exit("setup.py: no _mcgim" + suffix + " for this Python in " + build_dir + "/python/mcgim (found: " +
                     (", ".join(found) or "nothing") + ")")
        target = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        shutil.copyfile(built[0], target)


setup(
    packages=["mcgim"],
    package_dir={"mcgim": "python/mcgim"},
    ext_modules=[CMakeExtension("mcgim._mcgim")],
    cmdclass={"build_ext": CMakeBuild},
    options={"build": {"build_base": "build-pip"}},
    zip_safe=False,
)
