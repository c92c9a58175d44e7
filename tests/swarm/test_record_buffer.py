"""The record store: rows come back exactly as written, in blocks or in one."""

import numpy as np
import pytest

import swarm
from swarm import record
from swarm.record import ARRAY_FIELDS, RecordBuffer


def _row(k: int, n: int = 3, p: int = 4) -> dict:
    rng = np.random.default_rng(k)
    return dict(time_s=0.1 * k, n_clusters=k, largest=2 * k, n_held=k % 2,
                robot_xy=rng.random((n, 2)), robot_theta=rng.random(n),
                robot_holding=rng.integers(0, 2, n),
                puck_xy=rng.random((p, 2)), puck_level=rng.integers(0, 3, p),
                puck_holder=rng.integers(-1, n, p), puck_cluster=rng.integers(-1, p, p))


@pytest.mark.parametrize("reserve", [1 << 30, 1, 300])
def test_records_come_back_as_written(monkeypatch, reserve):
    # 1 byte: a block per record; 300 bytes: blocks of a few records, the last part-filled
    monkeypatch.setattr(record, "RESERVE_BYTES", reserve)
    rows = [_row(k) for k in range(7)]
    buf = RecordBuffer(10)
    for r in rows:
        buf.append(**r)
    assert len(buf) == 7
    rec = buf.freeze()
    assert len(rec) == 7
    for f in ARRAY_FIELDS:
        expect = np.stack([np.asarray(r[f]) for r in rows])
        got = getattr(rec, f)
        assert got.shape == expect.shape and np.array_equal(got, expect), f
    assert rec.puck_level.dtype == np.int32 and rec.puck_cluster.dtype == np.int32
    assert rec.robot_xy.dtype == np.float64


def test_a_full_buffer_refuses_another_record():
    buf = RecordBuffer(2)
    buf.append(**_row(0))
    buf.append(**_row(1))
    with pytest.raises(IndexError, match="full"):
        buf.append(**_row(2))
    with pytest.raises(ValueError, match="capacity"):
        RecordBuffer(0)


def test_a_record_is_a_copy_of_the_world_not_a_view():
    row = _row(0)
    buf = RecordBuffer(3)
    buf.append(**row)
    before = row["puck_xy"].copy()
    row["puck_xy"][:] = -1.0           # the world moves on after the record
    assert np.array_equal(buf.freeze().puck_xy[0], before)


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
