"""A file's kernels are cached under a key of its source and of what it imports, so an edit
never loads stale code and recompiles only what depends on it; and not under where the
sources lie, so a copy of the same sources loads what another compiled."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numba
import numpy
import pytest

from planner import kernel_cache
from planner.kernel_cache import ROOT, imported_files, kernel_sources, source_key
from planner.primitives import dubins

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


NOTICE = "compiling planner kernels into"
DUBINS = Path("planner/primitives/dubins.py")


def test_the_cache_folder_is_named_after_numba_and_numpy():
    assert kernel_cache.kernel_folder.name == f"numba-{numba.__version__}-numpy-{numpy.__version__}"


def test_a_kernel_is_filed_by_its_path_inside_the_tree_and_its_sources_key():
    assert Path(dubins.word_lands.stats.cache_path) == (
        kernel_cache.kernel_folder / "planner" / "primitives"
        / f"dubins-{source_key(ROOT / DUBINS)}")


def test_the_sources_of_a_file_are_it_and_what_it_imports_through_others():
    names = {p.relative_to(ROOT).as_posix() for p in kernel_sources(ROOT / DUBINS)}
    # compiled_planar imports planar: dubins' kernels inline planar.wrap_angle
    assert names == {"planner/primitives/dubins.py", "planner/compiled_planar.py",
                     "planner/planar.py"}


def test_every_form_of_import_names_its_file():
    found = imported_files(b"from planner.primitives import (\n    dubins,  # Dubins\n"
                           b"    speed_profile as profile,\n)\nimport planner.planar\n"
                           b"from planner.state import X, V  # not modules\n")
    assert {p.relative_to(ROOT).as_posix() for p in found} == {
        "planner/primitives/__init__.py", "planner/primitives/dubins.py",
        "planner/primitives/speed_profile.py", "planner/planar.py", "planner/state.py"}


def forget_sources() -> None:
    """Sources are read once per process: after an edit, read them again."""
    source_key.cache_clear()
    kernel_cache.read_source.cache_clear()


def test_a_one_line_edit_changes_the_keys_of_what_depends_on_it_only(tmp_path):
    root = copy_planner(tmp_path)
    files = [root / DUBINS, root / "planner" / "neighbour_selection.py"]
    before = [source_key(path, root) for path in files]
    edit(root / "planner" / "psearch.py", '"""', '"""Edited. ')
    forget_sources()
    assert [source_key(path, root) for path in files] == before  # no kernel reads psearch.py
    edit(root / "planner" / "planar.py", "return (angle + math.pi)", "return (angle + math.pi )")
    forget_sources()
    after = [source_key(path, root) for path in files]
    assert after[0] != before[0]  # dubins' kernels inline wrap_angle
    assert after[1] == before[1]  # neighbour_selection imports nothing of the planner's


@pytest.mark.slow
def test_an_edit_of_an_inlined_callee_in_another_file_recompiles_its_callers(tmp_path):
    """dubins.word_lands inlines planar.wrap_angle: numba's own per-file key would load
    the old word_lands from the cache after wrap_angle changed."""
    root = copy_planner(tmp_path / "a")
    elsewhere = copy_planner(tmp_path / "b")

    def lands(tree: Path = root, compiles: bool = False) -> str:
        env = dict(os.environ, PYTHONPATH=str(tree), NUMBA_CACHE_DIR=str(tmp_path / "cache"))
        run = subprocess.run([sys.executable, "-c", LANDS], env=env, cwd=tree,
                             capture_output=True, text=True, timeout=600)
        assert run.returncode == 0, run.stderr
        assert (NOTICE in run.stderr) == compiles, run.stderr  # said once, when it compiles
        return run.stdout.strip()

    assert lands(compiles=True) == "True"
    assert lands() == "True"  # loaded from the cache
    assert lands(elsewhere) == "True"  # the same sources elsewhere: loaded, not compiled
    edit(root / "planner" / "planar.py", "return (angle + math.pi) % TWO_PI - math.pi",
         "return (angle + math.pi) % TWO_PI - math.pi + 1.0")
    assert lands(compiles=True) == "False"


def test_a_function_outside_the_tree_is_left_to_numbas_own_locators(tmp_path):
    outside = tmp_path / "elsewhere.py"
    outside.write_text("def f():\n    return 1\n")
    assert kernel_cache.SourceTreeLocator.from_function(edit, str(outside)) is None
    assert kernel_cache.SourceTreeLocator.from_function(edit, dubins.__file__) is not None
    beside = ROOT / "benchmarks" / "planner_speed.py"  # in the checkout, not a kernel package
    assert kernel_cache.SourceTreeLocator.from_function(edit, str(beside)) is None


def test_a_cache_dir_that_is_no_folder_is_left_alone_and_said(tmp_path):
    """NUMBA_CACHE_DIR naming a file: nothing is written there, the kernels still run (numba
    keeps them where it can) and the notice says that no folder of ours could be used."""
    root = copy_planner(tmp_path / "tree")
    not_a_folder = tmp_path / "notes.txt"
    not_a_folder.write_text("mine")
    env = dict(os.environ, PYTHONPATH=str(root), NUMBA_CACHE_DIR=str(not_a_folder))
    run = subprocess.run([sys.executable, "-c", "from planner.compiled_planar import "
                          "compiled_wrap_angle as wrap; print(wrap(4.0))"], env=env, cwd=root,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert float(run.stdout) == pytest.approx(4.0 - 2 * 3.141592653589793)
    assert "no cache folder of ours could be written" in run.stderr
    assert not_a_folder.read_text() == "mine"
