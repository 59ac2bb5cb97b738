"""OrientationCommand (Sec. II-E): the disc axis held on the radars' wall normal, on a
roll-pitch-yaw wrist (the project's arm), a roll-bend-roll one (the KUKA KR 16-2) and one
whose axle joint sits between the pointing joints."""

import math
from pathlib import Path

import numpy as np
import pytest
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RotationMatrix

from rigs import with_arm_model

from grinding.model.operating_point import checked
from grinding.model.robot import make_arm_model, set_arm_positions
from grinding.scenario import Arm, Pose, load_scenario
from grinding.model.arm_state import wrist_roles
from grinding.systems.paper.orientation_command import (OrientationCommand, pointing_angles,
                                                  wall_normal_in_tool)

H_S = 1e-3
KUKA = Path(__file__).resolve().parents[1] / "grinding" / "scenarios" / "kuka_kr16_2_paper.yaml"


def _make(plant=None, roles=None, **kwargs):
    plant = plant or make_arm_model()
    roles = roles or wrist_roles(plant)
    return with_arm_model(OrientationCommand(plant, control_period_s=H_S, roles=roles,
                                             **kwargs), plant, roles)


def _fix(system, context, q=None, theta=None, valid=None, normal_ref=None, feature=None):
    for name, value in (("normal_ref", normal_ref), ("feature", feature)):
        if value is not None:
            system.GetInputPort(name).FixValue(context, np.asarray(value, float))
    if q is not None:
        system.GetInputPort("measured_state").FixValue(
            context, np.concatenate([np.asarray(q, float), np.zeros(6)]))
    if theta is not None:
        system.GetInputPort("theta").FixValue(context, np.asarray(theta, float))
    if valid is not None:
        system.GetInputPort("valid").FixValue(context, [float(valid)])


def _context(system, q=np.zeros(6), theta=(0.0, 0.0), valid=1.0):
    context = system.CreateDefaultContext()
    _fix(system, context, q=q, theta=theta, valid=valid, normal_ref=np.full(3, np.nan),
         feature=np.zeros(4))
    system.ExecuteInitializationEvents(context)
    return context


def _step(system, context, n=1):
    for _ in range(n):
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))


def _out(system, context, name):
    return np.array(system.GetOutputPort(name).Eval(context))


def _tool_axis_W(q, arm=None):
    """x_T in W by forward kinematics of a separately built model."""
    plant = make_arm_model(arm)
    context = plant.CreateDefaultContext()
    set_arm_positions(plant, context, q)
    return plant.GetFrameByName("tcp").CalcPoseInWorld(context).rotation().matrix()[:, 0]


def _rotation(axis, angle):
    return RotationMatrix(AngleAxis(angle, np.asarray(axis, float))).matrix()


@pytest.mark.parametrize("seed", range(5))
def test_pointing_angles_inverts_two_rotations(seed):
    # q = Rot(w1, t1) Rot(w2, t2) p for random axes and angles (pydrake's AngleAxis); the
    # solution on the side of angles near (t1, t2) is (t1, t2), the other branch also
    # turns p onto q.
    rng = np.random.default_rng(seed)
    w1, w2, p = (v / np.linalg.norm(v) for v in rng.normal(size=(3, 3)))
    t1, t2 = rng.uniform(-2.5, 2.5, 2)
    q = _rotation(w1, t1) @ _rotation(w2, t2) @ p
    near = (t1 + 0.05, t2 - 0.05)
    assert pointing_angles(w1, w2, p, q, near) == pytest.approx((t1, t2), abs=1e-9)
    o1, o2 = pointing_angles(w1, w2, p, q, (t1, -t2 + 2 * np.arctan2(*w2[:2]) + 3.0))
    np.testing.assert_allclose(_rotation(w1, o1) @ _rotation(w2, o2) @ p, q, atol=1e-9)


