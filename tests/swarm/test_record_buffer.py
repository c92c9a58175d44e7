"""The record store: rows come back exactly as written, in blocks or in one; a record is
the world at its step, with its clusters."""

from dataclasses import fields

import numpy as np
import pytest

import swarm
from swarm import record, registry
from swarm.batch import as_batch
from swarm.record import ARRAY_FIELDS, RecordBuffer


def _row(k: int, n: int = 3, p: int = 4) -> dict:
    rng = np.random.default_rng(k)
    return dict(time_s=0.1 * k, n_clusters=k, largest=2 * k, n_held=k % 2,
                robot_xy=rng.random((n, 2)), robot_theta=rng.random(n),
                robot_holding=rng.integers(0, 2, n),
                puck_xy=rng.random((p, 2)), puck_level=rng.integers(0, 3, p),
                puck_holder=rng.integers(-1, n, p), puck_cluster=rng.integers(-1, p, p))


def _append(buf: RecordBuffer, row: dict) -> None:
    store, k = buf.next_slot()
    for f in ARRAY_FIELDS:
        getattr(store, f)[k] = row[f]
    buf.commit()


def test_the_store_holds_the_fields_of_a_record():
    assert record.RecordStore._fields == tuple(f.name for f in fields(record.Records))
    # 4 scalars of 8 bytes; per robot x, y, theta, holding (8 bytes each); per puck
    # x, y (8 bytes each) and level, holder, label (4 bytes each)
    assert record.record_bytes(3, 4) == 4 * 8 + 3 * 4 * 8 + 4 * (2 * 8 + 3 * 4) == 240


@pytest.mark.parametrize("reserve", [1 << 30, 1, 500])
def test_records_come_back_as_written(monkeypatch, reserve):
    # a record of 3 robots and 4 pucks is 240 bytes: 1 byte reserved gives a block per
    # record, 500 bytes blocks of two records (the last of the four part-filled)
    monkeypatch.setattr(record, "RESERVE_BYTES", reserve)
    rows = [_row(k) for k in range(7)]
    buf = RecordBuffer(10, 3, 4)
    for r in rows:
        _append(buf, r)
    assert len(buf) == 7 and len(buf._blocks) == {1 << 30: 1, 1: 7, 500: 4}[reserve]
    rec = buf.freeze()
    assert len(rec) == 7
    for f in ARRAY_FIELDS:
        expect = np.stack([np.asarray(r[f]) for r in rows])
        got = getattr(rec, f)
        assert got.shape == expect.shape and np.array_equal(got, expect), f
    assert rec.puck_level.dtype == np.int32 and rec.puck_cluster.dtype == np.int32
    assert rec.robot_xy.dtype == np.float64


def test_a_full_buffer_refuses_another_record():
    buf = RecordBuffer(2, 3, 4)
    _append(buf, _row(0))
    _append(buf, _row(1))
    with pytest.raises(IndexError, match="full"):
        buf.next_slot()
    with pytest.raises(ValueError, match="capacity"):
        RecordBuffer(0, 3, 4)


def test_a_record_is_the_world_at_its_step_and_stays_so():
    cd = swarm.World(swarm.Scenario(), 0).wp.cluster_dist
    g = 0.9 * cd   # within one cluster distance, more than a diameter apart
    pts = [[0.5, 0.5], [0.5 + g, 0.5], [0.5 + 2 * g, 0.5], [0.9, 0.9], [0.2, 0.9],
           [0.2 + g, 0.9]]
    s = swarm.scenario.build_scenario({"robots": {"count": 3},
                                       "pucks": {"layout": "custom", "positions": pts}})
    w = swarm.World(s, 5)
    w.pucks.holder[5] = 1   # lifted: in no cluster, so puck 4 is alone
    w.robots.holding[1] = 1
    buf = RecordBuffer(2, 3, 6)
    assert w.record_into(buf, 7) == (3, 1)   # {0, 1, 2}, {3}, {4}; one puck held
    rec = buf.freeze()
    assert rec.time_s[0] == 7 * s.time.dt and rec.n_held[0] == 1
    assert rec.n_clusters[0] == 3 and rec.largest[0] == 3
    lab = rec.puck_cluster[0]
    assert lab[5] == -1 and lab[0] == lab[1] == lab[2] and len({lab[0], lab[3], lab[4]}) == 3
    assert np.array_equal(rec.robot_xy[0], w.robots.xy)
    assert np.array_equal(rec.robot_theta[0], w.robots.theta)
    assert np.array_equal(rec.robot_holding[0], [0, 1, 0])
    assert np.array_equal(rec.puck_xy[0], pts)
    assert np.array_equal(rec.puck_holder[0], [-1, -1, -1, -1, -1, 1])
    assert np.array_equal(rec.puck_level[0], w.pucks.level)
    w.pucks.xy[:] = -1.0                 # the world moves on after the record
    w.robots.xy[:] = -1.0
    assert np.array_equal(rec.puck_xy[0], pts) and np.all(rec.robot_xy[0] != -1.0)


