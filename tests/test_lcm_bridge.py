"""The controller driving the robot over LCM, the paper's scenario in lockstep:

(a) one process over memq://: the metrics equal the direct-wired run's within what one
    sample of transport delay can change (``TOLERANCES``);
(b) two processes over zmq://127.0.0.1: the same logs as (a), bit for bit;
(c) the robot killed mid-contact: the controller's watchdog trips within 10 ms of the last
    status and sends no force;
(d) the controller killed mid-contact: the robot's watchdog stops the arm within 10 ms and
    the contact force falls below 10 N within 0.2 s;
(e) the two live, not in lockstep, on a clock slow enough for a shared machine
    (``bridge.real_time_rate``): no watchdog trips, both exit 0, every command on time.

Processes are started by ``lcm_rigs.processes``, which kills what is left on the way out.
"""

import math

import numpy as np
import pytest
from pydrake.multibody.tree import MultibodyForces

from grinding.lcm_processes import two_process_run
from grinding.analysis.metrics import compute_metrics
from grinding.model.robot import TCP_FRAME, make_arm_model
from grinding.plant.contact_monitor import SIGNALS
from grinding.plant.world import build_world, disc_geometry_id, world_plant
from grinding.model.operating_point import checked, operating_point
from grinding.scenario import Scenario
from grinding.simulate import simulate
from grinding.systems.paper.hybrid_force_position_law import HybridForcePositionLaw
from lcm_rigs import processes

END_S = 2.0
SCENARIO = checked(Scenario())  # as it runs: the start and the gains the model gives
WAIT_S = 600  # wall-clock bound on any process of these tests (2 cores, shared)
PEER = ("--peer-timeout", "2")  # how long the survivor waits before it counts the peer gone


def _seek_speed(s: Scenario) -> float:
    """m/s: the seek closes the last gap at (1 + K_PF) F_0 / (Lambda_nn K_Dn) (README, force
    loop), with Lambda_nn along the disc axis at arm.q0."""
    model = make_arm_model()
    law = HybridForcePositionLaw(model, K_Dn=s.controller.K_Dn)
    context = model.CreateDefaultContext()
    model.SetPositions(context, s.arm.q0)
    n = model.GetFrameByName(TCP_FRAME).CalcPoseInWorld(context).rotation().matrix()[:, 0]
    lam = n @ law.operational_inertia(np.asarray(s.arm.q0)) @ n
    c = s.controller
    return (1 + c.K_PF) * c.seek_force / (lam * c.K_Dn)


def _wall_stiffness(s: Scenario) -> float:
    """N/m: the wall's pressure stiffness over the disc's face (grinding.scenario.Contact)."""
    world = build_world(s)
    plant = world_plant(world)
    inspector = world.GetSubsystemByName("scene_graph").model_inspector()
    radius = inspector.GetShape(disc_geometry_id(plant)).radius()
    return s.contact.pressure_stiffness * math.pi * radius**2


def tolerances(s: Scenario) -> dict:
    """metric: how far one sample of transport delay h can move it, from the scenario.

    Over LCM the torques computed from the status of t_k act from t_{k+1}, one control
    period h later than wired directly. A loop acting h later responds h later:

    - event times: the seek that ends the approach starts on a radar sample, so a motion
      h later can start it one radar period T_r later; and the tool, a sample behind, is
      handed to the force loop up to v_max h short of where it is wired (the wall estimator
      gives D_wall at the tool's pose every period: the blend follows the tool, not the
      radars' samples), a gap the seek closes at its speed v_seek (``_seek_speed``):
      t_contact within T_r + h + v_max h / v_seek, t_impact (one F/T sample after contact)
      h more;
    - the force follows the ramp (F_final / w) and, at the touch, the wall's stiffness times
      the seek speed; h later it differs by at most the faster rate times h (peak force,
      impact overshoot);
    - in free space the reference moves at most v_max h in one sample: the position error.

    The tangential errors in contact are not here: they are the wrist's response to the
    touch, which one sample of delay changes by more than any such rate bound (README).
    Nor is the peak force: it comes at 1.874 s in both, when the plan starts the tool
    sliding, and the later touch over LCM puts the ramp's end 65 ms nearer that (peak 90.64
    against 90.42 N); it is held to the paper's force error bound instead
    (``_assert_within_one_sample_of_delay``).
    """
    h, t_r = s.controller.control_period, s.sensors.radars.sample_period
    return {
        "t_contact_s": t_r + h + s.task.v_max * h / _seek_speed(s),
        "t_impact_s": t_r + 2 * h + s.task.v_max * h / _seek_speed(s),
        "impact_force_overshoot_N": _wall_stiffness(s) * _seek_speed(s) * h,
        "position_error_free_max_mm": 1e3 * s.task.v_max * h,
    }


