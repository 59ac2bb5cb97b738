"""The safety layer in closed loop: the paper's scenario, shortened, with a fault
or a limit that makes the force limiter or the joint guard act; bounds from ground truth.

Measured with the limiter off (safety.force_limit_factor 10): a 60 N under-reading F/T
sensor from 2.5 s drives the true normal force to 142.1 N, above the 135 N limit.
"""

import numpy as np
import pytest

from grinding.analysis.metrics import compute_metrics
from grinding.plant.contact_monitor import SIGNALS
from grinding.scenario import load_scenario
from grinding.simulate import simulate

NARROW_JOINT_1 = """
safety:
  position_margin: 0.02
  joint_position_limits: [[-0.05, 0.05], [-1.57, 2.36], [-2.62, 2.62], [-3.14, 3.14],
                          [-2.0, 2.0], [-2.0, 2.0]]
"""


def _run(text, end_time):
    run = simulate(load_scenario(text=text), end_time=end_time)
    assert run.failure is None
    return run, compute_metrics(run)


@pytest.mark.xdist_group("safety ceiling")  # a run of its own
def test_ceiling_holds_the_limit_when_the_sensor_under_reads():
    # F_x of the sensor + 60 N: the measured normal force reads 60 N low from 2.5 s on,
    # and the force loop pushes harder; F_cmd <= 135 - 9 N keeps the true force down.
    run, m = _run("faults: {ft_bias: [0, 0, 0, 60.0, 0, 0]}", 3.0)
    limits = m["limits"]
    assert limits["normal_force_limit_N"] == pytest.approx(135.0)
    assert 115.0 <= limits["normal_force_max_after_impact_N"] < 135.0
    assert not limits["normal_force_limit_tripped"]
    limited = limits["safety_actions"]["force_command_limited"]
    assert 2.5 <= limited["first_s"] <= 2.6 and limited["duration_s"] >= 0.45
    assert limits["safety_actions"]["torque_clipped"]["duration_s"] == 0.0


@pytest.mark.xdist_group("safety reflex")  # a run of its own
def test_reflex_holds_a_limit_at_the_task_force():
    # limit = 1.0 x 90 N, trip level 81 N: the force loop asks for 90 N, the limiter
    # holds the true force at the trip level and below the limit after the impact window.
    run, m = _run("safety: {force_limit_factor: 1.0}", 2.6)
    limits = m["limits"]
    assert limits["normal_force_max_after_impact_N"] < 90.0
    assert limits["safety_actions"]["force_reflex"]["duration_s"] >= 0.25
    last = run.t > run.t[-1] - 0.5
    f_normal = run.logs["contact_truth"][:, SIGNALS.index("f_normal")]
    assert np.mean(f_normal[last]) == pytest.approx(81.0, abs=2.0)


@pytest.mark.xdist_group("safety joint guard")  # a run of its own
def test_joint_guard_holds_a_narrowed_joint_limit():
    # The path sweeps 0.15 m along the wall, which takes joint 1 to ~0.1 rad; its range
    # is narrowed to +-0.05 rad with a 0.02 rad margin.
    run, m = _run(NARROW_JOINT_1, 3.3)
    limits = m["limits"]
    q_1 = run.logs["arm_state"][:, 0]
    assert 0.03 < np.max(q_1) < 0.05  # into the margin, not past the limit
    assert list(limits["joint_position_margin_min_rad"])[0] == "joint_1"
    assert limits["joint_position_margin_min_rad"]["joint_1"] > 0
    assert not limits["joint_position_limit_tripped"]
    guard = limits["safety_actions"]["position_guard"]
    assert guard["first_s"] is not None and guard["duration_s"] >= 0.3
    assert max(limits["joint_speed_ratio_max"].values()) < 1.0
    assert not limits["joint_velocity_limit_tripped"]
