"""CTest Python.PipInstall: pip install of the source tree into a fresh venv, then the installed module at work.

Usage: pip_install_check.py SOURCE_DIR BUILD_DIR. The venv sees the system's packages (numpy, setuptools) and
installs offline (--no-build-isolation --no-index); BUILD_DIR, already configured with the Python module, is
reused (setup.py MCGIM_CMAKE_BUILD_DIR). Then, from another directory and without PYTHONPATH, the venv's mcgim
builds woody (assets/) at a small budget, writes it as .mcz and reads it back. Exit status 0 when all of that
works.
"""

import os
import subprocess
import sys
import tempfile

CHECK = r"""
import os, sys
import mcgim
venv = sys.argv[1]
assert os.path.realpath(mcgim.__file__).startswith(os.path.realpath(venv)), mcgim.__file__
mesh = mcgim.load_mesh(os.path.join(os.environ["MCGIM_ASSETS"], "woody.obj"))
levels, report = mcgim.build(mesh, budget=2048, levels=1, metric_samples=0, no_optimize=True)
assert report["watertight"]
mcgim.write(levels, "woody.mcz", bits=12)
back = mcgim.read("woody.mcz")
assert (back[0].width, back[0].height) == (levels[0].width, levels[0].height)
print("mcgim", mcgim.__version__, "from", mcgim.__file__, "built and read", back[0])
"""


def main():
    source, build = (os.path.abspath(p) for p in sys.argv[1:3])
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    with tempfile.TemporaryDirectory() as tmp:
        venv = os.path.join(tmp, "venv")
        subprocess.check_call([sys.executable, "-m", "venv", "--system-site-packages", venv], env=env)
        python = os.path.join(venv, "bin", "python")
        subprocess.check_call([python, "-m", "pip", "install", "--no-build-isolation", "--no-index", "--no-deps",
                               "--disable-pip-version-check", "-q", source],
                              env=dict(env, MCGIM_CMAKE_BUILD_DIR=build), cwd=tmp)
        work = os.path.join(tmp, "work")
        os.mkdir(work)
        subprocess.check_call([python, "-c", CHECK, venv], env=env, cwd=work)


if __name__ == "__main__":
    main()