def test_pointing_angles_of_the_project_wrist_in_closed_form():
    # Joints 5 (y) then 6 (z) turn x: x_T = R_y(q5) R_z(q6) x = (cos q5 cos q6, sin q6,
    # -sin q5 cos q6), so q6 = asin(u_y), q5 = atan2(-u_z, u_x).
    for q5, q6 in [(0.0, 0.0), (0.3, -0.2), (-0.7, 0.5)]:
        u = [math.cos(q5) * math.cos(q6), math.sin(q6), -math.sin(q5) * math.cos(q6)]
        assert pointing_angles((0, 1, 0), (0, 0, 1), (1, 0, 0), u, (0, 0)) == \
            pytest.approx((q5, q6), abs=1e-12)


def test_wall_normal_in_tool_from_the_radar_angles():
    np.testing.assert_allclose(wall_normal_in_tool((0.0, 0.1)),
                               [math.cos(0.1), math.sin(0.1), 0.0], atol=1e-12)
    np.testing.assert_allclose(wall_normal_in_tool((0.1, 0.0)),
                               [math.cos(0.1), 0.0, -math.sin(0.1)], atol=1e-12)


def test_initialization_holds_the_measured_wrist_and_axis():
    q = np.array([0.1, 0.2, -0.3, 0.2, -0.3, 0.4])
    system = _make()
    context = _context(system, q=q)
    np.testing.assert_allclose(_out(system, context, "q_cmd"), q[3:], atol=1e-12)
    np.testing.assert_allclose(_out(system, context, "axis_W"), _tool_axis_W(q), atol=1e-12)
    _step(system, context, 10)  # theta = 0: nothing moves
    np.testing.assert_allclose(_out(system, context, "q_cmd"), q[3:], atol=1e-12)


@pytest.mark.parametrize("theta, q_cmd", [((0.0, 0.1), [0.0, 0.0, 0.1]),
                                          ((0.1, 0.0), [0.0, 0.1, 0.0])])
def test_the_axis_turns_onto_the_wall_normal(theta, q_cmd):
    # At q = 0 (held: the test does not move the arm) T = W, so the wall normal in W is
    # wall_normal_in_tool(theta): yaw 0.1 about z is joint 6 by +0.1 (axis towards +y),
    # pitch 0.1 about y is joint 5 by +0.1 (axis tips down). gain 5 /s for 3 s leaves
    # exp(-15) ~ 3e-7 of the 0.1 rad; the 0.2 rad/s limit costs the first 0.5 s.
    system = _make()
    context = _context(system, theta=theta)
    _step(system, context, 3000)
    np.testing.assert_allclose(_out(system, context, "q_cmd"), q_cmd, atol=1e-6)
    np.testing.assert_allclose(_tool_axis_W(np.r_[0, 0, 0, q_cmd]),
                               wall_normal_in_tool(theta), atol=1e-6)


def test_joints_5_6_keep_the_axis_when_joint_4_rolls():
    # The disc axis is held in W: when joint 4 rolls from 0.3 to 0.5 rad (absorbing a
    # grinding torque), joints 5-6 are re-solved so that forward kinematics with the new
    # roll puts x_T where it was; the roll's own command stays 0.3.
    q = np.array([0.2, 0.4, -0.3, 0.3, 0.2, 0.1])
    system = _make()
    context = _context(system, q=q, valid=0.0)
    axis = _tool_axis_W(q)
    rolled = q.copy()
    rolled[3] = 0.5
    _fix(system, context, q=rolled)
    _step(system, context)
    q_cmd = _out(system, context, "q_cmd")
    assert q_cmd[0] == pytest.approx(0.3)
    np.testing.assert_allclose(_tool_axis_W(np.r_[rolled[:4], q_cmd[1:]]), axis, atol=1e-12)
    assert abs(q_cmd[1] - q[4]) > 1e-3  # it did have to move


def test_rate_limit_on_the_turn():
    # gain 100 /s would turn 0.4 rad by ~0.04 rad a period; the limit is 0.2 rad/s * 1 ms:
    # after 10 periods the axis has turned by 2e-3 rad exactly.
    system = _make(gain=100.0)
    context = _context(system, theta=(0.0, 0.4))
    _step(system, context, 10)
    turned = math.acos(np.clip(_out(system, context, "axis_W") @ [1.0, 0, 0], -1, 1))
    assert turned == pytest.approx(2e-3, rel=1e-9)


