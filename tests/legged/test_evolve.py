"""Evolution runs: checkpoint + resume equals a straight run; corrupt input is refused."""

import filecmp

import numpy as np
import pytest

from legged import toy
from legged.evolve import CheckpointError, evolve

FILES = ("log.csv", "champion.json", "checkpoint.npz")


def _stages():
    return toy.stages("staged", generations=5)


def test_interrupted_and_resumed_run_equals_a_straight_run_byte_for_byte(tmp_path):
    a = evolve("toy", "staged", 9, tmp_path / "a", stages=_stages())
    for stop in (3, 4):                 # stops inside stage 0 and just after stage 1 starts
        evolve("toy", "staged", 9, tmp_path / "b", stages=_stages(), resume=True,
               max_generations=stop)
    b = evolve("toy", "staged", 9, tmp_path / "b", stages=_stages(), resume=True)
    assert b.finished and np.array_equal(a.champion, b.champion)
    for f in FILES:
        assert filecmp.cmp(tmp_path / "a" / f, tmp_path / "b" / f, shallow=False), f


@pytest.mark.parametrize("stops", [(2,), (2, 2), (4,)])
def test_a_run_stopped_exactly_at_a_stage_boundary_resumes_like_a_straight_run(tmp_path, stops):
    stages = toy.stages("staged", 2)   # 2 generations per stage: stop 2 ends stage 0
    a = evolve("toy", "staged", 5, tmp_path / "a", stages=stages)
    for stop in stops:
        evolve("toy", "staged", 5, tmp_path / "b", stages=stages, resume=True,
               max_generations=stop)
    b = evolve("toy", "staged", 5, tmp_path / "b", stages=stages, resume=True)
    assert b.finished and np.array_equal(a.champion, b.champion)
    for f in FILES:
        assert filecmp.cmp(tmp_path / "a" / f, tmp_path / "b" / f, shallow=False), f


def test_process_executor_gives_the_same_result_as_serial(tmp_path):
    a = evolve("toy", "staged", 4, tmp_path / "a", stages=toy.stages("staged", 2))
    b = evolve("toy", "staged", 4, tmp_path / "b", stages=toy.stages("staged", 2),
               executor="process", workers=2)
    assert np.array_equal(a.champion, b.champion)
    assert filecmp.cmp(tmp_path / "a" / "log.csv", tmp_path / "b" / "log.csv", shallow=False)


def test_dask_executor_gives_the_same_result_as_serial(tmp_path):
    pytest.importorskip("dask.distributed")
    a = evolve("toy", "staged", 4, tmp_path / "a", stages=toy.stages("staged", 2))
    b = evolve("toy", "staged", 4, tmp_path / "b", stages=toy.stages("staged", 2),
               executor="dask", workers=2)
    assert np.array_equal(a.champion, b.champion)
    assert filecmp.cmp(tmp_path / "a" / "log.csv", tmp_path / "b" / "log.csv", shallow=False)


def test_corrupt_checkpoint_is_refused_and_left_untouched(tmp_path):
    evolve("toy", "staged", 1, tmp_path, stages=_stages(), max_generations=2)
    ck = tmp_path / "checkpoint.npz"
    data = bytearray(ck.read_bytes())
    data[len(data) // 2] ^= 0xFF
    ck.write_bytes(bytes(data))
    before = {f: (tmp_path / f).read_bytes() for f in ("checkpoint.npz", "log.csv")}
    with pytest.raises(CheckpointError):
        evolve("toy", "staged", 1, tmp_path, stages=_stages(), resume=True)
    assert {f: (tmp_path / f).read_bytes() for f in before} == before


def test_existing_run_is_not_overwritten_without_resume(tmp_path):
    evolve("toy", "staged", 1, tmp_path, stages=_stages(), max_generations=1)
    before = (tmp_path / "checkpoint.npz").read_bytes()
    with pytest.raises(FileExistsError):
        evolve("toy", "staged", 1, tmp_path, stages=_stages())
    with pytest.raises(CheckpointError, match="another run"):
        evolve("toy", "staged", 2, tmp_path, stages=_stages(), resume=True)
    assert (tmp_path / "checkpoint.npz").read_bytes() == before


def test_log_has_one_row_per_generation_with_growing_evaluations(tmp_path):
    res = evolve("toy", "single", 0, tmp_path, stages=toy.stages("single", 3))
    lines = (tmp_path / "log.csv").read_text().splitlines()
    assert lines[0] == "stage,generation,evaluations,best,mean,sd"
    assert len(lines) == 1 + 6
    assert [int(r.split(",")[2]) for r in lines[1:]] == [100 * i for i in range(1, 7)]
    assert res.fitness == pytest.approx(res.log[:, 3].max())


def test_resuming_a_finished_run_changes_nothing_and_returns_its_champion(tmp_path):
    a = evolve("toy", "staged", 6, tmp_path, stages=toy.stages("staged", 2))
    before = {f: (tmp_path / f).read_bytes() for f in FILES}
    b = evolve("toy", "staged", 6, tmp_path, stages=toy.stages("staged", 2), resume=True)
    assert b.finished and np.array_equal(a.champion, b.champion) and a.fitness == b.fitness
    assert {f: (tmp_path / f).read_bytes() for f in FILES} == before
