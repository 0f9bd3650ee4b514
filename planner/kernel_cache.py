"""Where numba keeps the compiled kernels, keyed so that no edit leaves stale code behind.

numba keys a file's cached kernels by that file's content only, while a kernel carries
inlined the code of the kernels it calls from other files and the values of the constants
it imports: after an edit there the caller would still load the old code from the cache.
So the cache folder is named after the content of every source file of the project that
uses numba and of the project modules those import from: a change in any of them
compiles all kernels afresh (some seconds, once), a change elsewhere compiles nothing.

The folder is `.numba_cache/` in the checkout (an editable install), else the user's
cache folder; NUMBA_CACHE_DIR, when set, takes the place of either. Imported first by
`planner` (where the kernels are), before any kernel is defined.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
from pathlib import Path

import numba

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
KEEP_EARLIER = 4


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
    """A hash of the names and contents of `kernel_sources`."""
    digest = hashlib.sha256()
    for path in kernel_sources(root):
        digest.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes()
                      + b"\0")
    return digest.hexdigest()[:16]


def cache_base() -> Path:
    """NUMBA_CACHE_DIR if set, else `.numba_cache/` in a writable checkout, else the user's
    cache folder."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    if os.access(ROOT, os.W_OK):
        return ROOT / ".numba_cache"
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "locoman"


def key_numba_cache() -> Path:
    """Point numba's cache at this source tree's folder (kernels defined after this);
    on a new folder, drop all but the KEEP_EARLIER newest folders of earlier trees."""
    folder = cache_base() / f"kernels-{sources_digest()}"
    if not folder.exists():
        _prune(folder.parent)
    numba.config.CACHE_DIR = str(folder)
    return folder


def _prune(base: Path) -> None:
    try:
        earlier = sorted(base.glob("kernels-*"), key=lambda p: p.stat().st_mtime, reverse=True)
    except OSError:
        return
    for old in earlier[KEEP_EARLIER:]:
        shutil.rmtree(old, ignore_errors=True)