@pytest.mark.parametrize("inputs", [dict(valid=0.0), dict(theta=(math.nan, 0.1))])
def test_without_an_estimate_the_axis_holds(inputs):
    system = _make()
    context = _context(system, theta=(0.05, 0.05))
    _step(system, context, 50)
    held = _out(system, context, "axis_W")
    _fix(system, context, **inputs)
    _step(system, context, 100)
    np.testing.assert_array_equal(_out(system, context, "axis_W"), held)


def test_the_plans_normal_leads_but_near_a_feature_the_estimate_does():
    # At q = 0, T = W. The plan asks the axis yawed 0.1 rad (towards +y), the estimator
    # sees the wall pitched 0.1 rad: the plan's wins. A radar flagged (a fillet) with a
    # valid estimate: the estimator's; flagged but not valid (two radars past an edge):
    # the plan's again. 3 s at 5 /s leave 3e-7 of each turn.
    system = _make()
    context = _context(system, theta=(0.1, 0.0))
    planned = np.array([math.cos(0.1), math.sin(0.1), 0.0])
    _fix(system, context, normal_ref=2.0 * planned)  # any length: its direction
    _step(system, context, 3000)
    np.testing.assert_allclose(_out(system, context, "axis_W"), planned, atol=1e-6)
    _fix(system, context, feature=[0.0, 1.0, 0.0, 0.0])
    _step(system, context, 3000)
    np.testing.assert_allclose(_out(system, context, "axis_W"),
                               wall_normal_in_tool((0.1, 0.0)), atol=1e-6)
    _fix(system, context, feature=[0.0, -1.0, -1.0, 0.0], valid=0.0)
    _step(system, context, 3000)
    np.testing.assert_allclose(_out(system, context, "axis_W"), planned, atol=1e-6)


def test_nan_measurement_holds_everything():
    system = _make()
    context = _context(system, theta=(0.05, 0.05))
    _step(system, context, 20)
    held = _out(system, context, "q_cmd")
    _fix(system, context, q=[0, 0, math.nan, 0, 0, 0])
    _step(system, context, 20)
    np.testing.assert_array_equal(_out(system, context, "q_cmd"), held)


def test_command_clipped_to_the_joint_limits():
    # Joint 5's limit is 2.0 rad; pitching 0.15 further from 1.95 asks for 2.1.
    system = _make(max_rate=math.inf)
    context = _context(system, q=[0, 0, 0, 0, 1.95, 0], theta=(0.15, 0.0))
    _step(system, context, 3000)
    assert _out(system, context, "q_cmd")[1] == pytest.approx(2.0)


def _kuka():
    scenario = checked(load_scenario(KUKA))
    plant = make_arm_model(scenario.arm)
    return scenario.arm, plant, np.array(scenario.arm.q0)


def _axle_between():
    """The project's arm with the tool turned 90 deg about link_6's z: the disc axle along
    link_6's y, which at q6 = 0 is joint 5's axis; joints 4 and 6 point it."""
    arm = Arm(tool_mount=Pose(xyz=[0.1, 0, 0], rpy=[0, 0, math.pi / 2]))
    return arm, make_arm_model(arm), np.array([0.1, 0.4, -0.2, 0.3, 0.2, 0.1])


@pytest.mark.parametrize("layout, roles", [(_kuka, (2, (0, 1))),
                                           (_axle_between, (1, (0, 2)))])
