"""Where numba keeps the compiled kernels: keyed so that no edit leaves stale code behind,
and found again by every copy of the same sources on this machine.

numba keys a file's cached kernels by that file's content only, while a kernel carries
inlined the code of the kernels it calls from other files and the values of the constants
it imports: after an edit there the caller would still load the old code from the cache.
So a file's kernels are cached in a folder named after the content of that file and of
every project module it imports, directly or through others (`source_key`): an edit
recompiles the kernels of the edited file and of the files that import it, and nothing
else. Above those folders, one per numba and numpy version (numba discards another
version's kernels; the kernels inline numpy's functions).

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

import functools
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
#: `from <project module> import <names>` (names: a line, or a parenthesised list)
FROM_IMPORT = re.compile(rb"^[ \t]*from[ \t]+((?:%s)(?:\.\w+)*)[ \t]+import[ \t]+(\([^)]*\)|.*)"
                         % "|".join(KERNEL_PACKAGES).encode(), re.MULTILINE)
#: `import <project module>`
PLAIN_IMPORT = re.compile(rb"^[ \t]*import[ \t]+((?:%s)(?:\.\w+)*)"
                          % "|".join(KERNEL_PACKAGES).encode(), re.MULTILINE)
#: folders of earlier versions of a file's kernels kept beside the current one
KEEP_EARLIER = 4
#: numba's locators, tried (in this order) for any function that is not the project's
NUMBA_LOCATORS = ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator",
                  "IPythonCacheLocator", "ZipCacheLocator")

#: the folder the kernels are cached in, for this numba and numpy (set by `key_numba_cache`)
kernel_folder: Path | None = None


def _module_files(root: Path, dotted: str) -> list[Path]:
    stem = root.joinpath(*dotted.split("."))
    return [path for path in (stem.with_suffix(".py"), stem / "__init__.py") if path.is_file()]


def imported_files(text: bytes, root: Path = ROOT) -> set[Path]:
    """The project's source files that a source text imports (`from package import module`
    included; a word of the import that names no module is passed over)."""
    found: set[Path] = set()
    for module, names in FROM_IMPORT.findall(text):
        found.update(_module_files(root, module.decode()))
        for name in re.findall(rb"\w+", names.split(b"#")[0] if b"(" not in names else names):
            found.update(_module_files(root, f"{module.decode()}.{name.decode()}"))
    for module in PLAIN_IMPORT.findall(text):
        found.update(_module_files(root, module.decode()))
    return found


@functools.cache
def read_source(path: Path, root: Path = ROOT) -> tuple[bytes, frozenset[Path]]:
    """A source file's text and the project files it imports: read once per process, as
    every kernel file's key walks the files it imports."""
    text = path.read_bytes()
    return text, frozenset(imported_files(text, root))


def kernel_sources(path: Path, root: Path = ROOT) -> list[Path]:
    """path and every project source it imports, directly or through others."""
    found, todo = {path}, [path]
    while todo:
        for imported in read_source(todo.pop(), root)[1]:
            if imported not in found:
                found.add(imported)
                todo.append(imported)
    return sorted(found)


@functools.cache
def source_key(path: Path, root: Path = ROOT) -> str:
    """A hash of the names and contents of `kernel_sources(path)`."""
    digest = hashlib.sha256()
    for source in kernel_sources(path, root):
        digest.update(source.relative_to(root).as_posix().encode() + b"\0"
                      + read_source(source, root)[0] + b"\0")
    return digest.hexdigest()[:16]


