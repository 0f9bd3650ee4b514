"""setuptools' build backend, plus the planner's kernels compiled into numba's cache on this
machine while `pip install` builds the package.

Without it the first `locoman plan` after a plain `pip install` spends ~90 s of CPU (two
cores) compiling before it plans. The kernels go where the installed package will look for
them (planner/kernel_cache.py: the user's cache folder, keyed by the sources, not by where
they lie), so an editable and a regular install both find them. Best effort: if compiling
fails the install still succeeds (with a warning) and the first plan compiles instead.
LOCOMAN_SKIP_KERNEL_BUILD=1 skips it.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

from setuptools import build_meta
from setuptools.build_meta import *  # noqa: F403  (every other hook as setuptools has it)

#: the source tree being built (pip runs the backend there)
SOURCE_ROOT = Path.cwd()
COMPILE = "from planner.kernel_cache import compile_kernels; compile_kernels()"


def compile_kernels() -> None:
    """Import every planner module in a fresh interpreter of the build environment (which
    has the pinned numpy and numba: see [build-system] requires)."""
    if os.environ.get("LOCOMAN_SKIP_KERNEL_BUILD") == "1":
        return
    print("locoman: compiling the planner's kernels into numba's cache (~90 s of CPU, once "
          "per machine and source version)", file=sys.stderr, flush=True)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(SOURCE_ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]))
    start = time.monotonic()
    done = subprocess.run([sys.executable, "-c", COMPILE], cwd=SOURCE_ROOT, env=env,
                          capture_output=True, text=True)
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["no output"])[-1]
        print(f"locoman: warning: the kernels were not compiled at install ({last}); the "
              "first plan compiles them", file=sys.stderr)
        return
    print(f"locoman: kernels ready in {time.monotonic() - start:.0f} s", file=sys.stderr)


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    name = build_meta.build_wheel(wheel_directory, config_settings, metadata_directory)
    compile_kernels()
    return name


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    name = build_meta.build_editable(wheel_directory, config_settings, metadata_directory)
    compile_kernels()
    return name
