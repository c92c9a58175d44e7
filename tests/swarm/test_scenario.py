import pytest

import swarm
from swarm.scenario import ScenarioError, build_scenario


def test_defaults_are_the_spec_canonical_task():
    s = swarm.Scenario()
    assert (s.arena.width, s.arena.height, s.robots.count, s.robots.radius) == (1.5, 1.5, 2, 0.036)
    assert (s.pucks.radius, s.pucks.grid_rows, s.pucks.grid_cols) == (0.015, 7, 7)
    assert s.time.record_every_s == 60.0 and s.sensors.ir_range == 0.072
    # grid spacing side / 8, centred
    pts = swarm.scenario.puck_layout_points(s)
    assert len(pts) == 49 and pts[0] == pytest.approx((1.5 / 8, 1.5 / 8))


def test_show_config_toml_loads_back_unchanged():
    s = swarm.apply_overrides(swarm.Scenario(), [
        "robots.count=3", "goal.x=1.0", "goal.y=1.2",
        "obstacles=[{kind='circle', x=0.3, y=0.3, radius=0.05}]"])
    assert swarm.scenario_from_toml(swarm.scenario_to_toml(s)) == s
    assert swarm.scenario_from_toml(swarm.scenario_to_toml(swarm.Scenario())) == swarm.Scenario()


def test_overrides_parse_toml_values():
    s = swarm.apply_overrides(swarm.Scenario(), ["robots.count=3", "gripper.mode=beckers",
                                                 "time.dt=0.05"])
    assert s.robots.count == 3 and s.gripper.mode == "beckers" and s.time.dt == 0.05


@pytest.mark.parametrize("override, message", [
    ("robots.cont=3", r"robots\.cont: unknown key \(did you mean 'robots\.count'\?\)"),
    ("robot.count=3", r"did you mean 'robots'\?"),
    ("arena.width=0", r"arena\.width: Input should be greater than 0"),
    ("time.dt=-0.1", r"time\.dt: Input should be greater than 0"),
    ("robots.radius=-1", r"robots\.radius: Input should be greater than 0"),
    ("gripper.scoop_tolerance=1.5",
     r"gripper\.scoop_tolerance: an opening of 0\.075 m .*\(0\.072 m\); tolerance in \[0, 1\.4\]"),
    ("gripper.scoop_tolerance=-0.1",
     r"gripper\.scoop_tolerance: Input should be greater than or equal to 0"),
    ("gripper.scoop_width=0.029", r"gripper\.scoop_width: an opening of 0\.029 m must lie "
     r"between one puck diameter \(0\.03 m\) and the robot's diameter \(0\.072 m\)"),
    ("robots.omega_max=40.0", r"robots\.omega_max: 40\.0 rad/s x time\.dt 0\.1 s must be < pi"),
    ("pucks.positions=[[2.0, 0.5]]", r"outside the arena"),
    ("pucks.grid_spacing=0.01", r"pucks\.grid_spacing: .* makes pucks overlap"),
    ("pucks.grid_spacing=0.3", r"outside the arena"),
    ("gripper.mode=grabby", r"gripper\.mode: Input should be 'tsankova' or 'beckers'"),
])
def test_bad_input_is_refused_naming_the_key_and_range(override, message):
    extra = ["pucks.layout='custom'"] if "positions" in override else []
    with pytest.raises(ScenarioError, match=message):
        swarm.apply_overrides(swarm.Scenario(), extra + [override])


def test_more_robots_than_fit_are_refused_after_bounded_tries():
    s = swarm.apply_overrides(swarm.Scenario(), ["robots.count=400",
                                                 "robots.placement_tries=200"])
    with pytest.raises(ScenarioError, match=r"robots\.count: could not place robot \d+ of 400"):
        swarm.run(s, "random_walk", seed=1)


def test_a_random_layout_that_does_not_fit_is_refused():
    # refused while the scenario is built: 3000 discs cannot fit in the arena
    with pytest.raises(ScenarioError, match=r"pucks\.count: could not place"):
        s = swarm.apply_overrides(swarm.Scenario(), ["pucks.layout='random'",
                                                     "pucks.count=3000",
                                                     "pucks.placement_tries=50"])
        swarm.run(s, "random_walk", seed=1)


def test_overlapping_start_poses_are_refused():
    s = build_scenario({"robots": {"count": 2, "start_poses": [[0.5, 0.5, 0], [0.52, 0.5, 0]]}})
    with pytest.raises(ScenarioError, match=r"robots\.start_poses\[1\]"):
        swarm.run(s, "random_walk", seed=1)


def test_a_scenario_file_loads_with_overrides(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text("[robots]\ncount = 4\n[time]\nlimit_s = 60.0\n")
    s = swarm.load_scenario(f, ["robots.count=5"])
    assert s.robots.count == 5 and s.time.limit_s == 60.0


def test_random_start_poses_do_not_overlap_and_depend_on_the_seed():
    s = swarm.apply_overrides(swarm.Scenario(), ["robots.count=30"])
    a = swarm.World(s, 1).robots.xy
    b = swarm.World(s, 2).robots.xy
    import numpy as np
    d = np.hypot(*(a[:, None] - a[None]).transpose(2, 0, 1))
    np.fill_diagonal(d, 1.0)
    assert d.min() >= 2 * s.robots.radius
    assert not np.array_equal(a, b)


def test_every_scenario_field_says_where_its_default_comes_from():
    """Each field's description carries a provenance tag: [seed], [lit], [default] or [option]."""
    import re

    from pydantic import BaseModel

    untagged = []

    def walk(model: type[BaseModel], prefix: str) -> None:
        for name, field in model.model_fields.items():
            ann = field.annotation
            if isinstance(ann, type) and issubclass(ann, BaseModel):
                walk(ann, f"{prefix}{name}.")
            elif name != "name" and not re.search(r"\[(seed|lit|default|option)[]:,]",
                                                  field.description or ""):
                untagged.append(prefix + name)

    walk(swarm.Scenario, "")
    assert untagged == []