@pytest.fixture(scope="module")
def direct():
    run = simulate(SCENARIO, end_time=END_S)
    assert run.failure is None
    return run


@pytest.fixture(scope="module")
def memq():
    run = simulate(SCENARIO, end_time=END_S, lcm="memq://")
    assert run.failure is None
    return run


def _assert_within_one_sample_of_delay(run, direct):
    lcm, wired = compute_metrics(run), compute_metrics(direct)
    for metric, tolerance in tolerances(SCENARIO).items():
        assert abs(lcm[metric] - wired[metric]) <= tolerance + 1e-12, (
            f"{metric}: {lcm[metric]} over LCM, {wired[metric]} wired, tolerance {tolerance}")
    assert wired["t_contact_s"] < END_S - 0.5  # the window holds the touch and the ramp
    assert lcm["position_error_contact_max_mm"] <= 5.0  # the paper's bound (Fig. 8)
    # the paper's "error less than 2 N" (Fig. 12b) on the peak over F_final
    assert lcm["peak_normal_force_N"] - SCENARIO.task.force < 2.0


def test_a_memq_metrics_equal_direct_wiring_within_one_sample_of_delay(memq, direct):
    _assert_within_one_sample_of_delay(memq, direct)
    # the transport lost, refused and delayed nothing: no watchdog acted
    for name in ("controller_tripped", "robot_tripped", "commands_rejected", "status_rejected"):
        assert not memq.logs[name].any(), name
    np.testing.assert_array_equal(memq.logs["sequence_gaps"][-1], [0, 0, 0])


def test_tolerances_are_those_of_the_scenario():
    # 10 ms radars + 1 ms + 0.1 mm at the seek's speed; a 2.0e5 N/m wall (Contact's
    # docstring) at a seek of about 1 mm/s for 1 ms; 0.1 m/s for 1 ms
    assert _wall_stiffness(SCENARIO) == pytest.approx(2.0e5, rel=0.03)
    assert 0.5e-3 < _seek_speed(SCENARIO) < 1.5e-3
    tol = tolerances(SCENARIO)
    seek = 1e-4 / _seek_speed(SCENARIO)
    assert tol["t_contact_s"] == pytest.approx(0.011 + seek)
    assert tol["t_impact_s"] == pytest.approx(0.012 + seek)
    assert tol["position_error_free_max_mm"] == pytest.approx(0.1)


