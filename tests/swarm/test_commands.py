"""What a user sees from the commands: help with defaults, commented config, the echo of a run."""

import argparse
import sys

import tomlkit

import swarm
from swarm import cli
from swarm.scenario_toml import scenario_to_commented_toml

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def _subparsers(parser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            yield from action.choices.items()


def test_every_help_shows_every_meaningful_default():
    parser = cli.build_parser()
    checked = 0
    for name, sub in _subparsers(parser):
        text = " ".join(sub.format_help().split())
        for action in sub._actions:
            d = action.default
            if not action.option_strings or d is None or d is False or d == [] \
                    or d == argparse.SUPPRESS:
                continue
            assert f"(default: {d})" in text, f"swarm {name} {action.option_strings[0]}"
            checked += 1
    assert checked >= 9   # run --controller/--seed, study --executor, animate --fps, ...


def test_show_config_is_commented_and_loads_back_identically(capsys):
    nav = swarm.load_scenario(str(swarm.__path__[0] + "/scenarios/nav_u_trap.toml"))
    for scen in (swarm.canonical_scenario(),
                 swarm.apply_overrides(swarm.canonical_scenario(), ["robots.count=3"]), nav):
        text = scenario_to_commented_toml(scen)
        assert swarm.scenario_from_toml(text) == scen
        assert tomlkit.dumps(tomlkit.parse(text)) == text   # comments survive a round trip
    text = scenario_to_commented_toml(swarm.canonical_scenario())
    lines = text.splitlines()
    assert "width = 1.5 # m [seed]" in lines
    assert "dt = 0.1 # s, integration step [default]" in lines
    assert any(ln.startswith("# control_period_s: not set") for ln in lines)
    assert any(ln.startswith("# grid_spacing: not set") for ln in lines)
    assert any(ln.startswith("# goal: none") for ln in lines)
    assert tomllib.loads(text)["robots"]["count"] == 2
    assert cli.main(["show-config", "--set", "robots.count=4"]) == 0
    assert swarm.scenario_from_toml(capsys.readouterr().out).robots.count == 4


def test_run_echoes_what_it_ran_and_where_it_wrote(tmp_path, capsys):
    out = tmp_path / "trace"
    assert cli.main(["run", "--controller", "random_walk", "--seed", "3", "--set",
                     "time.limit_s=20", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "controller random_walk, seed 3, scenario the canonical scenario" in text
    assert "time.limit_s=20" in text
    assert "censored" in text or "foraging time" in text
    assert str(out) in text and (out / "manifest.json").exists()