@pytest.mark.parametrize("limit_s, every_s, expected", [
    (3.0, 1.0, [0.0, 1.0, 2.0, 3.0]),        # the limit on a record step
    (2.5, 1.0, [0.0, 1.0, 2.0, 2.5]),        # and off one: the last step is recorded too
    (2.5, 10.0, [0.0, 2.5]),                 # an interval past the limit: start and end
])
def test_a_run_records_the_start_every_interval_and_the_end(limit_s, every_s, expected):
    s = swarm.apply_overrides(swarm.Scenario(), [f"time.limit_s={limit_s}",
                                                 f"time.record_every_s={every_s}"])
    res = swarm.run(s, "random_walk", seed=3)
    assert np.allclose(res.records.time_s, expected)
    # every record holds every puck
    assert res.records.puck_xy.shape == (len(expected), s.pucks.grid_rows * s.pucks.grid_cols, 2)


@pytest.mark.parametrize("rows_per_block", [None, 3, 1])
def test_the_compiled_run_loop_records_as_the_python_loop_does(monkeypatch, rows_per_block):
    # the compiled loop writes the records as they fall due; the per-robot path through
    # Python (the same rules, RowsAsBatch) writes each from Python. Small blocks make the
    # compiled loop stop at a full block and leave that record to Python.
    if rows_per_block is not None:
        monkeypatch.setattr(record, "RESERVE_BYTES", rows_per_block * record.record_bytes(2, 49))
    s = swarm.apply_overrides(swarm.Scenario(), ["time.limit_s=20", "time.record_every_s=0.5"])
    compiled = swarm.run(s, "random_walk", seed=2)
    python = swarm.run(s, as_batch(registry.get("random_walk")), seed=2)
    assert len(compiled.records) == len(python.records) == 41
    for f in ARRAY_FIELDS:
        assert np.array_equal(getattr(compiled.records, f), getattr(python.records, f)), f


def test_a_run_that_gathers_its_pucks_stops_at_that_record_in_either_loop():
    # three pucks that random_walk gathers into one cluster within the limit (seed 4:
    # at t = 335 s, the 68th record; one cluster earlier, but with a puck lifted): both
    # loops stop at the same record
    s = swarm.scenario.build_scenario({
        "pucks": {"layout": "custom", "positions": [[0.6, 0.6], [0.75, 0.6], [0.9, 0.7]]},
        "time": {"limit_s": 1800, "record_every_s": 5}})
    compiled = swarm.run(s, "random_walk", seed=4)
    python = swarm.run(s, as_batch(registry.get("random_walk")), seed=4)
    for res in (compiled, python):
        assert not res.censored and res.foraging_time_s == res.records.time_s[-1] == 335.0
        rec = res.records
        # finished: one cluster and no puck lifted; never before the last record
        assert rec.n_clusters[-1] == 1 and rec.n_held[-1] == 0
        assert ((rec.n_clusters[:-1] > 1) | (rec.n_held[:-1] > 0)).all()
    assert compiled.n_steps == python.n_steps == 3350
    for f in ARRAY_FIELDS:
        assert np.array_equal(getattr(compiled.records, f), getattr(python.records, f)), f
