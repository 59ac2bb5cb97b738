"""JointLimitGuard: effort, position and velocity guards against hand numbers, and a
free arm driven at a wrist joint that the guard keeps inside its limits."""

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from rigs import with_arm_model

from grinding.model.robot import add_arm, make_arm_model
from grinding.scenario import Scenario
from grinding.systems.safety.joint_limit_guard import JointLimitGuard

Q0 = np.array(Scenario().arm.q0)
D, H, T_V = 0.1, 1e-3, 0.01  # the guard's defaults: rad, s, s


@pytest.fixture(scope="module")
def model():
    return make_arm_model()


@pytest.fixture(scope="module")
def guard(model):
    """The guard fed by the ArmModel, with the encoders' measured_state as input."""
    return with_arm_model(JointLimitGuard(model), model)


def effective_inertia(model, q):
    """m_i = 1 / (H(q)^-1)_ii, kg m^2 (the model's joints are in joint order)."""
    context = model.CreateDefaultContext()
    model.SetPositions(context, q)
    return 1.0 / np.diag(np.linalg.inv(model.CalcMassMatrix(context)))


def run(guard, tau, q=Q0, v=np.zeros(6)):
    context = guard.CreateDefaultContext()
    guard.GetInputPort("tau").FixValue(context, np.asarray(tau, float))
    guard.GetInputPort("measured_state").FixValue(context, np.r_[q, v])
    return (guard.GetOutputPort("tau").Eval(context).copy(),
            guard.GetOutputPort("active").Eval(context).tolist())


def test_far_from_every_limit_it_is_the_identity(guard):
    tau = [20.0, -200.0, 100.0, 5.0, -15.0, 1.5]
    out, active = run(guard, tau, v=[0.1, -0.1, 0.2, 1.0, 0.2, -0.2])
    np.testing.assert_array_equal(out, tau)
    assert active == [0.0, 0.0, 0.0]


def test_effort_clip_and_non_finite_torque(guard):
    out, active = run(guard, [700.0, -1000.0, 0.0, 0.0, np.nan, 0.0])
    np.testing.assert_array_equal(out, [600.0, -900.0, 0.0, 0.0, 0.0, 0.0])
    assert active == [1.0, 0.0, 0.0]


def test_without_an_encoder_reading_only_the_torques_are_checked(guard):
    q = Q0.copy()
    q[1] = np.nan
    out, active = run(guard, [700.0, 10.0, np.inf, 0.0, 0.0, -5.0], q)
    np.testing.assert_array_equal(out, [600.0, 10.0, 0.0, 0.0, 0.0, -5.0])
    assert active == [1.0, 0.0, 0.0]


def test_inside_the_upper_margin_the_push_fades_and_a_spring_pushes_back(model, guard):
    # joint 1 at 2.88 rad: 0.01 rad into the 0.1 rad margin below 2.97, moving at
    # 0.1 rad/s towards the limit. m_1 does not depend on q_1 (a rotation about z).
    q = Q0.copy()
    q[0] = 2.88
    m1 = effective_inertia(model, q)[0]
    k = 600.0 / D  # N m/rad: the effort limit at the limit
    spring, damper = k * 0.01, 2 * np.sqrt(k * m1) * 0.1
    out, active = run(guard, [100.0, 0, 0, 0, 0, 0], q, [0.1, 0, 0, 0, 0, 0])
    assert out[0] == pytest.approx(100.0 * 0.9 - spring - damper)
    assert active == [0.0, 1.0, 0.0]
    # a torque away from the limit is kept, and moving away is not damped
    out, _ = run(guard, [-100.0, 0, 0, 0, 0, 0], q, [-0.1, 0, 0, 0, 0, 0])
    assert out[0] == pytest.approx(-100.0 - spring)
    # moving in at 1.5 rad/s, the damper alone passes the effort limit
    out, active = run(guard, [100.0, 0, 0, 0, 0, 0], q, [1.5, 0, 0, 0, 0, 0])
    assert 2 * np.sqrt(k * m1) * 1.5 > 600.0
    assert out[0] == -600.0 and active == [1.0, 1.0, 0.0]


