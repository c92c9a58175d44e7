"""Load a study folder (docs/studies.md) into tidy tables.

>>> study = load_study("out/compare_controllers")          # doctest: +SKIP
>>> study.results["foraging_time_min"]                      # doctest: +SKIP

``load_study`` returns a ``Study`` whose tables are pandas DataFrames when
pandas is installed (``as_pandas=None``, the default) and otherwise dicts
mapping column names to numpy arrays. Tables:

- ``results``     one row per run (results.csv)
- ``timeseries``  one row per run and record (timeseries.csv)
- ``clusters``    one row per cluster per record, from clusters.jsonl:
  group, controller, index, record, time_s, rank (0 = largest), size, cx, cy
- ``manifest``    the study's manifest.json as a dict

Cells are typed column by column: ``true``/``false`` become booleans, then
integers, then floats, otherwise strings. An empty cell is a missing value (the
result columns of a failed run); a boolean or integer column with missing
cells is read as floats with nan.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

Table = Any  # pandas.DataFrame or dict[str, np.ndarray]


@dataclass(frozen=True)
class Study:
    """The tables of one study folder."""

    path: Path
    manifest: dict
    results: Table
    timeseries: Table
    clusters: Table


def _column(cells: list[str]) -> np.ndarray:
    """Type one column; an empty cell is a missing value (a failed run's columns).

    Booleans and integers with missing cells become floats with nan.
    """
    present = [c for c in cells if c != ""]
    missing = len(present) < len(cells)
    if present and all(c in ("true", "false") for c in present):
        if not missing:
            return np.array([c == "true" for c in cells], dtype=bool)
        return np.array([np.nan if c == "" else float(c == "true") for c in cells])
    try:
        ints = [None if c == "" else int(c) for c in cells]
        if not missing:
            return np.array(ints, dtype=np.int64)
        return np.array([np.nan if v is None else float(v) for v in ints])
    except ValueError:
        pass
    try:
        return np.array([np.nan if c == "" else float(c) for c in cells], dtype=np.float64)
    except ValueError:
        return np.array(cells, dtype=object)


def read_csv(path: str | Path) -> dict[str, np.ndarray]:
    """A CSV file as a dict of typed numpy columns (no pandas needed)."""
    with open(path, encoding="utf-8", newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if header is None:
            return {}
        rows = list(reader)
    cols = list(zip(*rows, strict=True)) if rows else [() for _ in header]
    return {name: _column(list(cells)) for name, cells in zip(header, cols, strict=True)}


def read_clusters(path: str | Path) -> dict[str, np.ndarray]:
    """clusters.jsonl flattened to one row per cluster."""
    names = ("group", "controller", "index", "record", "time_s", "rank", "size", "cx", "cy")
    cols: dict[str, list] = {n: [] for n in names}
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            if not line.strip():
                continue
            rec = json.loads(line)
            for rank, (size, cx, cy) in enumerate(rec["clusters"]):
                for n, v in zip(names, (rec["group"], rec["controller"], rec["index"],
                                        rec["record"], rec["time_s"], rank, size, cx, cy),
                                strict=True):
                    cols[n].append(v)
    kinds = {"group": object, "controller": object, "time_s": np.float64,
             "cx": np.float64, "cy": np.float64}
    return {n: np.array(v, dtype=kinds.get(n, np.int64)) for n, v in cols.items()}


def _to_frame(table: dict[str, np.ndarray], as_pandas: bool) -> Table:
    if not as_pandas:
        return table
    import pandas as pd

    return pd.DataFrame(table)


def pandas_available() -> bool:
    try:
        import pandas  # noqa: F401
    except ImportError:
        return False
    return True


def load_study(path: str | Path, as_pandas: bool | None = None,
               clusters: bool = True) -> Study:
    """Load ``results.csv``, ``timeseries.csv``, ``clusters.jsonl`` and ``manifest.json``.

    as_pandas: True for DataFrames (needs pandas), False for dicts of numpy
    arrays, None for DataFrames when pandas is installed. ``clusters=False``
    skips the (largest) cluster table.
    """
    path = Path(path)
    if not (path / "results.csv").exists():
        raise FileNotFoundError(f"{path} is not a study folder (no results.csv)")
    if as_pandas is None:
        as_pandas = pandas_available()
    manifest = json.loads((path / "manifest.json").read_text(encoding="utf-8")) \
        if (path / "manifest.json").exists() else {}
    cl = read_clusters(path / "clusters.jsonl") if clusters and \
        (path / "clusters.jsonl").exists() else {}
    return Study(
        path=path, manifest=manifest,
        results=_to_frame(read_csv(path / "results.csv"), as_pandas),
        timeseries=_to_frame(read_csv(path / "timeseries.csv"), as_pandas),
        clusters=_to_frame(cl, as_pandas),
    )


def select(table: dict[str, np.ndarray], **equal: Any) -> dict[str, np.ndarray]:
    """Rows of a dict table where every named column equals the given value."""
    if not table:
        return table
    n = len(next(iter(table.values())))
    mask = np.ones(n, dtype=bool)
    for col, value in equal.items():
        mask &= table[col] == value
    return {k: v[mask] for k, v in table.items()}


def iter_run_clusters(path: str | Path):  # noqa: ANN201 - generator of tuples
    """Stream clusters.jsonl run by run: (group, index, times (k,), sizes per record).

    The file is written run by run, so one run is in memory at a time.
    """
    current = None
    times: list[float] = []
    sizes: list[list[int]] = []
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            if not line.strip():
                continue
            rec = json.loads(line)
            key = (rec["group"], rec["index"])
            if key != current:
                if current is not None:
                    yield current[0], current[1], np.array(times), sizes
                current, times, sizes = key, [], []
            times.append(rec["time_s"])
            sizes.append([c[0] for c in rec["clusters"]])
    if current is not None:
        yield current[0], current[1], np.array(times), sizes
