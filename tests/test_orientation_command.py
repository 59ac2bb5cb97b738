"""OrientationCommand (Sec. II-E): radar angles -> wrist command, checked by hand."""

import math

import numpy as np
import pytest

from grinding.plant.arm import make_arm_model
from grinding.systems.orientation_command import (
    DLS_MAX_DAMPING,
    OrientationCommand,
    damped_least_squares,
)

H_S = 1e-3


def _make(**kwargs):
    return OrientationCommand(make_arm_model(), control_period_s=H_S, **kwargs)


def _context(system, q=np.zeros(6), theta=(0.0, 0.0), valid=1.0, initialize=True):
    context = system.CreateDefaultContext()
    _fix(system, context, q=q, theta=theta, valid=valid)
    if initialize:
        system.ExecuteInitializationEvents(context)
    return context


def _fix(system, context, q=None, theta=None, valid=None, v=np.zeros(6)):
    if q is not None:
        system.GetInputPort("measured_state").FixValue(
            context, np.concatenate([np.asarray(q, float), v]))
    if theta is not None:
        system.GetInputPort("theta").FixValue(context, np.asarray(theta, float))
    if valid is not None:
        system.GetInputPort("valid").FixValue(context, np.array([valid], float))


def _step(system, context, n=1):
    for _ in range(n):
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))


def _q_cmd(system, context):
    return np.array(system.GetOutputPort("q_cmd").Eval(context))


def _tool_axis_W(q):
    """x_T in W by forward kinematics of a separately built model."""
    plant = make_arm_model()
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    X_WT = plant.CalcRelativeTransform(
        context, plant.world_frame(), plant.GetBodyByName("tool").body_frame())
    return X_WT.rotation().matrix()[:, 0]


def test_initialization_from_the_measured_state():
    q = np.array([0.1, 0.2, -0.3, 0.2, -0.3, 0.4])
    system = _make()
    context = _context(system, q=q, initialize=False)
    np.testing.assert_array_equal(_q_cmd(system, context), np.zeros(3))  # default
    system.ExecuteInitializationEvents(context)
    np.testing.assert_array_equal(_q_cmd(system, context), [0.2, -0.3, 0.4])
    # with theta = 0 the target is where the wrist is: the command stays put
    _step(system, context, 10)
    np.testing.assert_allclose(_q_cmd(system, context), [0.2, -0.3, 0.4], atol=1e-15)


def test_initialization_waits_for_a_finite_measurement():
    system = _make()
    context = _context(system, q=np.full(6, math.nan), theta=(0.1, 0.1))
    np.testing.assert_array_equal(_q_cmd(system, context), np.zeros(3))
    _step(system, context, 3)
    np.testing.assert_array_equal(_q_cmd(system, context), np.zeros(3))
    _fix(system, context, q=[0, 0, 0, 0.3, 0.2, 0.1])
    _step(system, context)  # initializes (does not move yet)
    np.testing.assert_array_equal(_q_cmd(system, context), [0.3, 0.2, 0.1])


def test_yaw_angle_turns_joint_6_and_the_axis_towards_plus_y():
    # At q = 0, z_T = z_6 = z_W, so a rotation of +0.1 rad about z_T is joint 6 by +0.1
    # (dq = (0, 0, 0.1)); it takes x_T = +x_W to (cos 0.1, sin 0.1, 0), towards +y.
    system = _make()  # gain 5 /s, 3 s -> residual 0.1 exp(-15) ~ 3e-8 rad
    context = _context(system, theta=(0.0, 0.1))
    _step(system, context, 3000)
    q_cmd = _q_cmd(system, context)
    np.testing.assert_allclose(q_cmd, [0.0, 0.0, 0.1], atol=1e-6)
    np.testing.assert_allclose(
        _tool_axis_W(np.concatenate([np.zeros(3), q_cmd])),
        [math.cos(0.1), math.sin(0.1), 0.0], atol=1e-6)


def test_pitch_angle_turns_joint_5_with_the_right_sign():
    # At q = 0, y_5 = y_T: a rotation of +0.1 rad about y_T takes x_T to
    # (cos 0.1, 0, -sin 0.1) (tool tips down), which is joint 5 by +0.1.
    system = _make()
    context = _context(system, theta=(0.1, 0.0))
    _step(system, context, 3000)
    q_cmd = _q_cmd(system, context)
    np.testing.assert_allclose(q_cmd, [0.0, 0.1, 0.0], atol=1e-6)
    np.testing.assert_allclose(
        _tool_axis_W(np.concatenate([np.zeros(3), q_cmd])),
        [math.cos(0.1), 0.0, -math.sin(0.1)], atol=1e-6)


def test_pitch_with_yawed_wrist_by_hand():
    # With q6 = 0.5 joint 5's axis in T is y_5 = R_z(-q6) y = (sin q6, cos q6, 0): its y_T
    # component is cos q6, so a pitch of theta_y about y_T needs dq5 = theta_y / cos q6,
    # and dq6 = 0 (joint 6 is z_T). The x_T component only spins the disc about its axis.
    q = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.5])
    system = _make()
    context = _context(system, q=q, theta=(0.1, 0.0))
    _step(system, context, 3000)
    np.testing.assert_allclose(
        _q_cmd(system, context), [0.0, 0.1 / math.cos(0.5), 0.5], atol=1e-6)