def test_at_the_lower_limit_no_torque_drives_further(model, guard):
    # joint 5 half way into the margin above its lower limit -2.0 (p = 0.05 rad), pushed
    # down with -50 N m: half the push is left, the spring gives 120 / 0.1 x 0.05 = 60 N m
    q = Q0.copy()
    q[4] = -1.95
    out, active = run(guard, [0, 0, 0, 0, -50.0, 0], q)
    assert out[4] == pytest.approx(-25.0 + 60.0)
    assert active == [0.0, 1.0, 0.0]
    # at the limit itself no torque drives further: -50 N m becomes +120 N m
    q[4] = -2.0 - 1e-9
    assert run(guard, [0, 0, 0, 0, -50.0, 0], q)[0][4] == 120.0


def test_above_the_velocity_fraction_damping_opposes_the_motion(model, guard):
    # joint 4 at 3.6 rad/s: 0.4 rad/s above 0.8 x 4 rad/s
    m4 = effective_inertia(model, Q0)[3]
    v = np.array([0, 0, 0, 3.6, 0, 0])
    out, active = run(guard, np.zeros(6), v=v)
    assert out[3] == pytest.approx(-m4 / T_V * 0.4)
    assert active == [0.0, 0.0, 1.0]
    # pushed along the motion: capped at m_4 (4 - 3.6) / h, what reaches 4 rad/s in 1 ms
    out, _ = run(guard, [0, 0, 0, 50.0, 0, 0], v=v)
    assert out[3] == pytest.approx(m4 * 0.4 / H)
    assert out[3] < 50.0 - m4 / T_V * 0.4


def test_one_period_at_full_effort_may_not_overshoot_the_velocity_limit(model, guard):
    # at rest, 120 N m on joint 4 would add 120 h / m_4 ~ 6 rad/s in one period
    m4 = effective_inertia(model, Q0)[3]
    assert 120.0 * H / m4 > 4.0
    out, active = run(guard, [0, 0, 0, 120.0, 0, 0])
    assert out[3] == pytest.approx(m4 * 4.0 / H)
    assert active == [0.0, 0.0, 1.0]


def test_narrowed_position_limits(model):
    limits = [[-0.05, 0.05], [-1.57, 2.36], [-2.62, 2.62], [-3.14, 3.14], [-2, 2], [-2, 2]]
    guard = with_arm_model(JointLimitGuard(model, position_margin=0.02,
                                           position_limits=limits), model)
    np.testing.assert_array_equal(guard.GetSubsystemByName("block").position_limits, limits)
    q = Q0.copy()
    q[0] = 0.05  # at the narrowed upper limit: the push is gone, the spring pushes back
    out, _ = run(guard, [300.0, 0, 0, 0, 0, 0], q)
    assert out[0] == pytest.approx(-600.0)  # k = 600 / 0.02 N m/rad, times 0.02 rad


@pytest.mark.parametrize("kwargs, name", [
    (dict(position_margin=0.0), "position_margin"),
    (dict(position_margin=2.0), "position_margin"),
    (dict(velocity_fraction=1.0), "velocity_fraction"),
    (dict(velocity_time_constant_s=0.0), "velocity_time_constant_s"),
    (dict(position_limits=[[-3.0, 3.0]] * 6), "position_limits"),
    (dict(position_limits=[[0.1, 0.0]] * 6), "position_limits"),
])
def test_bad_arguments_name_the_argument(model, kwargs, name):
    with pytest.raises(ValueError, match=name):
        JointLimitGuard(model, **kwargs)


