"""swarm.provenance: the commit of the code that ran, from git, a build stamp, or neither."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import swarm
from swarm import provenance

PKG = Path(swarm.__file__).resolve().parent
ROOT = PKG.parent


def _git_head():
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                              text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def _copy_install(tmp_path: Path) -> Path:
    """The project's packages copied outside any git checkout, as an install would be."""
    for name in provenance.PACKAGES:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, tmp_path / name,
                            ignore=shutil.ignore_patterns("__pycache__", provenance.BUILD_INFO))
    return tmp_path / "swarm"


def test_a_source_checkout_reports_its_git_commit():
    head = _git_head()
    if head is None or not (ROOT / ".git").exists():
        pytest.skip("not running from a git checkout")
    code = provenance.code_version()
    assert code["source"] == "git" and code["commit"] == head
    assert "from the source tree's git" in provenance.describe(code)


def test_an_install_without_git_uses_the_build_stamp(tmp_path):
    pkg = _copy_install(tmp_path)
    (pkg / provenance.BUILD_INFO).write_text(json.dumps({"commit": "abc123", "dirty": False}))
    code = provenance.code_version(pkg)
    assert (code["commit"], code["source"], code["dirty"]) == ("abc123", "build", False)
    assert "commit abc123 (stamped at build time)" in provenance.describe(code)


def test_an_install_without_git_or_stamp_says_so_and_keeps_a_digest(tmp_path):
    pkg = _copy_install(tmp_path)
    code = provenance.code_version(pkg)
    assert code["commit"] is None and code["source"] == "files"
    assert "commit unknown" in provenance.describe(code)
    # the digest is of the code: equal for an identical copy, different after any edit
    other = _copy_install(tmp_path / "again")
    assert provenance.files_sha256(other) == code["files_sha256"]
    target = other.parent / "controllers" / "random_walk.py"
    target.write_text(target.read_text() + "\n# edited\n")
    assert provenance.files_sha256(other) != code["files_sha256"]


def test_the_build_hook_stamps_the_commit_of_the_checkout(tmp_path):
    pytest.importorskip("setuptools")
    head = _git_head()
    if head is None or not (ROOT / "setup.py").exists():
        pytest.skip("not running from a git checkout")
    res = subprocess.run([sys.executable, "setup.py", "-q", "build_py", "--build-lib",
                          str(tmp_path)], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    stamp = json.loads((tmp_path / "swarm" / provenance.BUILD_INFO).read_text())
    assert stamp["commit"] == head