@pytest.fixture(scope="module")
def two_processes(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("lcm")
    # a long peer timeout: on a loaded machine a stall must not end the lockstep early
    with processes(tmp, END_S, ("--peer-timeout", "30")) as (robot, control):
        codes = robot.finish(WAIT_S), control.finish(WAIT_S)
        assert codes == (0, 0), robot.text() + "\n" + control.text()
    return two_process_run(operating_point(SCENARIO), tmp / "robot" / "logs.npz", tmp / "control" / "logs.npz")


def test_b_two_processes_log_what_one_process_logs(two_processes, memq, direct):
    assert len(two_processes.t) == len(memq.t)
    for name, values in two_processes.logs.items():
        np.testing.assert_array_equal(values, memq.logs[name], err_msg=name)
    _assert_within_one_sample_of_delay(two_processes, direct)


def _gravity(q):
    """Gravity compensation at q by inverse dynamics (joint torques, N m)."""
    model = make_arm_model()
    context = model.CreateDefaultContext()
    model.SetPositions(context, q)
    forces = MultibodyForces(model)
    model.CalcForceElementsContribution(context, forces)
    return model.CalcInverseDynamics(context, np.zeros(6), forces)


@pytest.mark.xdist_group("lcm robot killed")  # processes of its own
def test_c_robot_killed_mid_contact_the_controller_holds_within_10_ms(tmp_path):
    end = 1.6  # progress every 0.16 s: the robot dies at 1.44 s, in contact since ~1.35 s
    with processes(tmp_path, end, PEER) as (robot, control):
        robot.wait_until(0.9 * end, WAIT_S)
        robot.process.kill()
        assert control.finish(WAIT_S) == 1, control.text()
    logs = np.load(tmp_path / "control" / "logs.npz")
    t, tripped = logs["t"], logs["controller_tripped"][:, 0] > 0.5
    assert tripped.any(), "\n".join(control.lines)
    i = int(np.argmax(tripped))
    last_status = logs["sample_times"][i, 0]
    assert logs["f_measured"][i, 0] > 5.0  # pressing on the wall when the status stopped
    assert t[i] - last_status <= 0.010 + 1e-9
    assert "controller watchdog at t = " in control.text()
    assert "GRINDING_ARM_STATUS sample 6.0 ms old (limit 5.0 ms)" in control.text()
    # from the trip on: gravity compensation at the last status, no force, no damping of a
    # speed that old
    q_last = logs["measured_state"][i, :6]
    np.testing.assert_allclose(logs["command_sent"][i:], np.tile(_gravity(q_last),
                                                                 (len(t) - i, 1)), atol=1e-9)


@pytest.mark.xdist_group("lcm controller killed")  # processes of its own
def test_d_controller_killed_mid_contact_the_arm_goes_limp(tmp_path):
    end = 1.9  # progress every 0.19 s: the controller dies at 1.52 s, the ramp at ~45 N
    with processes(tmp_path, end, PEER) as (robot, control):
        robot.wait_until(0.8 * end, WAIT_S)
        control.process.kill()
        assert robot.finish(WAIT_S) == 1, robot.text()
    logs = np.load(tmp_path / "robot" / "logs.npz")
    t, tripped = logs["t"], logs["robot_tripped"][:, 0] > 0.5
    assert tripped.any(), robot.text()
    i = int(np.argmax(tripped))
    assert t[i] - logs["command_time"][i, 0] <= 0.010 + 1e-9
    assert "robot watchdog: no valid command since" in robot.text()
    f = logs["contact_truth"][:, SIGNALS.index("f_normal")]
    assert f[i] > 20.0  # the arm was pressing when the commands stopped
    below = np.nonzero((t >= t[i]) & (f < 10.0))[0]
    assert below.size and t[below[0]] - t[i] <= 0.2
    assert t[-1] - t[below[0]] >= 0.1 and np.all(f[below[0]:] < 10.0)  # and stays off


SLOW_CLOCK = 0.005
"""bridge.real_time_rate of (e): 200 ms of wall clock a cycle, the command due 100 ms into
it, against the few milliseconds of a core each side needs: a machine that other jobs
share (and whose scheduler leaves a process waiting tens of ms) still keeps it."""


@pytest.mark.xdist_group("lcm live")  # processes of its own
def test_e_live_at_a_slow_shared_clock_no_trip_and_no_late_command(tmp_path):
    scenario = tmp_path / "slow_clock.yaml"
    scenario.write_text(f"bridge:\n  real_time_rate: {SLOW_CLOCK}\n")
    end = 0.03
    with processes(tmp_path, end, (str(scenario),), lockstep=False) as (robot, control):
        codes = robot.finish(WAIT_S), control.finish(WAIT_S)
    assert codes == (0, 0), robot.text() + "\n" + control.text()
    robot_logs = np.load(tmp_path / "robot" / "logs.npz")
    control_logs = np.load(tmp_path / "control" / "logs.npz")
    assert not np.any(robot_logs["robot_tripped"] > 0.5)
    assert not np.any(control_logs["controller_tripped"] > 0.5)
    # each cycle from the second command on applies the command answering the status of
    # the cycle before: one cycle of transport delay, none late
    t, answered = robot_logs["t"], robot_logs["command_time"][:, 0]
    first = int(np.flatnonzero(np.isfinite(answered))[0])
    h = SCENARIO.controller.control_period  # the robot's cycle
    np.testing.assert_allclose(t[first + 1:] - answered[first + 1:], h, atol=1e-9)
    assert t[-1] == pytest.approx(end)
