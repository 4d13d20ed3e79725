"""Where Numba caches the compiled kernels: a directory named by the jitted sources' hash.

Numba's on-disk cache (``cache=True``) is keyed on the source file of each cached function and
that file's time stamp, not on the functions it calls from other files (Numba's documentation,
"Notes on caching": "changes to a function it depends on in another file are not detected").
``kernels.rhs`` inlines the laws of ``laws.py`` and the functions of ``elementary.py``; after an
edit of ``laws.py`` alone, the cached RHS would still compute the old law, silently.  So the
cache of this package lives in a directory named by a hash of every jitted module's source
(``JITTED``): any edit of one of them, or a checkout of another version, compiles afresh, and an
unchanged tree keeps its cache.

The directory is ``src/bearstudy/__pycache__/numba-HASH`` where the package directory is writable
(an editable install, a clone), else ``$XDG_CACHE_HOME/bearstudy/numba-HASH`` (``~/.cache``).
A ``NUMBA_CACHE_DIR`` set by the user is kept as the root: ``$NUMBA_CACHE_DIR/bearstudy-HASH``.
Directories of other hashes beside it are removed when a new one is made, so that edits do not
pile up compiled code.

Imported by every module that compiles with ``cache=True`` before it defines a function.
"""

from __future__ import annotations

import hashlib
import os
import shutil
from pathlib import Path

#: the modules whose compiled code the cache holds (every ``njit(cache=True)`` of the package)
JITTED = ("jitcache.py", "elementary.py", "laws.py", "integrators.py", "kernels.py")
_HERE = Path(__file__).resolve().parent


def source_hash() -> str:
    """SHA-256 (16 hex digits) of the jitted modules' sources, in ``JITTED`` order."""
    digest = hashlib.sha256()
    for name in JITTED:
        digest.update(name.encode())
        digest.update((_HERE / name).read_bytes())
    return digest.hexdigest()[:16]


def _writable(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(path, os.W_OK)


def cache_dir() -> Path:
    """The cache directory of this source tree (made if missing; see the module's text)."""
    h = source_hash()
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        root, name = Path(user), f"bearstudy-{h}"
    elif _writable(_HERE / "__pycache__"):
        root, name = _HERE / "__pycache__", f"numba-{h}"
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
        root, name = base / "bearstudy", f"numba-{h}"
    target = root / name
    if not target.is_dir():
        prefix = name.split("-")[0] + "-"
        if root.is_dir():
            for old in root.glob(prefix + "*"):
                if old.is_dir() and old.name != name:
                    shutil.rmtree(old, ignore_errors=True)
        target.mkdir(parents=True, exist_ok=True)
    return target


def configure() -> Path:
    """Point Numba's cache at ``cache_dir()`` (Numba reads ``config.CACHE_DIR`` when a cached
    function is compiled or loaded, so this works after ``import numba`` too)."""
    from numba.core import config

    target = cache_dir()
    config.CACHE_DIR = str(target)
    return target


CACHE_DIR = configure()