def test_free_arm_driven_at_joint_4_stays_inside_its_limits(model):
    """No gravity, joint 4 driven with +100 N m for 3 s: alone it would spin past
    4 rad/s in a few ms and hit 3.14 rad; the guard holds the speed and stops it in
    its margin."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(MultibodyPlant(H))
    add_arm(plant)
    plant.mutable_gravity_field().set_gravity_vector([0, 0, 0])
    plant.Finalize()
    guard = builder.AddSystem(with_arm_model(JointLimitGuard(model), model))
    push = builder.AddSystem(ConstantVectorSource([0, 0, 0, 100.0, 0, 0]))
    builder.Connect(push.get_output_port(), guard.GetInputPort("tau"))
    builder.Connect(plant.get_state_output_port(), guard.GetInputPort("measured_state"))
    builder.Connect(guard.GetOutputPort("tau"), plant.get_actuation_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetPositions(context, Q0)
    q4, v4 = [], []
    for k in range(1, 301):
        simulator.AdvanceTo(0.01 * k)
        q4.append(plant.GetPositions(context)[3])
        v4.append(plant.GetVelocities(context)[3])
    assert max(np.abs(v4)) <= 4.0 * 1.01
    # it got into the margin and stopped in its first half, where the fading push (100 N m
    # at the edge, 0 at the limit) meets the spring (0 at the edge, 120 N m at the limit)
    assert 3.14 - 0.1 < max(q4) < 3.14 - 0.1 + 0.05
    assert abs(v4[-1]) < 0.01


def guard_formula(model, tau, q, v):
    """Steps 1-4 of the guard with numpy, the model's limits and the default settings."""
    from grinding.model.robot import joint_limits

    limits = joint_limits(model)
    lower, upper, v_max, effort = (limits[k] for k in ("lower", "upper", "velocity", "effort"))
    m = effective_inertia(model, q)
    finite = np.isfinite(tau)
    tau = np.where(finite, tau, 0.0)
    p_up, p_low = q - (upper - D), (lower + D) - q
    s = np.where(p_up > p_low, 1.0, -1.0)
    p = np.maximum(np.maximum(p_up, p_low), 0.0)
    k = effort / D
    tau = tau - s * np.maximum(s * tau, 0.0) * np.minimum(p / D, 1.0)
    tau = tau - s * (k * p + 2 * np.sqrt(k * m) * np.where(p > 0, np.maximum(s * v, 0.0), 0.0))
    excess = np.abs(v) - 0.8 * v_max
    tau = tau - np.sign(v) * m / T_V * np.maximum(excess, 0.0)
    low, high = m * (-v_max - v) / H, m * (v_max - v) / H
    capped = (tau < low) | (tau > high)
    tau = np.clip(tau, low, high)
    flags = [float((~finite | (np.abs(tau) > effort)).any()), float((p > 0).any()),
             float(((excess > 0) | capped).any())]
    return np.clip(tau, -effort, effort), flags


@pytest.mark.parametrize("seed", range(6))
def test_equals_the_numpy_formula_at_random_states_near_the_limits(model, guard, seed):
    from grinding.model.robot import joint_limits

    rng = np.random.default_rng(seed)
    limits = joint_limits(model)
    # Each joint within 2 margins of a limit or anywhere, fast or slow, pushed hard or not.
    q = np.where(rng.random(6) < 0.5, limits["upper"] - rng.uniform(-0.02, 2 * D, 6),
                 rng.uniform(limits["lower"] + 2 * D, limits["upper"] - 2 * D))
    v = rng.uniform(-1.2, 1.2, 6) * limits["velocity"]
    tau = rng.normal(size=6) * limits["effort"] * 0.8
    tau[rng.integers(6)] = np.nan if seed % 3 == 0 else tau[0]
    out, active = run(guard, tau, q, v)
    expected, flags = guard_formula(model, tau, q, v)
    np.testing.assert_allclose(out, expected, rtol=1e-9, atol=1e-9)
    assert active == flags
