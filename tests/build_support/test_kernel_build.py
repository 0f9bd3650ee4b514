"""The build backend compiles the kernels where the installed package looks for them, and
never fails an install for it."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

from planner import kernel_cache
from planner.kernel_cache import ROOT, source_key

BACKEND = ROOT / "build_support" / "kernel_build.py"
# a fresh interpreter: were planar's kernels compiled (misses) or loaded (hits)?
LOADED = ("from planner.compiled_planar import compiled_wrap_angle as k; "
          "print(sum(k.stats.cache_misses.values()), sum(k.stats.cache_hits.values()))")


@pytest.fixture
def backend(monkeypatch):
    spec = importlib.util.spec_from_file_location("kernel_build", BACKEND)
    module = importlib.util.module_from_spec(spec)
    monkeypatch.chdir(ROOT)
    spec.loader.exec_module(module)
    return module


def test_the_kernels_go_where_a_later_run_loads_them(backend, monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(backend, "COMPILE", "import planner.compiled_planar")  # a small part
    backend.compile_kernels()
    assert "kernels ready" in capsys.readouterr().err
    folder = (tmp_path / kernel_cache.kernel_folder.name / "planner"
              / f"planar-{source_key(ROOT / 'planner' / 'planar.py')}")
    assert list(folder.glob("planar.wrap_angle-*.nbi"))  # filed by where it is in the tree
    later = subprocess.run([sys.executable, "-c", LOADED], cwd=tmp_path, capture_output=True,
                           text=True, check=True)
    assert later.stdout.split() == ["0", "1"]


def test_a_failed_compile_warns_and_lets_the_install_go_on(backend, monkeypatch, tmp_path,
                                                           capsys):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(backend, "COMPILE", "raise SystemExit('no numba here')")
    backend.compile_kernels()  # no exception
    assert "warning: the kernels were not compiled at install (no numba here)" in (
        capsys.readouterr().err)


def test_it_can_be_skipped(backend, monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("LOCOMAN_SKIP_KERNEL_BUILD", "1")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    backend.compile_kernels()
    assert capsys.readouterr().err == ""
    assert not list(Path(tmp_path).iterdir())
