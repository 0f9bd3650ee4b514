"""The kernels' cache folder is keyed by the kernel sources, so an edit never loads stale code."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numba
import pytest

from planner.kernel_cache import ROOT, kernel_sources, sources_digest

# does a straight Dubins word land on its goal (after planar.wrap_angle is edited: no)
LANDS = (
    "import numpy as np; from planner.primitives.dubins import word_lands, "
    "word_solutions_into; unit = np.empty((6, 3)); "
    "word_solutions_into(0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 1.0, unit); "
    "print(word_lands(0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 1.0, 0, unit[0]))"
)


def copy_planner(root: Path) -> Path:
    shutil.copytree(ROOT / "planner", root / "planner",
                    ignore=shutil.ignore_patterns("__pycache__"))
    return root


def edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))


def test_the_cache_folder_is_named_after_the_sources():
    assert Path(numba.config.CACHE_DIR).name == f"kernels-{sources_digest()}"


def test_the_sources_are_the_kernel_files_and_what_they_import():
    names = {p.relative_to(ROOT).as_posix() for p in kernel_sources()}
    assert {"planner/collision.py", "planner/primitives/dubins.py",
            "planner/planar.py", "planner/state.py"} <= names  # the last two: imported
    assert "planner/psearch.py" not in names


def test_a_one_line_edit_changes_the_key_only_where_it_matters(tmp_path):
    root = copy_planner(tmp_path)
    before = sources_digest(root)
    edit(root / "planner" / "psearch.py", '"""', '"""Edited. ')
    assert sources_digest(root) == before  # no kernel reads psearch.py
    edit(root / "planner" / "planar.py", "return (angle + math.pi)", "return (angle + math.pi )")
    assert sources_digest(root) != before  # dubins' kernels inline wrap_angle


@pytest.mark.slow
def test_an_edit_of_an_inlined_callee_in_another_file_recompiles_its_callers(tmp_path):
    """dubins.word_lands inlines planar.wrap_angle: numba's own per-file key would load
    the old word_lands from the cache after wrap_angle changed."""
    root = copy_planner(tmp_path)
    env = dict(os.environ, PYTHONPATH=str(root), NUMBA_CACHE_DIR=str(tmp_path / "cache"))

    def lands() -> str:
        run = subprocess.run([sys.executable, "-c", LANDS], env=env, cwd=root,
                             capture_output=True, text=True, timeout=600)
        assert run.returncode == 0, run.stderr
        return run.stdout.strip()

    assert lands() == "True"
    assert lands() == "True"  # loaded from the cache
    edit(root / "planner" / "planar.py", "return (angle + math.pi) % TWO_PI - math.pi",
         "return (angle + math.pi) % TWO_PI - math.pi + 1.0")
    assert lands() == "False"
