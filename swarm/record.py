"""What a run leaves behind: records in memory, and traces on disk.

``Records`` holds one entry per record (the start, then every record
interval): cluster counts and sizes, robot poses and every puck's position,
level, holder and cluster label. ``save_trace`` writes a folder with a JSON
manifest (scenario, seed, controller, versions) and the arrays as one NPZ;
``load_trace`` reads it back.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np


class RecordStore(NamedTuple):
    """A block of records, written in place (``swarm.kernels.recording.record_world``):
    the fields of ``Records`` with room for ``len(time_s)`` records."""

    time_s: np.ndarray         # (cap,)
    n_clusters: np.ndarray     # (cap,) int64
    largest: np.ndarray        # (cap,) int64
    n_held: np.ndarray         # (cap,) int64
    robot_xy: np.ndarray       # (cap, n, 2)
    robot_theta: np.ndarray    # (cap, n)
    robot_holding: np.ndarray  # (cap, n) int64
    puck_xy: np.ndarray        # (cap, p, 2)
    puck_level: np.ndarray     # (cap, p) int32: per-puck integers fit int32, half the memory
    puck_holder: np.ndarray    # (cap, p) int32
    puck_cluster: np.ndarray   # (cap, p) int32


#: the fields of a record, in ``RecordStore``'s order
ARRAY_FIELDS = RecordStore._fields


class Cluster(NamedTuple):
    size: int
    cx: float
    cy: float


@dataclass(frozen=True)
class Records:
    time_s: np.ndarray        # (k,) s
    n_clusters: np.ndarray    # (k,) int64
    largest: np.ndarray       # (k,) int64
    n_held: np.ndarray        # (k,) int64
    robot_xy: np.ndarray      # (k, n, 2) m
    robot_theta: np.ndarray   # (k, n) rad
    robot_holding: np.ndarray  # (k, n) int64 pucks held by each robot
    puck_xy: np.ndarray       # (k, p, 2) m
    puck_level: np.ndarray    # (k, p) int32
    puck_holder: np.ndarray   # (k, p) int32
    puck_cluster: np.ndarray  # (k, p) int32, -1 for lifted pucks

    def __len__(self) -> int:
        return int(self.time_s.shape[0])

    def clusters(self, i: int) -> list[Cluster]:
        """Clusters of record i, largest first (ties by label)."""
        lab = self.puck_cluster[i]
        out = []
        for c in range(int(self.n_clusters[i])):
            members = lab == c
            xy = self.puck_xy[i][members]
            out.append((c, Cluster(int(members.sum()), float(xy[:, 0].mean()),
                                   float(xy[:, 1].mean()))))
        out.sort(key=lambda t: (-t[1].size, t[0]))
        return [cl for _, cl in out]


def make_record_store(capacity: int, n_robots: int, n_pucks: int) -> RecordStore:
    """Room for ``capacity`` records (``np.empty``: pages are touched as records are
    written)."""
    k, n, p = capacity, n_robots, n_pucks
    i8, i4 = np.int64, np.int32
    return RecordStore(np.empty(k), np.empty(k, i8), np.empty(k, i8), np.empty(k, i8),
                       np.empty((k, n, 2)), np.empty((k, n)), np.empty((k, n), i8),
                       np.empty((k, p, 2)), np.empty((k, p), i4), np.empty((k, p), i4),
                       np.empty((k, p), i4))


def record_bytes(n_robots: int, n_pucks: int) -> int:
    """Bytes of one record of ``n_robots`` robots and ``n_pucks`` pucks."""
    return sum(a.nbytes for a in make_record_store(1, n_robots, n_pucks))


#: address space reserved at once for records (bytes): a run's records up to this size
#: are one block, handed out without a copy
RESERVE_BYTES = 1 << 30


class RecordBuffer:
    """The records of one run, written in place into preallocated blocks.

    The first block has room for every record the run can make (``capacity``), or for
    as many as ``RESERVE_BYTES`` holds; only the pages of records written are touched,
    so the room left over costs address space, not memory. ``freeze`` hands out views
    of a single block (no copy: a run's peak memory is its records, not its records
    plus a stacked copy of its largest field) and joins the blocks of the rare run
    that needed more. A record is written by ``next_slot`` (the block and row to
    write), then ``commit``.
    """

    def __init__(self, capacity: int, n_robots: int, n_pucks: int) -> None:
        if capacity < 1:
            raise ValueError(f"RecordBuffer capacity must be >= 1, got {capacity}")
        self.capacity = int(capacity)
        self.n_robots, self.n_pucks = int(n_robots), int(n_pucks)
        per = max(record_bytes(n_robots, n_pucks), 1)
        self.block_len = max(1, min(self.capacity, RESERVE_BYTES // per))
        self._blocks: list[RecordStore] = []
        self._count = 0

    def __len__(self) -> int:
        return self._count

    def next_slot(self) -> tuple[RecordStore, int]:
        """The block and row where the next record goes (a new block when the last is
        full)."""
        k = self._count
        if k == self.capacity:
            raise IndexError(f"RecordBuffer is full ({self.capacity} records)")
        if k == self.block_len * len(self._blocks):
            self._blocks.append(make_record_store(self.block_len, self.n_robots,
                                                  self.n_pucks))
        return self._blocks[-1], k - self.block_len * (len(self._blocks) - 1)

    def commit(self, rows: int = 1) -> None:
        """The row ``next_slot`` gave (and the ``rows - 1`` after it, in its block) are
        written: they are records now."""
        if rows < 0 or self._count + rows > self.block_len * len(self._blocks):
            raise IndexError(f"RecordBuffer.commit({rows}): past the rows handed out")
        self._count += rows

    def freeze(self) -> Records:
        """The records written so far (views of the buffer: write no more after this)."""
        k = self._count
        if k == 0:
            return Records(**{f: np.zeros(0) for f in ARRAY_FIELDS})
        if len(self._blocks) == 1:
            return Records(**{f: getattr(self._blocks[0], f)[:k] for f in ARRAY_FIELDS})
        last = k - self.block_len * (len(self._blocks) - 1)
        return Records(**{f: np.concatenate([getattr(b, f) for b in self._blocks[:-1]]
                                            + [getattr(self._blocks[-1], f)[:last]])
                          for f in ARRAY_FIELDS})


@dataclass(frozen=True)
class RunResult:
    """One run: its outcome, its records and where it came from."""

    scenario: Any
    controller: str
    controller_params: dict
    seed: int
    n_steps: int
    foraging_time_s: float          # first record with one cluster and none held; nan if none
    censored: bool
    goal_reached: bool
    goal_time_s: float              # nan unless goal_reached
    path_length: np.ndarray         # (n,) m
    min_clearance: np.ndarray       # (n,) m
    events: dict
    records: Records
    wall_time_s: float = 0.0
    versions: dict = field(default_factory=dict)

    @property
    def foraging_time_min(self) -> float:
        return self.foraging_time_s / 60.0

    def manifest(self) -> dict:
        from swarm.scenario import scenario_to_dict

        return {
            "scenario": scenario_to_dict(self.scenario),
            "controller": self.controller,
            "controller_params": self.controller_params,
            "seed": self.seed,
            "n_steps": self.n_steps,
            "foraging_time_s": None if math.isnan(self.foraging_time_s) else self.foraging_time_s,
            "censored": self.censored,
            "goal_reached": self.goal_reached,
            "goal_time_s": None if math.isnan(self.goal_time_s) else self.goal_time_s,
            "path_length": self.path_length.tolist(),
            "min_clearance": self.min_clearance.tolist(),
            "events": self.events,
            "wall_time_s": self.wall_time_s,
            "versions": self.versions,
        }


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write a file so that readers see the old content or the new, never a part."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def save_trace(result: RunResult, out_dir: str | Path) -> Path:
    """Write ``manifest.json`` and ``records.npz`` into ``out_dir``."""
    import io

    out = Path(out_dir)
    buf = io.BytesIO()
    np.savez_compressed(buf, **{f: getattr(result.records, f) for f in ARRAY_FIELDS})
    atomic_write_bytes(out / "records.npz", buf.getvalue())
    atomic_write_bytes(out / "manifest.json",
                       json.dumps(result.manifest(), indent=2, sort_keys=True).encode())
    return out


def load_trace(out_dir: str | Path) -> RunResult:
    """Read a trace written by ``save_trace``."""
    from swarm.scenario import build_scenario

    out = Path(out_dir)
    m = json.loads((out / "manifest.json").read_text())
    with np.load(out / "records.npz") as z:
        records = Records(**{f: z[f] for f in ARRAY_FIELDS})

    def num(x: Any) -> float:
        return math.nan if x is None else float(x)

    return RunResult(
        scenario=build_scenario(m["scenario"]), controller=m["controller"],
        controller_params=m["controller_params"], seed=m["seed"], n_steps=m["n_steps"],
        foraging_time_s=num(m["foraging_time_s"]), censored=m["censored"],
        goal_reached=m["goal_reached"], goal_time_s=num(m["goal_time_s"]),
        path_length=np.array(m["path_length"]), min_clearance=np.array(m["min_clearance"]),
        events=m["events"], records=records, wall_time_s=m["wall_time_s"],
        versions=m["versions"])
