"""Evolution runs: checkpoint + resume equals a straight run; corrupt input is refused."""

import filecmp

import numpy as np
import pytest

from legged import toy
from legged.evolve import CheckpointError, evolve

FILES = ("log.csv", "champion.json", "checkpoint.npz")


def _stages(protocol="staged"):
    return toy.stages(protocol, generations=5)


@pytest.mark.parametrize("protocol", ["staged", "unfrozen", "single"])
def test_interrupted_and_resumed_run_equals_a_straight_run_byte_for_byte(tmp_path, protocol):
    st = _stages(protocol)
    a = evolve("toy", protocol, 9, tmp_path / "a", stages=st)
    for stop in (3, 4):                 # stops inside stage 0 and just after stage 1 starts
        evolve("toy", protocol, 9, tmp_path / "b", stages=st, resume=True,
               max_generations=stop)
    b = evolve("toy", protocol, 9, tmp_path / "b", stages=st, resume=True)
    assert b.finished and np.array_equal(a.champion, b.champion)
    for f in FILES:
        assert filecmp.cmp(tmp_path / "a" / f, tmp_path / "b" / f, shallow=False), f


@pytest.mark.parametrize("protocol", ["staged", "unfrozen"])
@pytest.mark.parametrize("stops", [(2,), (2, 2), (4,), (1, 1, 1)])
def test_a_run_stopped_exactly_at_a_stage_boundary_resumes_like_a_straight_run(tmp_path, stops,
                                                                            protocol):
    stages = toy.stages(protocol, 2)   # 2 generations per stage: stop 2 ends stage 0
    a = evolve("toy", protocol, 5, tmp_path / "a", stages=stages)
    for stop in stops:
        evolve("toy", protocol, 5, tmp_path / "b", stages=stages, resume=True,
               max_generations=stop)
    b = evolve("toy", protocol, 5, tmp_path / "b", stages=stages, resume=True)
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


def _recording(monkeypatch):
    """Record every (genome, seed) the toy robot is asked to evaluate (serial executor)."""
    calls = []
    real = toy.evaluate

    def rec(genome, active, task, seed):
        calls.append((np.array(genome), int(seed)))
        return real(genome, active, task, seed)

    monkeypatch.setattr(toy, "evaluate", rec)
    return calls


@pytest.mark.parametrize("protocol", ["staged", "unfrozen"])
def test_the_next_stage_starts_from_the_champion_and_seeds_new_genes_near_zero(tmp_path,
                                                                             monkeypatch,
                                                                             protocol):
    from legged.ga import GAParams

    calls = _recording(monkeypatch)
    st = toy.stages(protocol, 3)
    ga = GAParams(pop_size=30, seed_sigma=0.1)
    res = evolve("toy", protocol, 2, tmp_path, ga, stages=st)
    first_pop = np.array([g for g, _ in calls[3 * 30: 4 * 30]])      # stage 1, generation 0
    champ0 = res.stage_champions[0][0]
    net = toy.build_network()
    new = np.zeros(net.n_params, bool)
    new[net.slices["s1"]] = True
    new[net.slices["s1->a0"]] = True
    assert np.array_equal(first_pop[0], np.where(new, 0.0, champ0))   # champion, new genes 0
    assert np.all(first_pop[:, ~new] == champ0[~new])                 # inherited: identical
    assert np.all(np.abs(first_pop[1:, new]) < 0.6)                   # 6 sigma
    assert 0.05 < np.std(first_pop[1:, new]) < 0.15
    # the champion with zero new genes reproduces its recorded stage-0 fitness exactly on the
    # episodes of the generation that recorded it (toy fitness ignores `active`)
    seeds = [s for g, s in calls[:3 * 30] if np.array_equal(g, champ0)]
    fits = [toy.evaluate(first_pop[0], np.ones(3, bool), st[0].task, s) for s in seeds]
    assert res.stage_champions[0][1] in fits
    later = np.array([g for g, _ in calls[4 * 30:]])                  # stage 1, generations 1-2
    moved = np.any(later[:, ~new] != champ0[~new], axis=1)
    if protocol == "staged":
        assert not moved.any()
    else:                                     # earlier genes evolve again
        assert moved.sum() > 5
