"""Where numba keeps the compiled kernels: keyed so that no edit leaves stale code behind,
and found again by every copy of the same sources on this machine.

numba keys a file's cached kernels by that file's content only, while a kernel carries
inlined the code of the kernels it calls from other files and the values of the constants
it imports: after an edit there the caller would still load the old code from the cache.
So the cache folder is named after the content of every source file of the project that
uses numba and of the project modules those import from (and the versions of numpy,
whose functions the kernels inline, and of numba, which would discard another version's
kernels and overwrite them): a change in any of them compiles all kernels afresh, a
change elsewhere compiles nothing.

numba's own locators also file a kernel under a hash of its source folder's absolute path,
so a fresh clone, a copy or an installed wheel of the very same sources would compile all
over again (~90 s of CPU on two cores). `SourceTreeLocator` files the project's kernels
under their path inside the source tree instead, and the folder is the user's cache
(`~/.cache/locoman`, else `.numba_cache/` in a writable checkout; NUMBA_CACHE_DIR, when
set, takes the place of either): whoever compiled these sources once on this machine (the
install, `locoman warmup`, a first plan), every later run loads them. Imported first by
`planner` (where the kernels are), before any kernel is defined.
"""

from __future__ import annotations

import hashlib
import importlib
import os
import pkgutil
import re
import shutil
import sys
from pathlib import Path

import numba
import numpy
from numba.core import caching, event

#: the checkout (or site-packages) that holds the packages below
ROOT = Path(__file__).resolve().parent.parent
#: the packages whose sources may define kernels
KERNEL_PACKAGES = ("planner", "models", "controllers", "sim")
#: a source file that mentions this may define or call kernels
MARK = b"numba"
#: the project modules a source imports from
IMPORT = re.compile(rb"^\s*(?:from|import)\s+((?:%s)(?:\.\w+)*)"
                    % "|".join(KERNEL_PACKAGES).encode(), re.MULTILINE)
#: folders of earlier source trees kept beside the current one (~5 MB each)
KEEP_EARLIER = 8
#: numba's locators, tried (in this order) for any function that is not the project's
NUMBA_LOCATORS = ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator",
                  "IPythonCacheLocator", "ZipCacheLocator")

#: the folder this source tree's kernels are cached in (set by `key_numba_cache`)
kernel_folder: Path | None = None


def kernel_sources(root: Path = ROOT) -> list[Path]:
    """The sources that use numba and the project modules they import from."""
    texts = {path: path.read_bytes() for package in KERNEL_PACKAGES
             for path in (root / package).rglob("*.py")}
    using = [path for path, text in texts.items() if MARK in text]
    found = set(using)
    for path in using:
        for module in IMPORT.findall(texts[path]):
            stem = root.joinpath(*module.decode().split("."))
            found.update(p for p in (stem.with_suffix(".py"), stem / "__init__.py") if p.is_file())
    return sorted(found)


def sources_digest(root: Path = ROOT) -> str:
    """A hash of the names and contents of `kernel_sources` and of numpy's and numba's
    versions."""
    digest = hashlib.sha256(f"numpy {numpy.__version__} numba {numba.__version__}\0".encode())
    for path in kernel_sources(root):
        digest.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes()
                      + b"\0")
    return digest.hexdigest()[:16]


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(folder, os.W_OK)


def cache_base() -> Path | None:
    """NUMBA_CACHE_DIR if set, else the user's cache folder, else `.numba_cache/` in a
    writable checkout; None when none can be written (numba then compiles every run)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    user = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "locoman"
    for base in (user, ROOT / ".numba_cache"):
        if _writable(base):
            return base
    return None


def _in_tree(py_file: str) -> bool:
    return Path(py_file).resolve().is_relative_to(ROOT)


class SourceTreeLocator(caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
    """Files a kernel of this source tree under `kernel_folder` / its folder's path inside
    the tree: the same place for every copy of the same sources."""

    def __init__(self, py_func, py_file: str) -> None:
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        inside = Path(py_file).resolve().parent.relative_to(ROOT)
        self._cache_path = str(kernel_folder / inside)

    def get_cache_path(self) -> str:
        return self._cache_path

    @classmethod
    def from_function(cls, py_func, py_file: str) -> SourceTreeLocator | None:
        if kernel_folder is None or not _in_tree(py_file):
            return None  # not ours: numba's own locators decide
        return super().from_function(py_func, py_file)


class _CompileNotice(event.Listener):
    """One line on stderr at the first kernel compiled in a process: a cold cache costs
    ~90 s of CPU before the first plan, which must not look like a hang."""

    def __init__(self) -> None:
        self.told = False

    def on_start(self, ev: event.Event) -> None:
        if self.told or not _in_tree(ev.data["dispatcher"].py_func.__code__.co_filename):
            return
        self.told = True
        print(f"locoman: compiling the planner's kernels into {kernel_folder} (not cached "
              "for these sources on this machine yet; all of them take ~90 s of CPU, once; "
              "`locoman warmup` does it ahead)", file=sys.stderr, flush=True)

    def on_end(self, ev: event.Event) -> None:
        pass


def key_numba_cache() -> Path | None:
    """Cache this source tree's kernels (those defined after this) in its own folder, found
    by `SourceTreeLocator`; on a new folder, drop all but the KEEP_EARLIER newest folders
    of earlier trees."""
    global kernel_folder
    base = cache_base()
    if base is None:
        return None
    folder = base / f"kernels-{sources_digest()}"
    if not folder.exists():
        _prune(base)
    kernel_folder = folder
    ours = f"{__name__}.{SourceTreeLocator.__name__}"
    numba_order = (numba.config.CACHE_LOCATOR_CLASSES or ",".join(NUMBA_LOCATORS)).split(",")
    if ours not in numba_order:
        numba.config.CACHE_LOCATOR_CLASSES = ",".join([ours, *numba_order])
        event.register("numba:compile", _CompileNotice())
    return folder


def compile_kernels() -> None:
    """Import every module of `planner`: each kernel has a signature or is called by one
    that has, so all of them are compiled (or loaded from the cache) afterwards."""
    import planner

    for info in pkgutil.walk_packages(planner.__path__, "planner."):
        importlib.import_module(info.name)


def _prune(base: Path) -> None:
    try:
        earlier = sorted(base.glob("kernels-*"), key=lambda p: p.stat().st_mtime, reverse=True)
    except OSError:
        return
    for old in earlier[KEEP_EARLIER:]:
        shutil.rmtree(old, ignore_errors=True)
