"""A run that fails part way says why in one line and keeps what it logged."""

import json

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

import grinding.simulate
from grinding.cli import main
from grinding.scenario import Scenario
from grinding.versions import versions

FAIL_AT = 0.3


class FailingSimulator(Simulator):
    """Drake's Simulator whose solver "fails" once past FAIL_AT, as SAP does when it
    cannot converge (RuntimeError with a multi-line message)."""

    def AdvanceTo(self, t):
        if t > FAIL_AT:
            super().AdvanceTo(FAIL_AT)
            raise RuntimeError("The SAP solver failed to converge at simulation time = 0.3.\n"
                               "Reasons for divergence and possible solutions include: ...")
        return super().AdvanceTo(t)


@pytest.fixture
def failing(monkeypatch):
    monkeypatch.setattr(grinding.simulate, "Simulator", FailingSimulator)


def test_failure_is_one_line_and_logs_are_kept(failing):
    run = grinding.simulate.simulate(Scenario(), end_time=1.0)
    assert run.failure.startswith("simulation failed at t = 0.300 s: The SAP solver")
    assert "\n" not in run.failure
    # Logged every 1 ms from the first control update up to the failure, nothing after.
    assert run.t[0] == pytest.approx(1e-3) and run.t[-1] == pytest.approx(FAIL_AT)
    assert len(run.t) == pytest.approx(FAIL_AT / 1e-3, abs=1)
    assert np.all(np.isfinite(run.logs["arm_state"]))


def test_cli_writes_what_it_has_and_exits_1(failing, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", "--end-time", "1.0", "--no-reference", "--out", str(out)]) == 1
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["completed"] is False and "0.300 s" in metrics["failure"]
    assert metrics["sim_time_s"] == pytest.approx(FAIL_AT)
    assert metrics["versions"] == versions()  # which code made these numbers
    assert list(metrics["limits"]["joint_speed_ratio_max"]) == [f"joint_{i}" for i in
                                                               range(1, 7)]
    assert np.load(out / "logs.npz")["t"][-1] == pytest.approx(FAIL_AT)
    assert (out / "scenario.yaml").exists() and (out / "fig11_12_force.png").exists()
    assert "simulation failed at t = 0.300 s" in capsys.readouterr().err
