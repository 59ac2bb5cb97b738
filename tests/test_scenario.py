"""Scenario files: defaults, and clear errors naming the field."""

from pathlib import Path

import pytest

from grinding.model.operating_point import checked
from grinding.scenario import Scenario, ScenarioError, load_scenario


def _load(text):
    """The scenario as ``grinding run`` takes it: loaded, then checked against its arm."""
    return checked(load_scenario(text=text))


def test_defaults_are_the_paper_scenario():
    s = load_scenario()
    assert s == Scenario()
    assert s.plant.time_step == 1e-3


def test_yaml_overrides_nested_fields(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("wall:\n  shape: cylinder\n  radius: 2.0\nseed: 7\n")
    s = load_scenario(path)
    assert (s.wall.shape, s.wall.radius, s.seed) == ("cylinder", 2.0, 7)
    assert s.wall.surface_point == [1.5, 0.0, 1.2]


def test_exponent_without_sign_is_a_float():
    # YAML 1.1 reads 2e6 as a string; a user means 2,000,000.
    assert load_scenario(text="contact: {pressure_stiffness: 2e6}").contact \
        .pressure_stiffness == 2.0e6


@pytest.mark.parametrize("text, names", [
    ("wal: {}", ["wal", "did you mean 'wall'"]),
    ("wall: {distnce: 2.0}", ["wall.distnce", "unknown field"]),
    ("sensors: {radars: {max_rnge: 2.0}}", ["sensors.radars.max_rnge", "max_range"]),
    ("wall: {radius: abc}", ["wall.radius", "expected a number", "'abc'"]),
    ("seed: 1.5", ["seed", "expected a whole number"]),
    ("arm: {q0: [0, 0, a, 0, 0, 0]}", ["arm.q0[2]", "expected a number"]),
    ("wall: {shape: round}", ["wall.shape", "'flat', 'cylinder' or 'mesh'"]),
    ("contact: {hunt_crossley_dissipation: 0.0}", ["contact.hunt_crossley_dissipation",
                                                   "(0, 100]"]),
    ("arm: {q0: [0, 0, 0]}", ["arm.q0", "6 finite"]),
    ("wall: [1, 2]", ["wall", "expected a mapping"]),
    ("task: {force: 500.0}", ["task.force", "500.0", "300"]),
    ("task: {force: -90.0}", ["task.force", "-90.0"]),
    ("controller: {K_PF: -1.0}", ["controller.K_PF", "-1.0", "in [0, 1)"]),
    ("controller: {K_PF: 1.5}", ["controller.K_PF", "1.5", "loop gain"]),
    # M_i = 20 / 144 = 0.139 kg m^2 against joint 5's 0.268: gain 2.27 (feedthrough_gain)
    ("controller: {wrist: {omega_i: 12.0}}", ["controller.wrist.K_i", "20.0", "gain 2.27"]),
    ("controller: {position_bandwidth: 0.0}", ["controller.position_bandwidth", "[0.1, 500]"]),
    ("controller: {wrist: {K_i: -5.0}}", ["controller.wrist.K_i", "-5.0", "[0.001, 10000]"]),
    ("controller: {transition: soft}", ["controller.transition", "'smooth' or 'direct'"]),
    ("controller: {seek_force: 0.5}", ["controller.seek_force", "contact_force_threshold"]),
    ("controller: {ramp_lead: -2.0}", ["controller.ramp_lead", "-2.0", "non-negative, N"]),
    ("contact: {pressure_stiffness: -1.0}", ["contact.pressure_stiffness", "[1e4, 1e10]"]),
    ("contact: {static_friction: 0.01, dynamic_friction: 0.02}",
     ["contact.dynamic_friction", "static_friction"]),
    ("sensors: {radars: {max_range: 0.0}}", ["sensors.radars.max_range", "(0, 10]"]),
    ("sensors: {force_torque: {range: [20, 20, 20, 900, 500]}}",
     ["sensors.force_torque.range", "6 positive numbers"]),
    ("sensors: {force_torque: {range: [20, 20, 0, 900, 500, 500]}}",
     ["sensors.force_torque.range", "6 positive numbers"]),
    ("sensors: {encoders: {position_range: -1.0}}", ["sensors.encoders.position_range",
                                                    "positive"]),
    ("sensors: {force_torque: {range: [20, 20, 20, 120, 500, 500]}}",
     ["safety.force_limit_factor", "axial 120 N", "the F/T must see the force limit"]),
    ("sensors: {force_torque: {noise_std: [0, 0, 0]}}",
     ["sensors.force_torque.noise_std", "6 finite"]),
    ("sensors: {force_torque: {resolution: [0, 0, 0, -0.25, 0, 0]}}",
     ["sensors.force_torque.resolution", "non-negative"]),
    ("wall: {yaw_deg: 60.0}", ["wall.yaw_deg", "60.0", "45"]),
    ("task: {waypoints: [[1.5, 0.0]], dwell_s: [0.0]}", ["task.waypoints", "[x, y, z]"]),
    ("task: {dwell_s: [1.0]}", ["task.dwell_s", "4 non-negative"]),
    ("disturbance: {impact: -2.0}", ["disturbance.impact", "[0, 100] N m"]),
    ("plant: {time_step: 0.1}", ["plant.time_step", "0.01"]),
    ("disturbance: {enabled: 3}", ["disturbance.enabled", "expected true or false"]),
    ("task: {area: {along: [0, 0.2, 0], across: [0, 0.1, -0.1]}}",
     ["task.area.across", "perpendicular"]),
    ("task: {area: {along: [0, 0, 0]}}", ["task.area.along", "1 mm"]),
    ("task: {area: {origin: [1.5, 0.0]}}", ["task.area.origin", "3 finite"]),
    ("task: {overlap: -0.1}", ["task.overlap", "non-negative"]),
    ("task: {pass_spacing: 0.0}", ["task.pass_spacing", "positive"]),
    ("task: {coverage_target: 0.0}", ["task.coverage_target", "(0, 1]"]),
    ("task: {repass_budget_s: -1.0}", ["task.repass_budget_s", "non-negative"]),
    ("task: {repass_force_min: 0.5}", ["task.repass_force_min", "contact_force_threshold"]),
    ("task: {planner: mesh}", ["task.planner", "'map' or 'plane'"]),
    ("task: {force_beside: 0.5}", ["task.force_beside", "contact_force_threshold = 1 N"]),
    ("task: {force_beside: .inf}", ["task.force_beside", "finite"]),
    ("task: {scan_speed: 5.0}", ["task.scan_speed", "[0.001, 2] m/s"]),
    ("controller: {plan_clock: {band: -1.0}}", ["controller.plan_clock.band", "positive"]),
    ("controller: {plan_clock: {max_wait_s: .nan}}", ["controller.plan_clock.max_wait_s"]),
    ("controller: {edge_stop: {dark_samples: 0}}", ["controller.edge_stop.dark_samples",
                                                    "[1, 1000]"]),
    ("removal: {cell_size: 0.1}", ["removal.cell_size", "0.05"]),
    ("removal: {sample_period: 0.0001}", ["removal.sample_period", "plant.time_step"]),
])
def test_bad_scenarios_name_the_field(text, names):
    with pytest.raises(ScenarioError) as error:
        _load(text)
    for name in names:
        assert name in str(error.value)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ScenarioError, match="nothing.yaml.*does not exist"):
        load_scenario(tmp_path / "nothing.yaml")