def _writable(folder: Path) -> bool:
    """Whether folder is one (made if missing) that this process can write in."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(folder, os.W_OK)


def cache_base() -> Path | None:
    """NUMBA_CACHE_DIR if set, else the user's cache folder, else `.numba_cache/` in a
    writable checkout; None when none can be written (numba's own locators then decide)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        candidates = [Path(os.environ["NUMBA_CACHE_DIR"])]
    else:
        user = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "locoman"
        candidates = [user, ROOT / ".numba_cache"]
    return next((base for base in candidates if _writable(base)), None)


def _in_tree(py_file: str) -> bool:
    """Whether py_file is a source of KERNEL_PACKAGES (in site-packages, ROOT holds other
    packages too: their kernels stay where numba puts them)."""
    path = Path(py_file).resolve()
    return any(path.is_relative_to(ROOT / package) for package in KERNEL_PACKAGES)


class SourceTreeLocator(caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
    """Files the kernels of a source file of this tree under `kernel_folder` / the file's
    folder inside the tree / its name and `source_key`: the same place for every copy of
    the same sources, another place after an edit of the file or of what it imports."""

    def __init__(self, py_func, py_file: str) -> None:
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        path = Path(py_file).resolve()
        self._cache_path = kernel_folder.joinpath(
            path.parent.relative_to(ROOT), f"{path.stem}-{source_key(path)}")

    def get_cache_path(self) -> str:
        return str(self._cache_path)

    def ensure_cache_path(self) -> None:
        """Also drops all but the KEEP_EARLIER newest folders of the file's earlier
        versions, when its current one is new."""
        if not self._cache_path.exists():
            _prune(self._cache_path.parent, f"{self._cache_path.name.rsplit('-', 1)[0]}-*")
        super().ensure_cache_path()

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
        if kernel_folder is None:
            where = ("(~90 s of CPU for all): no cache folder of ours could be written "
                     "(NUMBA_CACHE_DIR when set, else ~/.cache/locoman, else .numba_cache/ in "
                     "the checkout), so numba keeps them where it can, if anywhere")
        else:
            where = (f"into {kernel_folder}: not cached for these sources on this machine yet "
                     "(all of them take ~90 s of CPU, once; after an edit, those of the edited "
                     "file and of the files importing it; `locoman warmup` compiles them ahead)")
        print(f"locoman: compiling planner kernels {where}", file=sys.stderr, flush=True)

    def on_end(self, ev: event.Event) -> None:
        pass


def key_numba_cache() -> Path | None:
    """Cache this source tree's kernels (those defined after this) in the folder for this
    numba and numpy, where `SourceTreeLocator` files them by source; a new one drops the
    folders of earlier layouts and versions but the KEEP_EARLIER newest."""
    global kernel_folder
    base = cache_base()
    if base is not None:
        kernel_folder = base / f"numba-{numba.__version__}-numpy-{numpy.__version__}"
        if not kernel_folder.exists():
            _prune(base, "kernels-*", keep=0)  # the layout before kernels were filed by source
            _prune(base, "numba-*")
    ours = f"{__name__}.{SourceTreeLocator.__name__}"
    numba_order = (numba.config.CACHE_LOCATOR_CLASSES or ",".join(NUMBA_LOCATORS)).split(",")
    if ours not in numba_order:
        numba.config.CACHE_LOCATOR_CLASSES = ",".join([ours, *numba_order])
        event.register("numba:compile", _CompileNotice())
    return kernel_folder


def compile_kernels(packages: tuple[str, ...] = ("planner",)) -> None:
    """Import every module of `packages`: each kernel has a signature or is called by one
    that has, so all of them are compiled (or loaded from the cache) afterwards. The
    kernels are all in `planner`, which needs numpy and numba alone (the install's build
    environment has no more); `locoman warmup` imports every KERNEL_PACKAGES module."""
    for name in packages:
        package = importlib.import_module(name)
        for info in pkgutil.walk_packages(package.__path__, f"{name}."):
            importlib.import_module(info.name)


def _prune(folder: Path, pattern: str, keep: int = KEEP_EARLIER) -> None:
    """Remove all but the `keep` newest entries of folder matching pattern."""
    try:
        earlier = sorted(folder.glob(pattern), key=lambda p: p.stat().st_mtime, reverse=True)
    except OSError:
        return
    for old in earlier[keep:]:
        shutil.rmtree(old, ignore_errors=True)
