"""Scenario files: defaults, and clear errors naming the field."""

import pytest

from grinding.scenario import Scenario, ScenarioError, load_scenario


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
    ("wall: {radius: abc}", ["wall.radius", "expected a float", "'abc'"]),
    ("seed: 1.5", ["seed", "expected a int"]),
    ("arm: {q0: [0, 0, a, 0, 0, 0]}", ["arm.q0[2]", "expected a float"]),
    ("wall: {shape: round}", ["wall.shape", "'flat' or 'cylinder'"]),
    ("contact: {relaxation_time: 0.0}", ["contact.relaxation_time", "positive"]),
    ("arm: {q0: [0, 0, 0]}", ["arm.q0", "6 finite"]),
    ("wall: [1, 2]", ["wall", "expected a mapping"]),
])
def test_bad_scenarios_name_the_field(text, names):
    with pytest.raises(ScenarioError) as error:
        load_scenario(text=text)
    for name in names:
        assert name in str(error.value)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ScenarioError, match="nothing.yaml.*does not exist"):
        load_scenario(tmp_path / "nothing.yaml")
