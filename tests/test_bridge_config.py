"""The bridge's configuration: scenario fields, periods and URLs refused in one line (exit 2)."""

import pytest

from grinding.bridge import transport
from grinding.bridge.wiring import periods
from grinding.cli import main
from grinding.scenario import ScenarioError, load_scenario


@pytest.mark.parametrize("text, words", [
    ("bridge: {command_timeout_s: 0.001}", ["bridge.command_timeout_s", "0.001", "[2 x"]),
    ("bridge: {command_timeout_s: 0.5}", ["bridge.command_timeout_s", "0.1]"]),
    ("bridge: {status_timeout_s: .nan}", ["bridge.status_timeout_s", "nan"]),
    ("bridge: {hold_time_constant_s: 0.0}", ["bridge.hold_time_constant_s", "1 - time_step"]),
    ("bridge: {real_time_rate: 0.0}", ["bridge.real_time_rate", "[0.001, 1]"]),
    ("bridge: {real_time_rate: 2.0}", ["bridge.real_time_rate", "1 = real time"]),
    ("bridge: {watchdog: 1}", ["bridge.watchdog", "unknown field"]),
    ("bridge: {rejected_in_a_row: 0}", ["bridge.rejected_in_a_row", ">= 1"]),
    ("bridge: {rejected_in_a_row: 2.5}", ["bridge.rejected_in_a_row", "whole number"]),
])
def test_bad_bridge_fields_are_named(text, words):
    with pytest.raises(ScenarioError) as error:
        load_scenario(text=text)
    assert all(w in str(error.value) for w in words), str(error.value)


def test_defaults_are_the_issues():
    s = load_scenario()
    b = s.bridge
    assert (b.command_timeout_s, b.status_timeout_s) == (0.01, 0.005)
    # as many rejected messages in a row as commands the robot's watchdog waits for
    assert b.rejected_in_a_row == round(b.command_timeout_s / s.plant.time_step) == 10


@pytest.mark.parametrize("text, words", [
    ("controller: {control_period: 0.0015}",
     ["controller.control_period", "whole number of plant.time_step"]),
    ("controller: {control_period: 0.002}", ["sensors.force_torque.sample_period", "0.001"]),
    ("sensors: {radars: {sample_period: 0.0025}}",
     ["sensors.radars.sample_period", "whole number"]),
])
def test_over_lcm_the_rates_must_fit_the_robots_cycle(text, words):
    with pytest.raises(ScenarioError) as error:
        periods(load_scenario(text=text))
    assert all(w in str(error.value) for w in words), str(error.value)


def test_a_cycle_of_whole_plant_steps_is_the_robots_cycle():
    s = load_scenario(text="controller: {control_period: 0.002}\n"
                           "sensors: {force_torque: {sample_period: 0.002}}")
    assert periods(s) == (0.002, 0.002, s.sensors.radars.sample_period)


@pytest.mark.parametrize("argv, words", [
    (["robot", "--lcm", "zmq://10.0.0.1:7000"], ["loopback"]),
    (["robot", "--lcm", "zmq://[::1]:7000"], ["not ::1"]),
    (["control", "--lcm", "zmq://127.0.0.1:7000?bind=0.0.0.0"], ["reads no options"]),
    (["control", "--lcm", "memq://"], ["memq://", "one process"]),
    (["robot", "--lcm", "tcpq://127.0.0.1:7700"], ["Java hub"]),
    (["run", "--lcm", "zmq://127.0.0.1:7000", "--out", "OUT"], ["memq:// only"]),
])
def test_the_cli_refuses_a_bad_url_in_one_line(argv, words, tmp_path, capsys, monkeypatch):
    # Refused before any bus exists: nothing is sent anywhere (0.0.0.0 and 10.0.0.1 here
    # are only text to refuse).
    def no_socket(*args, **kwargs):
        raise AssertionError(f"a bus was opened for {argv!r}")

    monkeypatch.setattr(transport, "LcmBus", no_socket)
    monkeypatch.setattr(transport, "ZmqBus", no_socket)
    argv = [str(tmp_path / "out") if a == "OUT" else a for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "Traceback" not in err
    assert all(w in err for w in words), err


def test_the_cli_refuses_a_bad_bridge_scenario_in_one_line(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text("bridge: {status_timeout_s: -1}\n")
    assert main(["control", str(path), "--lcm", "zmq://127.0.0.1:7000"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "bridge.status_timeout_s" in err
