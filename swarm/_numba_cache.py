"""A numba on-disk cache that cannot serve stale machine code.

numba's ``cache=True`` stamps a cached function with its own source file only:
when a helper it calls in *another* file changes, the old machine code (with the
old helper inlined) is loaded again. Here every cached function of the project
is stored in a folder named by one hash of all ``.py`` sources of ``swarm``,
``controllers`` and ``legged``, so any edit anywhere in them leads to a new,
empty folder and a recompile of what is used. See docs/engine.md.

The folder is ``<root>/swarm-foraging-<hash>``, with ``<root>`` the user's own
``NUMBA_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/swarm-foraging/numba``
(``~/.cache/swarm-foraging/numba``), which stays writable for a non-editable
install. Only the ``KEEP`` most recently used ``swarm-foraging-*`` folders under
the root are kept (and any used in the last hour). Setting
``SWARM_NUMBA_CACHE=off`` leaves numba's own behaviour alone.

It must run before the first ``@njit(cache=True)`` decorator of the project:
numba picks a function's cache folder when it is decorated (it reads
``numba.config.CACHE_DIR`` then). ``swarm``, ``controllers`` and ``legged``
import it first thing. Only the standard library and numba are imported.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import time
from pathlib import Path

PACKAGES = ("swarm", "controllers", "legged")  # whose sources key the cache
PREFIX = "swarm-foraging-"                     # name of each hash folder
HASH_CHARS = 16                                # hex digits of the sha256 in the name
KEEP = 8                                       # hash folders kept under the root [default]
MIN_AGE_S = 3600.0                             # a folder used this recently is never pruned
ENV_SWITCH = "SWARM_NUMBA_CACHE"               # "off" disables the mechanism

_active: Path | None = None


def source_hash(root: str | Path | None = None, packages: tuple[str, ...] = PACKAGES) -> str:
    """Hex sha256 over the relative path and bytes of every ``.py`` file of ``packages``.

    ``root`` is the folder holding the packages (default: the parent of this package).
    Files are taken in sorted order, so the hash does not depend on the file system.
    Plain ``os`` calls, no pathlib: this runs at every import (a few ms).
    """
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__))) if root is None \
        else os.fspath(root)
    files = []
    for package in packages:
        for folder, subfolders, names in os.walk(os.path.join(root, package)):
            subfolders[:] = [d for d in subfolders if d != "__pycache__"]
            rel = os.path.relpath(folder, root).replace(os.sep, "/")
            files += [(rel + "/" + n, os.path.join(folder, n)) for n in names if n.endswith(".py")]
    digest = hashlib.sha256()
    for rel_name, path in sorted(files):
        with open(path, "rb") as f:
            data = f.read()
        digest.update(rel_name.encode() + b"\0" + data + b"\0")
    return digest.hexdigest()


def default_root() -> Path:
    """The root of the hash folders: the user's NUMBA_CACHE_DIR, else a user cache dir."""
    explicit = os.environ.get("NUMBA_CACHE_DIR", "")
    if explicit:
        return Path(explicit)
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "swarm-foraging" / "numba"


def prune(root: Path, keep: int = KEEP, current: Path | None = None,
          min_age_s: float = MIN_AGE_S) -> list[Path]:
    """Delete all but the ``keep`` most recently used hash folders under ``root``.

    Only folders named ``swarm-foraging-*`` are touched; ``current`` and folders used
    in the last ``min_age_s`` seconds (another process may still be compiling into
    them) are never deleted. Returns the deleted folders.
    """
    if keep < 1:
        raise ValueError(f"keep must be >= 1, got {keep}")
    try:
        folders = [p for p in root.iterdir() if p.is_dir() and p.name.startswith(PREFIX)]
    except OSError:
        return []
    folders.sort(key=lambda p: p.stat().st_mtime, reverse=True)
    deleted = []
    now = time.time()
    for old in folders[keep:]:
        if old == current or now - old.stat().st_mtime < min_age_s:
            continue
        shutil.rmtree(old, ignore_errors=True)
        deleted.append(old)
    return deleted


def activate() -> Path | None:
    """Point numba's cache at the hash folder of the current sources; return that folder.

    Idempotent. Returns None (numba left alone) if disabled or no folder is writable.
    """
    global _active
    if _active is not None:
        return _active
    if os.environ.get(ENV_SWITCH, "").lower() in ("off", "0", "false", "no"):
        return None
    import numba

    folder_name = PREFIX + source_hash()[:HASH_CHARS]
    root = default_root()
    folder = root / folder_name
    try:
        folder.mkdir(parents=True, exist_ok=True)
        os.utime(folder)  # marks it most recently used, for prune()
    except OSError:
        return None
    numba.config.CACHE_DIR = str(folder)
    _active = folder
    prune(root, KEEP, current=folder)
    return folder


activate()
