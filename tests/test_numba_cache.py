"""The numba cache keyed by the sources (swarm/_numba_cache.py) never runs stale code.

The end-to-end test works on a temporary copy of the packages: it edits a helper in
one file (``wrap_angle`` in swarm/kernels/kinematics.py) and checks that the cached
caller in another file (``start_turn`` in controllers/_motion.py) runs the new helper,
while numba's own cache (the mechanism switched off) demonstrably serves the old one.
"""

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from swarm import _numba_cache as nc

REPO = Path(__file__).resolve().parent.parent

PROBE = """
import numba, numpy as np
from controllers import _motion as mo
assert mo.__file__.startswith({root!r}), mo.__file__
m = np.zeros(8)
mo.start_turn(m, 0.25)
print(repr(float(m[mo.MEM_TARGET])), mo.start_turn.stats.cache_hits and 1 or 0,
      numba.config.CACHE_DIR)
"""


def _probe(root: Path, cache_root: Path, mechanism: str = "on") -> tuple[float, int, str]:
    env = dict(os.environ, PYTHONPATH=str(root), NUMBA_CACHE_DIR=str(cache_root),
               SWARM_NUMBA_CACHE=mechanism)
    out = subprocess.run([sys.executable, "-c", PROBE.format(root=str(root))], env=env,
                         cwd=root, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    value, hit, cache_dir = out.stdout.split()
    return float(value), int(hit), cache_dir


def _copy_packages(dst: Path) -> None:
    for package in nc.PACKAGES:
        shutil.copytree(REPO / package, dst / package,
                        ignore=shutil.ignore_patterns("__pycache__"))


@pytest.mark.slow
def test_editing_a_helper_in_another_file_recompiles_its_caller(tmp_path):
    root = tmp_path / "tree"
    _copy_packages(root)
    cache_root = tmp_path / "numba"

    value, hit, first_dir = _probe(root, cache_root)
    assert (value, hit) == (0.25, 0)
    assert Path(first_dir).parent == cache_root          # the user's dir is the root
    assert Path(first_dir).name.startswith(nc.PREFIX)
    value, hit, again_dir = _probe(root, cache_root)
    assert (value, hit, again_dir) == (0.25, 1, first_dir)  # the cache is really used
    # numba's own cache, for the control below: caller cached in the tree's __pycache__
    assert _probe(root, cache_root, "off")[:2] == (0.25, 0)

    helper = root / "swarm" / "kernels" / "kinematics.py"
    text = helper.read_text()
    old = "    if -math.pi < a <= math.pi:\n        return a\n"
    assert text.count(old) == 1
    helper.write_text(text.replace(old, old.replace("return a", "return a + 1.0")))

    value, hit, new_dir = _probe(root, cache_root)
    assert value == 1.25, "the caller ran the old helper"
    assert hit == 0 and new_dir != first_dir
    # control: numba alone keys start_turn on controllers/_motion.py only -> stale code
    stale, stale_hit, _ = _probe(root, cache_root, "off")
    assert (stale, stale_hit) == (0.25, 1), "numba's own cache no longer goes stale?"


def _tree(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text)


def test_source_hash_sees_every_edit_addition_and_rename(tmp_path):
    _tree(tmp_path, {"swarm/a.py": "x = 1\n", "controllers/b.py": "y = 2\n",
                     "legged/sub/c.py": "z = 3\n", "swarm/__pycache__/junk.py": "j\n",
                     "swarm/notes.txt": "n\n"})
    base = nc.source_hash(tmp_path)
    assert base == nc.source_hash(tmp_path)
    # files that are not sources leave the hash alone
    (tmp_path / "swarm/notes.txt").write_text("changed\n")
    (tmp_path / "swarm/__pycache__/junk.py").write_text("changed\n")
    assert nc.source_hash(tmp_path) == base
    for edit in ({"legged/sub/c.py": "z = 4\n"}, {"controllers/new.py": ""}):
        _tree(tmp_path, edit)
        changed = nc.source_hash(tmp_path)
        assert changed != base
        base = changed
    (tmp_path / "swarm/a.py").rename(tmp_path / "swarm/a2.py")
    assert nc.source_hash(tmp_path) != base
    # only the named packages count
    assert nc.source_hash(tmp_path, ("swarm",)) != nc.source_hash(tmp_path)


def test_default_root_respects_the_users_numba_cache_dir(monkeypatch, tmp_path):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    assert nc.default_root() == tmp_path / "mine"
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert nc.default_root() == tmp_path / "xdg" / "swarm-foraging" / "numba"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert nc.default_root() == tmp_path / "home" / ".cache" / "swarm-foraging" / "numba"


def test_prune_keeps_the_most_recent_and_the_recently_used(tmp_path):
    now = time.time()
    ages_h = [0.0, 5.0, 1.5, 30.0, 2.0, 9.0]  # hours since last use
    folders = []
    for k, age in enumerate(ages_h):
        f = tmp_path / f"{nc.PREFIX}{k:016x}"
        f.mkdir()
        os.utime(f, (now - age * 3600, now - age * 3600))
        folders.append(f)
    other = tmp_path / "someone-elses-cache"
    other.mkdir()
    os.utime(other, (now - 1e6, now - 1e6))
    deleted = nc.prune(tmp_path, keep=2, current=folders[3], min_age_s=1.75 * 3600)
    # kept: the 2 newest (0 h, 1.5 h), current (30 h); deleted: 2 h, 5 h, 9 h
    assert sorted(deleted) == sorted([folders[1], folders[4], folders[5]])
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [folders[0].name, folders[2].name, folders[3].name, other.name])
    with pytest.raises(ValueError, match="keep"):
        nc.prune(tmp_path, keep=0)


def test_the_package_uses_the_hash_folder_of_its_own_sources():
    import numba

    folder = nc.activate()
    if os.environ.get(nc.ENV_SWITCH, "").lower() == "off":
        pytest.skip("mechanism switched off in this environment")
    assert folder is not None and numba.config.CACHE_DIR == str(folder)
    assert folder.name == nc.PREFIX + nc.source_hash()[:nc.HASH_CHARS]
    from controllers import _motion
    from swarm import step

    # numba fixed the cache folder of these kernels when it decorated them
    for dispatcher in (step.move_all, _motion.start_turn):
        assert dispatcher._cache._cache_path.startswith(str(folder))
