"""The `legged` command: evolve, replay, bad input."""

import json

import pytest

from legged.cli import main
from legged.replay import load_champion


def test_evolve_toy_runs_then_replay_prints_the_fitness(tmp_path, capsys):
    out = tmp_path / "toy"
    assert main(["evolve", "toy", "--protocol", "staged", "--runs", "2", "--out", str(out),
                 "--generations", "3,3", "--quiet"]) == 0
    rows = (out / "results.csv").read_text().splitlines()
    assert len(rows) == 3
    champ = out / "run_001" / "champion.json"
    ch = load_champion(champ)
    assert ch.stage == "second" and ch.active.all()
    capsys.readouterr()
    assert main(["replay", str(champ)]) == 0
    printed = capsys.readouterr().out.splitlines()
    # the toy's fitness by hand: minus the squared distance to genes 0.1 (i - 4), plus
    # 1e-3 times the episode's uniform draw (seed 0)
    from swarm.kernels import rng
    d2 = sum((g - 0.1 * (i - 4)) ** 2 for i, g in enumerate(ch.genome))
    want = -d2 + 1e-3 * rng.uniform(0, rng.STREAM_PLUGIN, -1, 0, 0)
    assert printed[0].startswith("fitness ")
    assert float(printed[0].split()[1]) == pytest.approx(want, abs=1e-6)
    assert json.loads((out / "runs.json").read_text())["generations"] == [3, 3]


def test_khepera_evolve_and_replay_draw_png_and_gif(tmp_path, capsys):
    out = tmp_path / "k"
    assert main(["evolve", "khepera", "--protocol", "single", "--out", str(out),
                 "--generations", "3", "--ga", "pop_size=4", "--episodes", "1",
                 "--quiet"]) == 0
    champ = out / "run_000" / "champion.json"
    ch = load_champion(champ)
    capsys.readouterr()
    assert main(["replay", str(champ), "--seed", "2", "--out", str(tmp_path / "r")]) == 0
    text = capsys.readouterr().out
    assert (tmp_path / "r.png").stat().st_size > 0 and (tmp_path / "r.gif").stat().st_size > 0
    assert text.startswith("fitness ")
    from legged.khepera import robot as R
    want = R.evaluate(ch.genome, ch.active, ch.task, 2)
    assert float(text.split()[1]) == pytest.approx(want, abs=1e-6)


@pytest.mark.parametrize("value,want", [("4", [4, 4]), ("2,5", [2, 5])])
def test_generations_is_one_value_for_every_stage_or_one_per_stage(tmp_path, value, want):
    out = tmp_path / "g"
    assert main(["evolve", "toy", "--protocol", "staged", "--out", str(out),
                 "--generations", value, "--ga", "pop_size=4", "--quiet"]) == 0
    assert json.loads((out / "runs.json").read_text())["generations"] == want
    log = (out / "run_000" / "log.csv").read_text().splitlines()[1:]
    stages = [int(r.split(",")[0]) for r in log]
    assert [stages.count(0), stages.count(1)] == want


def test_second_evolve_into_the_same_folder_needs_resume(tmp_path):
    args = ["evolve", "toy", "--out", str(tmp_path), "--generations", "1,1", "--quiet"]
    main(args)
    before = (tmp_path / "run_000" / "checkpoint.npz").read_bytes()
    with pytest.raises(SystemExit, match="resume"):
        main(args)
    main(args + ["--resume"])
    assert (tmp_path / "run_000" / "checkpoint.npz").read_bytes() == before


@pytest.mark.parametrize("args,msg", [
    (["evolve", "khepra", "--out", "x"], "did you mean 'khepera'"),
    (["evolve", "toy", "--protocol", "triple", "--out", "x"], "protocol"),
    (["evolve", "toy", "--generations", "1,2,3", "--out", "x"], "needs 1 or 2 values"),
    (["evolve", "toy", "--generations", "0", "--out", "x"], ">= 1"),
    (["evolve", "toy", "--generations", "a", "--out", "x"], "comma list"),
    (["evolve", "toy", "--ga", "pop_size=1", "--out", "x"], "pop_size"),
    (["evolve", "toy", "--ga", "popsize=5", "--out", "x"], "key=value"),
])
def test_bad_command_lines_get_a_clear_error(args, msg, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit, match=msg):
        main(args)


def test_replay_refuses_a_file_that_is_not_a_champion(tmp_path):
    bad = tmp_path / "c.json"
    bad.write_text("{\"robot\": \"toy\"}")
    with pytest.raises(SystemExit, match="not a champion"):
        main(["replay", str(bad)])