def test_mapping_uses_the_tool_frame_at_a_general_configuration():
    # The arm joints and the roll joint 4 move the whole wrist, but the pitch/yaw Jacobian
    # expressed in T depends on q6 only: at q6 = 0, dq5 = theta_y and dq6 = theta_z. The
    # roll command stays at its initial value.
    q = np.array([0.4, 0.3, -0.5, 0.7, -0.2, 0.0])
    system = _make()
    context = _context(system, q=q, theta=(-0.05, 0.08))
    _step(system, context, 3000)
    np.testing.assert_allclose(_q_cmd(system, context), [0.7, -0.25, 0.08], atol=1e-6)


def test_roll_joint_keeps_its_initial_command():
    system = _make()
    context = _context(system, q=[0, 0, 0, 0.2, 0, 0], theta=(0.05, 0.05))
    _fix(system, context, q=[0, 0, 0, 0.5, 0, 0])  # joint 4 drifts
    _step(system, context, 500)
    assert _q_cmd(system, context)[0] == 0.2


def test_rate_limit():
    # gain 100 /s: the lag would step (1 - exp(-0.1)) * 0.4 = 0.038 rad in the first
    # period, far above max_rate * h = 0.5 * 1e-3 = 5e-4 rad: the first 10 steps are
    # rate limited, so q6 = 10 * 5e-4 = 5e-3 rad; the other joints do not move.
    system = _make(gain=100.0, max_rate=0.5)
    context = _context(system, theta=(0.0, 0.4))
    _step(system, context, 10)
    np.testing.assert_allclose(_q_cmd(system, context), [0.0, 0.0, 5e-3], atol=1e-15)


def test_first_order_lag_without_rate_limit():
    # Unlimited rate: after n steps q6 = 0.1 (1 - exp(-gain n h)) exactly (exact lag).
    system = _make(gain=5.0, max_rate=math.inf)
    context = _context(system, theta=(0.0, 0.1))
    _step(system, context, 200)
    np.testing.assert_allclose(
        _q_cmd(system, context), [0.0, 0.0, 0.1 * (1 - math.exp(-5.0 * 0.2))], rtol=1e-12)


def test_target_respects_joint_limits():
    # joint 6 limit is +2.0 rad: from q6 = 1.95, theta_z = 0.2 asks for 2.15
    system = _make()
    context = _context(system, q=[0, 0, 0, 0, 0, 1.95], theta=(0.0, 0.2))
    _step(system, context, 3000)
    np.testing.assert_allclose(_q_cmd(system, context), [0.0, 0.0, 2.0], atol=1e-6)


@pytest.mark.parametrize(
    "inputs",
    [dict(valid=0.0), dict(theta=(math.nan, 0.1)), dict(q=[0, 0, math.nan, 0, 0, 0])],
)
def test_invalid_estimate_holds_the_command(inputs):
    system = _make()
    context = _context(system, q=[0, 0, 0, 0.1, 0.2, 0.3], theta=(0.1, 0.1))
    _step(system, context, 50)
    held = _q_cmd(system, context)
    assert not np.allclose(held, [0.1, 0.2, 0.3])  # it was moving
    _fix(system, context, **inputs)
    _step(system, context, 100)
    np.testing.assert_array_equal(_q_cmd(system, context), held)


def test_damped_least_squares_is_exact_away_from_and_bounded_at_the_singularity():
    np.testing.assert_allclose(
        damped_least_squares(np.array([[0.5, 0.0], [0.0, 1.0]]), np.array([0.1, 0.2])),
        [0.2, 0.2], rtol=1e-12)
    # At q6 = pi/2 joint 5's axis is x_T: J = [[0, 0], [0, 1]]. With lambda = 0.1 the
    # damped solution is dq5 = 0 and dq6 = theta_z / (1 + lambda^2).
    J = np.array([[0.0, 0.0], [0.0, 1.0]])
    np.testing.assert_allclose(
        damped_least_squares(J, np.array([0.1, 0.2])), [0.0, 0.2 / (1 + DLS_MAX_DAMPING**2)],
        atol=1e-12)


def test_singular_wrist_gives_a_bounded_command():
    system = _make(gain=5.0, max_rate=math.inf)
    context = _context(system, q=[0, 0, 0, 0, 0, math.pi / 2], theta=(0.1, 0.0))
    _step(system, context, 100)
    q_cmd = _q_cmd(system, context)
    assert np.all(np.isfinite(q_cmd))
    np.testing.assert_allclose(q_cmd, [0.0, 0.0, math.pi / 2], atol=1e-6)


def test_ports_and_no_feedthrough():
    system = _make()
    for name, size in (("theta", 2), ("valid", 1), ("measured_state", 12)):
        assert system.GetInputPort(name).size() == size
    port = system.GetOutputPort("q_cmd")
    assert port.size() == 3
    for i in range(system.num_input_ports()):
        assert not system.HasDirectFeedthrough(input_port=i, output_port=port.get_index())
    assert system.GetUniquePeriodicDiscreteUpdateAttribute().period_sec() == H_S


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(gain=0.0), "gain"),
        (dict(gain=math.inf), "gain"),
        (dict(gain="fast"), "gain"),
        (dict(max_rate=-0.1), "max_rate"),
        (dict(max_rate=math.nan), "max_rate"),
        (dict(control_period_s=0.0), "control_period_s"),
    ],
)
def test_bad_arguments_raise(kwargs, name):
    args = dict(control_period_s=H_S)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        OrientationCommand(make_arm_model(), **args)


def test_bad_plant_raises():
    with pytest.raises(ValueError, match="plant"):
        OrientationCommand(None)
