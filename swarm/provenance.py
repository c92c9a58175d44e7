"""Which code ran: the commit of this install, and how it is known.

``code_version()`` answers from the first source that exists:

1. ``git`` -- the package runs from a git checkout (its own files are tracked
   there): ``git rev-parse HEAD``, and whether tracked files changed;
2. ``build`` -- the package was built from a checkout (``pip install .``): the
   commit stamped into ``swarm/build_info.json`` at build time (``setup.py``);
3. ``files`` -- neither (e.g. built from an archive): no commit is known.

Whatever the source, ``files_sha256`` is a digest of the installed code of the
project's packages (every ``.py`` file, by relative path), so two installs
with equal digests ran the same code.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
from pathlib import Path

#: The project's top-level packages (the code the digest covers).
PACKAGES = ("swarm", "controllers", "legged", "studies")
#: The build stamp written by ``setup.py`` into the built package.
BUILD_INFO = "build_info.json"
GIT_TIMEOUT_S = 10.0   # s, per git call [default]

_PACKAGE_DIR = Path(__file__).resolve().parent


def git_version(where: Path, tracked_file: Path | None = None) -> dict | None:
    """{"commit", "dirty"} of the git checkout holding ``where``, or None.

    With ``tracked_file``, None unless that file is tracked by the checkout
    (so an install inside some unrelated repository does not borrow its commit).
    """
    def git(*args: str) -> str:
        return subprocess.run(["git", *args], cwd=where, capture_output=True, text=True,
                              timeout=GIT_TIMEOUT_S, check=True).stdout.strip()

    try:
        if tracked_file is not None:
            git("ls-files", "--error-unmatch", str(tracked_file))
        commit = git("rev-parse", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no") != ""
    except (OSError, subprocess.SubprocessError):
        return None
    return {"commit": commit, "dirty": dirty}


def build_info(package_dir: Path = _PACKAGE_DIR) -> dict | None:
    """The stamp written at build time, or None when the package was not stamped."""
    path = package_dir / BUILD_INFO
    try:
        info = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return info if isinstance(info, dict) and info.get("commit") else None


def files_sha256(package_dir: Path = _PACKAGE_DIR) -> str:
    """sha256 over every ``.py`` file of the project's packages installed beside ``swarm``."""
    root = package_dir.parent
    digest = hashlib.sha256()
    for name in PACKAGES:
        pkg = root / name
        if not pkg.is_dir():
            continue
        for path in sorted(pkg.rglob("*.py")):
            rel = path.relative_to(root).as_posix()
            digest.update(rel.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def code_version(package_dir: Path = _PACKAGE_DIR) -> dict:
    """{"commit", "dirty", "source", "files_sha256"} of the running code (see the module)."""
    info = git_version(package_dir, package_dir / "__init__.py")
    if info is not None:
        source = "git"
    else:
        stamp = build_info(package_dir)
        if stamp is not None:
            info, source = {"commit": stamp["commit"], "dirty": stamp.get("dirty")}, "build"
        else:
            info, source = {"commit": None, "dirty": None}, "files"
    return {**info, "source": source, "files_sha256": files_sha256(package_dir)}


def describe(code: dict | None) -> str:
    """One line for a summary: the commit and where it came from."""
    code = code or {}
    digest = (code.get("files_sha256") or "")[:12]
    if not code.get("commit"):
        return f"commit unknown (no git checkout, no build stamp); code sha256 {digest or 'n/a'}"
    where = {"git": "from the source tree's git", "build": "stamped at build time"}.get(
        code.get("source"), "from git")
    dirty = ", with uncommitted changes" if code.get("dirty") else ""
    return f"commit {code['commit']} ({where}{dirty})" + (f"; code sha256 {digest}"
                                                          if digest else "")
