"""Loading a study folder into tidy tables."""

import json

import numpy as np
import pytest

from swarm import replicates, results
from swarm.replicates import RunTask

FAKE = "fake_engine:run"


@pytest.fixture
def study(tmp_path):
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "studies"))
    import swarm

    scen = swarm.apply_overrides(swarm.canonical_scenario(), [
        "arena.width=0.5", "arena.height=0.5", "pucks.grid_rows=2", "pucks.grid_cols=2",
        "time.limit_s=120.0", "time.record_every_s=10.0"])
    tasks = [RunTask(group=c, index=i, seed=100 + i, scenario=scen, controller=c, run_fn=FAKE)
             for c in ("immune", "explode") for i in range(2)]
    replicates.run_replicates(tmp_path, tasks, executor="serial", progress=False)
    replicates.write_manifest(tmp_path, {"study": "t", "config": {}, "seeds": {}})
    replicates.assemble(tmp_path, tasks)
    return tmp_path


def test_results_are_typed_columns_with_one_row_per_run(study):
    st = results.load_study(study, as_pandas=False)
    r = st.results
    assert list(r["group"]) == ["immune", "immune", "explode", "explode"]
    assert r["index"].dtype == np.int64 and r["seed"].dtype == np.int64
    ok = r["status"] == "ok"
    assert ok.tolist() == [True, True, False, False]
    # a failed run's result cells are missing (nan), its error is kept
    assert np.all(np.isnan(r["foraging_time_s"][~ok]))
    assert np.isnan(r["censored"][2]) and r["censored"][0] in (0.0, 1.0)
    assert all("RuntimeError" in e for e in r["error"][~ok])
    assert st.manifest["study"] == "t"


def test_timeseries_and_clusters_match_the_run_files(study):
    st = results.load_study(study, as_pandas=False)
    payload = json.loads((study / "runs" / "immune" / "00001.json").read_text())
    ts = results.select(st.timeseries, group="immune", index=1)
    assert ts["n_clusters"].tolist() == payload["timeseries"]["n_clusters"]
    cl = results.select(st.clusters, group="immune", index=1)
    assert len(cl["size"]) == sum(len(c) for c in payload["clusters"])
    # each record's cluster sizes add up to the pucks on the floor (4, none held here)
    for k in np.unique(cl["record"]):
        assert cl["size"][cl["record"] == k].sum() == 4


def test_pandas_is_used_only_when_installed(study):
    if results.pandas_available():
        import pandas as pd

        assert isinstance(results.load_study(study).results, pd.DataFrame)
    else:
        assert isinstance(results.load_study(study).results, dict)
        with pytest.raises(ImportError):
            results.load_study(study, as_pandas=True)


def test_a_folder_without_results_is_refused(tmp_path):
    with pytest.raises(FileNotFoundError, match="not a study folder"):
        results.load_study(tmp_path)