def test_other_wrists_point_the_disc_on_the_wall(layout, roles):
    # The roles come from the kinematics at the start: KUKA's A6 (the flange normal) and
    # the turned tool's joint 5 lie along the disc axle. The radars' normal 0.08 rad from
    # the axis, held 3 s (gain 5 /s, 0.2 rad/s): the command turns the disc onto it, by
    # forward kinematics of another model with the pointing joints at q_cmd; the axle
    # joint's command stays where it started.
    arm, plant, q = layout()
    found = wrist_roles(plant, q)
    assert (found.axle, found.pointing) == roles
    system = _make(plant, found)
    context = _context(system, q=q, theta=(0.05, 0.06))
    target = _tool_axis_W(q, arm)
    R_WT = _frame_rotation(plant, q)
    normal = R_WT @ wall_normal_in_tool((0.05, 0.06))
    _step(system, context, 3000)
    q_cmd = _out(system, context, "q_cmd")
    assert q_cmd[found.axle] == pytest.approx(q[3 + found.axle], abs=1e-12)
    np.testing.assert_allclose(_out(system, context, "axis_W"), normal, atol=1e-6)
    np.testing.assert_allclose(_tool_axis_W(np.r_[q[:3], q_cmd], arm), normal, atol=1e-6)
    assert np.arccos(normal @ target) > 0.07  # it did turn


def test_roll_bend_roll_keeps_the_axis_when_the_axle_rolls():
    # A6 is the disc axle: its roll turns the disc about its own axis, so A4-A5 stay.
    arm, plant, q = _kuka()
    system = _make(plant, wrist_roles(plant, q))
    context = _context(system, q=q, valid=0.0)
    before = _out(system, context, "q_cmd")
    rolled = q.copy()
    rolled[5] += 0.4
    _fix(system, context, q=rolled)
    _step(system, context)
    np.testing.assert_allclose(_out(system, context, "q_cmd"), before, atol=1e-12)


def _frame_rotation(plant, q):
    context = plant.CreateDefaultContext()
    set_arm_positions(plant, context, q)
    return plant.GetFrameByName("tcp").CalcPoseInWorld(context).rotation().matrix()


@pytest.mark.parametrize("kwargs, name", [
    (dict(gain=0.0), "gain"), (dict(gain=math.inf), "gain"), (dict(max_rate=-1.0), "max_rate"),
    (dict(control_period_s=0.0), "control_period_s"), (dict(gain="fast"), "gain")])
def test_bad_arguments(kwargs, name):
    with pytest.raises(ValueError, match=name):
        OrientationCommand(make_arm_model(), **kwargs)


def _turned(n_d, n_wall, fraction, limit):
    """n_d moved towards n_wall by ``fraction``, the turn at most ``limit`` rad (numpy)."""
    target = n_d + fraction * (n_wall - n_d)
    target /= np.linalg.norm(target)
    angle = np.arccos(np.clip(n_d @ target, -1.0, 1.0))
    if angle <= limit:
        return target
    ortho = target - (n_d @ target) * n_d
    return np.cos(limit) * n_d + np.sin(limit) * ortho / np.linalg.norm(ortho)


@pytest.mark.parametrize("theta, max_rate, limited", [((0.02, -0.03), 0.2, False),
                                                      ((0.4, 0.3), 0.2, True),
                                                      ((0.3, -0.2), np.inf, False)])
def test_axis_turn_equals_the_numpy_formula(theta, max_rate, limited):
    # From x_T at a general pose, one period's turn towards the radars' normal: the lag's
    # fraction 1 - exp(-gain h), limited to max_rate h (the second case is limited).
    q = np.array([0.3, 0.4, -0.2, 0.5, -0.6, 0.4])
    system = _make(gain=5.0, max_rate=max_rate)
    context = _context(system, q=q, theta=theta)
    _step(system, context)
    R_WT = _tool_rotation(q)
    n_wall = R_WT @ wall_normal_in_tool(theta)
    expected = _turned(R_WT[:, 0], n_wall, -math.expm1(-5.0 * H_S), max_rate * H_S)
    np.testing.assert_allclose(_out(system, context, "axis_W"), expected, atol=1e-12)
    turn = np.arccos(np.clip(R_WT[:, 0] @ expected, -1.0, 1.0))
    assert (turn == pytest.approx(0.2 * H_S, rel=1e-6)) == limited


def _tool_rotation(q):
    plant = make_arm_model()
    context = plant.CreateDefaultContext()
    set_arm_positions(plant, context, q)
    return plant.GetFrameByName("tcp").CalcPoseInWorld(context).rotation().matrix()