def test_cli_exits_2_with_one_line_for_a_bad_scenario(tmp_path, capsys):
    from grinding.cli import main

    path = tmp_path / "bad.yaml"
    path.write_text("task: {force: 500.0}\n")
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "task.force" in err and "Traceback" not in err


def test_cli_exits_2_for_an_out_folder_that_cannot_be_written(tmp_path, capsys):
    from grinding.cli import main

    blocker = tmp_path / "a_file"
    blocker.write_text("")
    assert main(["run", "--out", str(blocker / "out")]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and "cannot write" in err


NARROW = "[[-0.05, 0.05], [-1.57, 2.36], [-2.62, 2.62], [-3.14, 3.14], [-2, 2], [-2, 2]]"


@pytest.mark.parametrize("text, names", [
    ("safety: {force_limit_factor: 0.8}", ["safety.force_limit_factor", "0.8", "[1, 10]"]),
    ("safety: {force_margin_factor: 1.5}", ["safety.force_margin_factor", "1.5", "[0, "]),
    ("safety: {reflex_gain: -0.1}", ["safety.reflex_gain", "non-negative"]),
    ("safety: {reflex_gain: 0.99}", ["safety.reflex_gain", "0.99", "0.975"]),
    ("safety: {velocity_fraction: 1.0}", ["safety.velocity_fraction", "(0, 1)"]),
    ("safety: {position_margin: 2.0}", ["safety.position_margin", "2.0", "half"]),
    ("safety: {joint_position_limits: [[-3.0, 3.0]]}",
     ["safety.joint_position_limits", "6 pairs"]),
    ("safety: {joint_position_limits: [[-3.0, 3.0], [-1, 1], [-1, 1], [-1, 1], [-1, 1], "
     "[-1, 1]]}", ["safety.joint_position_limits", "within the arm's", "-2.97"]),
    (f"safety: {{joint_position_limits: {NARROW}}}",  # margin 0.1 > half of 0.1 rad
     ["safety.position_margin", "0.1", "0.05"]),
    (f"safety: {{joint_position_limits: {NARROW}, position_margin: 0.02}}\n"
     "arm: {q0: [0.1, 0.42, -0.15, 0, -0.27, 0]}", ["arm.q0", "safety.joint_position_limits"]),
])
def test_bad_safety_options_name_the_field(text, names):
    with pytest.raises(ScenarioError) as error:
        _load(text)
    for name in names:
        assert name in str(error.value)


BAD_FILES = [
    # name, bytes (None: not a file), what the one line must say
    ("syntax", b"seed: 0\nwall: {radius: 1.0\n",
     ["not valid YAML at line 3, column 1", "expected ',' or '}'"]),
    ("indentation", b"wall:\n  radius: 2.0\n    width: 3\n",
     ["not valid YAML at line 3, column 10", "mapping values are not allowed"]),
    ("empty", b"", ["is empty"]),
    ("comments only", b"# a scenario\n", ["is empty"]),
    ("not UTF-8", b"seed: 0\nwall: {shape: \xe9}\n", ["not UTF-8", "0xe9", "line 2, column 15"]),
    ("NUL", b"seed: 0\x00\n", ["line 1, column 8", "#x0000"]),
    ("NUL after wide characters", "# é ü\nseed: 0\x00\n".encode(),
     ["line 2, column 8", "#x0000"]),
    ("tag", b"wall: !Box {radius: 2.0}\n", ["line 1, column 7", "tag (!Box)"]),
    ("key twice", b"seed: 1\nseed: 2\n", ["line 2, column 1", "'seed' given twice"]),
    ("top-level list", b"- seed: 1\n", ["the scenario: expected a mapping"]),
    ("directory", None, ["is a directory"]),
    ("missing", None, ["does not exist"]),
    ("unreadable", b"seed: 0\n", ["cannot be read (Permission denied)"]),
]
COMMANDS = {
    "run": ["run", "{file}", "--out", "{out}"],
    "compare": ["compare", "{file}", "--out", "{out}"],
    "faults": ["faults", "{file}", "--out", "{out}"],
    "graph": ["graph", "{file}", "--out", "{out}/graph.svg"],
    "check": ["check", "{file}"],
}


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("name, data, says", BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_every_command_exits_2_with_one_line_for_a_file_that_is_no_scenario(
        tmp_path, capsys, monkeypatch, command, name, data, says):
    from grinding.cli import main

    file = tmp_path / "scenario.yaml"
    if name == "directory":
        file.mkdir()
    elif data is not None:
        file.write_bytes(data)
    if name == "unreadable":  # the tests may run as root, whom chmod does not stop
        real = Path.read_bytes
        monkeypatch.setattr(Path, "read_bytes", lambda self: (_ for _ in ()).throw(
            PermissionError(13, "Permission denied")) if self == file else real(self))
    out = tmp_path / "out"
    argv = [a.format(file=file, out=out) for a in COMMANDS[command]]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("grinding: ") and "Traceback" not in err
    for fragment in says:
        assert fragment in err, err
    assert not out.exists()  # nothing written before the scenario was read


@pytest.mark.parametrize("text, names", [
    ("wall: {radius: .nan}", ["wall.radius = nan", "finite"]),
    ("contact: {static_friction: .inf}", ["contact.static_friction = inf", "finite"]),
    ("wall: {radius: 1e400}", ["wall.radius = inf", "finite"]),
    ("task: {force: 1" + "0" * 400 + "}", ["task.force", "finite"]),  # an int too big
    ("seed: -1", ["seed = -1", "[0, 2**32)"]),
    ("seed: 99999999999999999999", ["seed", "[0, 2**32)"]),
    ("wall: {radius: '2.0'}", ["wall.radius", "expected a number", "'2.0'"]),
    ("1: 2", ["the scenario", "key 1 is not a field name"]),
    ("null: 2", ["key None is not a field name"]),
    ("wall: &w {radius: 2.0}\ncontact: *w", ["contact.radius", "unknown field"]),
    ("_template: 3", ["_template", "unknown field"]),
])
def test_odd_values_name_the_field(text, names):
    with pytest.raises(ScenarioError) as error:
        load_scenario(text=text)
    for name in names:
        assert name in str(error.value)


def test_a_huge_alias_is_not_expanded_into_the_message():
    # Nine levels of lists of ten aliases: 10^9 numbers if the message printed the value.
    nested = "&a0 [" + ", ".join(["1.0"] * 10) + "]"
    for k in range(1, 10):
        nested = f"&a{k} [{nested}" + f", *a{k - 1}" * 9 + "]"
    with pytest.raises(ScenarioError) as error:
        load_scenario(text=f"task: {{waypoints: {nested}}}")
    assert "task.waypoints[0][0]: expected a number" in str(error.value)
    assert len(str(error.value)) < 400


@pytest.mark.parametrize("text, value", [
    ("wall: {radius: 2e1}", 20.0), ("wall: {radius: +.5}", 0.5),
    ("wall: {radius: 1_0}", 10.0), ("wall: {<<: {radius: 2.0}}", 2.0),
    ("wall: {radius: 0x10}", 16.0)])
def test_yaml_numbers_as_a_user_means_them(text, value):
    assert load_scenario(text=text).wall.radius == value


def test_the_typed_scenario_is_what_drakes_yaml_loader_makes_of_the_same_data():
    # Every shipped scenario (its bases merged), built from the checked data directly and by
    # Drake's yaml_load_typed from the same data written as YAML: equal, types included.
    from pydrake.common.yaml import yaml_dump, yaml_load_typed

    from grinding.scenario.loader import _check, _layers, typed
    from grinding.scenario.shipped import SCENARIOS_DIR

    files = [f for f in sorted(SCENARIOS_DIR.glob("*.yaml"))]
    assert len(files) >= 10
    for file in files:
        data = _layers(file.read_text(), str(file), file, True)
        _check(data, Scenario, "")
        ours, drakes = typed(Scenario, data), yaml_load_typed(schema=Scenario, data=yaml_dump(data))
        assert ours == drakes and repr(ours) == repr(drakes), file.name
