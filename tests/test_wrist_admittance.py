"""WristAdmittance (eqs. 15-20) checked against hand-worked numbers and independent models."""

import math

import numpy as np
import pytest

from rigs import with_arm_model

from grinding.model.robot import make_arm_model
from grinding.model.gains import admittance_gains, feedthrough_gain
from grinding.systems.paper.wrist_admittance import WristAdmittance

G = 9.81  # Drake's default gravity, m/s^2
H_S = 1e-3  # control period used below, s

# Hand statics at q = 0 (urdf/grinding_arm.urdf): the bodies beyond joint 5
# are link_5 (COM at the wrist centre), link_6 (1 kg, COM 0.05 m along x) and the tool (5 kg, COM at
# 0.1 + 0.11676 m along x). Gravity -z at a lever arm d along x gives a moment
# (d, 0, 0) x (0, 0, -m g) = (0, +m g d, 0) about the wrist centre: it pushes joint 5
# (axis +y) positive, so the motor must supply -g (1 * 0.05 + 5 * 0.21676).
FIRST_MOMENT_5 = 1.0 * 0.05 + 5.0 * 0.21676  # kg m
TAU_GRAVITY_5_AT_0 = -G * FIRST_MOMENT_5  # N m
# Wrist inertia about joint 5's axis (y through the wrist centre) at q = 0, parallel axes:
# link_5 Iyy + link_6 (Iyy + m d^2) + tool (Iyy + m d^2).
I_55_AT_0 = 0.001875 + (0.00133958 + 1.0 * 0.05**2) + (0.0270006 + 5.0 * 0.21676**2)


def _make(**kwargs):
    args = dict(M_i=0.1, D_i=2.0, K_i=20.0, K_p=400.0, K_d=40.0, control_period_s=H_S)
    args.update(kwargs)
    return with_arm_model(WristAdmittance(make_arm_model(), **args))


def _context(system, q=np.zeros(6), v=np.zeros(6), wrench=np.zeros(6), q_cmd=None):
    context = system.CreateDefaultContext()
    _fix(system, context, q=q, v=v, wrench=wrench,
         q_cmd=np.asarray(q, float)[3:] if q_cmd is None else q_cmd)
    return context


def _fix(system, context, q, v, wrench, q_cmd):
    system.GetInputPort("measured_state").FixValue(
        context, np.concatenate([np.asarray(q, float), np.asarray(v, float)]))
    system.GetInputPort("wrench").FixValue(context, np.asarray(wrench, float))
    system.GetInputPort("q_cmd").FixValue(context, np.asarray(q_cmd, float))


def _step(system, context, n=1):
    """Runs n periodic updates in place."""
    for _ in range(n):
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))


def _out(system, context, name):
    return np.array(system.GetOutputPort(name).Eval(context))


def test_admittance_gains_by_hand():
    # omega = 10 rad/s, zeta = 0.5, M = 0.2 kg m^2:
    # K = 0.2 * 10^2 = 20 N m/rad; D = 2 * 0.5 * sqrt(0.2 * 20) = 2 N m s/rad.
    assert admittance_gains(10.0, 0.5, 0.2) == pytest.approx((0.2, 2.0, 20.0))
    # per joint: omega = (1, 2, 4), zeta = 1, M = 0.5 -> K = (0.5, 2, 8), D = (1, 2, 4)
    M, D, K = admittance_gains([1.0, 2.0, 4.0], 1.0, 0.5)
    np.testing.assert_allclose(M, [0.5, 0.5, 0.5])
    np.testing.assert_allclose(K, [0.5, 2.0, 8.0])
    np.testing.assert_allclose(D, [1.0, 2.0, 4.0])
    # and back through eq. (18): omega = sqrt(K / M), zeta = D / (2 sqrt(M K))
    np.testing.assert_allclose(np.sqrt(K / M), [1.0, 2.0, 4.0])
    np.testing.assert_allclose(D / (2 * np.sqrt(M * K)), [1.0, 1.0, 1.0])


@pytest.mark.parametrize(
    "args, name",
    [((0.0, 0.5, 1.0), "omega_i"), ((10.0, -0.1, 1.0), "zeta_i"), ((10.0, 0.5, 0.0), "M_i"),
     ((math.nan, 0.5, 1.0), "omega_i"), ((10.0, 0.5, "heavy"), "M_i")],
)
def test_admittance_gains_bad_arguments(args, name):
    with pytest.raises(ValueError, match=name):
        admittance_gains(*args)


def test_tau_reac_force_below_sensor_at_q0_by_hand():
    # At q = 0 the tool frame is aligned with W and the sensor origin So is 0.1 m in front
    # of the wrist centre along x. A 10 N force along -z_T at So: moment about the wrist
    # centre r x F = (0.1, 0, 0) x (0, 0, -10) = (0, +1, 0) N m, so joint 5 (pitch, +y)
    # sees +1 N m; joint 4 (x axis through So) and joint 6 (z through the centre) see 0.
    system = _make()
    context = _context(system, wrench=[0, 0, 0, 0, 0, -10.0])
    _step(system, context)
    np.testing.assert_allclose(_out(system, context, "tau_reac"), [0.0, 1.0, 0.0], atol=1e-12)
    # Adding a pure torque (2, 0, 0.5) N m on the tool (in T = W here) adds directly to
    # the joints about x and z: (2, 1, 0.5).
    context = _context(system, wrench=[2.0, 0, 0.5, 0, 0, -10.0])
    _step(system, context)
    np.testing.assert_allclose(_out(system, context, "tau_reac"), [2.0, 1.0, 0.5], atol=1e-12)


def test_tau_reac_at_rolled_wrist_by_hand():
    # q4 = +pi/2 rolls the tool about x: y_T -> +z_W, z_T -> -y_W. A force -10 N along
    # y_T at So is then -10 N along z_W, i.e. the same world force as above; joint 5's
    # axis is now y_T = +z_W, about which that force has no moment, whereas joint 6's
    # axis z_T = -y_W sees the moment (0, +1, 0) . (0, -1, 0) = -1 N m.
    system = _make()
    q = [0, 0, 0, math.pi / 2, 0, 0]
    context = _context(system, q=q, wrench=[0, 0, 0, 0, -10.0, 0])
    _step(system, context)
    np.testing.assert_allclose(_out(system, context, "tau_reac"), [0.0, 0.0, -1.0], atol=1e-12)


def _virtual_work_torques(q, wrench, eps=1e-6):
    """tau_j = t_W . omega_j + f_W . v_j from finite differences of the sensor pose.

    Independent of the Jacobian: a separately built plant, forward kinematics only.
    """
    plant = make_arm_model()
    context = plant.CreateDefaultContext()
    frame = plant.GetBodyByName("tool").body_frame()

    def pose(qq):
        plant.SetPositions(context, qq)
        X = plant.CalcRelativeTransform(context, plant.world_frame(), frame)
        return X.rotation().matrix(), X.translation()

    R_WS, _ = pose(q)
    t_W, f_W = R_WS @ wrench[:3], R_WS @ wrench[3:]
    tau = []
    for j in (3, 4, 5):
        dq = np.zeros(6)
        dq[j] = eps
        R_p, p_p = pose(q + dq)
        R_m, p_m = pose(q - dq)
        dR = R_p @ R_m.T  # ~ I + [omega]x 2 eps
        omega = np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]])
        omega /= 2.0 * (2.0 * eps)
        v = (p_p - p_m) / (2.0 * eps)
        tau.append(t_W @ omega + f_W @ v)
    return np.array(tau)


def test_tau_reac_matches_virtual_work_at_a_general_configuration():
    rng = np.random.default_rng(7)
    q = np.array([0.3, -0.4, 0.6, 0.8, -0.5, 0.9])
    wrench = rng.uniform(-20.0, 20.0, size=6)
    system = _make(K_reac=3.0)  # K_reac scales tau_ext, not the reported tau_reac
    context = _context(system, q=q, wrench=wrench)
    _step(system, context)
    np.testing.assert_allclose(
        _out(system, context, "tau_reac"), _virtual_work_torques(q, wrench), atol=1e-6)


def test_step_response_matches_omega_and_zeta():
    omega = np.array([10.0, 15.0, 20.0])
    zeta = np.array([0.3, 0.5, 0.7])
    M, D, K = admittance_gains(omega, zeta, [0.05, 0.1, 0.02])
    # axle_torque_time_constant_s = inf: joint 4 yields to all of the axle torque (no
    # held mean), so each joint is the bare admittance of eqs. (16)-(17).
    system = _make(M_i=M, D_i=D, K_i=K, K_reac=1.5, axle_torque_time_constant_s=math.inf)
    # q = 0, a pure moment (2, 1, 0.5) N m: about the disc centre too (no force), and at
    # q = 0 the joint axes are x, y, z: tau_ext = 1.5 * (2, 1, 0.5) = (3, 1.5, 0.75) N m.
    tau_ext = np.array([3.0, 1.5, 0.75])
    context = _context(system, wrench=[2.0, 1.0, 0.5, 0, 0, 0])
    n = 4000  # 4 s: the slowest envelope exp(-zeta omega t) = exp(-12) ~ 6e-6 at the end
    q_ref = np.empty((n, 3))
    for k in range(n):
        _step(system, context)
        q_ref[k] = _out(system, context, "q_ref")
    # The update advances the admittance first: after update k (k = 1..n) q_ref is the
    # reference at t = k h.
    t = H_S * np.arange(1, n + 1)

    final = tau_ext / K
    np.testing.assert_allclose(q_ref[-1], final, rtol=1e-4)

    # Overshoot exp(-pi zeta / sqrt(1 - zeta^2)) and first-peak time pi / omega_d. The
    # samples are exact (zero-order hold of a constant input), so the only error is the
    # sampling of the peak: the sampled maximum lies within h/2 of t_peak, where the
    # response is flat to second order: the sampled peak is low by at most
    # omega^2 (h/2)^2 / 2 * (1 + overshoot) ~ 1e-4 of the final value (omega = 20 rad/s,
    # h = 1 ms), and its time is within h/2 of t_peak (tolerance h, for the discrete argmax).
    omega_d = omega * np.sqrt(1.0 - zeta**2)
    overshoot = np.exp(-math.pi * zeta / np.sqrt(1.0 - zeta**2))
    t_peak = math.pi / omega_d
    np.testing.assert_allclose(q_ref.max(axis=0) / final - 1.0, overshoot, atol=2e-4)
    np.testing.assert_allclose(t[np.argmax(q_ref, axis=0)], t_peak, atol=H_S)

    # And every sample equals the continuous step response of M s^2 + D s + K (eq. 17,
    # corrected), which is what an exact zero-order-hold discretization guarantees.
    s = final * (1.0 - np.exp(-zeta * omega * t[:, None])
                 * (np.cos(omega_d * t[:, None])
                    + zeta / np.sqrt(1 - zeta**2) * np.sin(omega_d * t[:, None])))
    np.testing.assert_allclose(q_ref, s, atol=1e-9)


def test_eq19_uses_the_admittance_reference_with_consistent_signs():
    # q = 0, v = 0, q_cmd = 0, a contact moment of 1 N m about y_T (90 N pressing 11 mm
    # off centre): about the disc centre too, joint 5 is y: tau_ext = (0, 1, 0) N m.
    # After the first update the admittance (advanced first) is at t = h of its step
    # response, known in closed form (zeta < 1):
    #   s(t)  = (u/K) (1 - exp(-zeta w t) (cos w_d t + zeta / sqrt(1 - zeta^2) sin w_d t))
    #   s'(t) = (u/K) w / sqrt(1 - zeta^2) exp(-zeta w t) sin w_d t
    #   s''   = (u - D s' - K s) / M.
    # Eq. (19) with our signs: qddot = s'' + K_p (0 + s - 0) + K_d (s' - 0), and eq. (20):
    # tau_5 = I_55 qddot + gravity; joints 4 and 6 see nothing (H diagonal at q = 0).
    w, zeta, u = 20.0, 0.5, 1.0
    M, D, K = admittance_gains(w, zeta, 0.1)
    K_p, K_d = 400.0, 40.0
    system = _make(M_i=M, D_i=D, K_i=K, K_p=K_p, K_d=K_d)
    context = _context(system, wrench=[0, 1.0, 0, 0, 0, 0])
    _step(system, context)
    wd, t = w * math.sqrt(1 - zeta**2), H_S
    s = u / K * (1 - math.exp(-zeta * w * t)
                 * (math.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * math.sin(wd * t)))
    ds = u / K * w / math.sqrt(1 - zeta**2) * math.exp(-zeta * w * t) * math.sin(wd * t)
    dds = (u - D * ds - K * s) / M
    np.testing.assert_allclose(_out(system, context, "q_ref"), [0.0, s, 0.0], atol=1e-12)
    np.testing.assert_allclose(
        _out(system, context, "tau"),
        [0.0, I_55_AT_0 * (dds + K_p * s + K_d * ds) + TAU_GRAVITY_5_AT_0, 0.0], atol=1e-9)


def test_wrist_yields_to_the_external_torque_in_steady_state():
    # Same push, settled (3 s >> 1 / (zeta w) = 0.1 s): q_ref = tau_ext / K and the torque
    # drives joint 5 towards q_cmd + q_ref = +1/K, the direction the environment pushes:
    # tau_5 - gravity = I_55 K_p / K > 0.
    M, D, K = admittance_gains(20.0, 0.5, 0.1)
    system = _make(M_i=M, D_i=D, K_i=K, K_p=400.0)
    context = _context(system, wrench=[0, 1.0, 0, 0, 0, 0])
    _step(system, context, 3000)
    np.testing.assert_allclose(_out(system, context, "q_ref"), [0.0, 1.0 / K, 0.0], rtol=1e-9)
    np.testing.assert_allclose(
        _out(system, context, "tau"),
        [0.0, I_55_AT_0 * 400.0 / K + TAU_GRAVITY_5_AT_0, 0.0], atol=1e-9)


def test_admittance_is_stable_for_stiff_gains_at_a_slow_rate():
    # omega h = 2000 * 0.01 = 20: explicit Euler would diverge; the ZOH step is exact.
    M, D, K = admittance_gains(2000.0, 0.7, 0.01)
    system = _make(M_i=M, D_i=D, K_i=K, control_period_s=1e-2)
    context = _context(system, wrench=[0, 1.0, 0, 0, 0, 0])
    _step(system, context, 200)
    np.testing.assert_allclose(_out(system, context, "q_ref"), [0.0, 1.0 / K, 0.0], rtol=1e-9)


def test_gravity_compensation_at_rest_by_hand():
    # Zero wrench, q = q_cmd, v = 0: q_ref stays 0, eq. (19) gives 0, and tau is the
    # wrist's gravity torque (hand statics above), joints 4 and 6 zero by symmetry.
    system = _make()
    context = _context(system)
    _step(system, context)
    np.testing.assert_allclose(_out(system, context, "tau"), [0.0, TAU_GRAVITY_5_AT_0, 0.0],
                               atol=1e-9)
    np.testing.assert_allclose(_out(system, context, "q_ref"), np.zeros(3), atol=0)
    # Pitched by q5 = 0.5 rad the lever arms shrink by cos(0.5); the yaw axis
    # (sin 0.5, 0, cos 0.5) is orthogonal to the moment (0, m g d cos 0.5, 0).
    context = _context(system, q=[0, 0, 0, 0, 0.5, 0])
    _step(system, context)
    np.testing.assert_allclose(
        _out(system, context, "tau"), [0.0, TAU_GRAVITY_5_AT_0 * math.cos(0.5), 0.0],
        atol=1e-9)


def test_gravity_compensation_at_a_general_configuration():
    q = np.array([0.3, -0.4, 0.6, 0.8, -0.5, 0.9])
    system = _make()
    context = _context(system, q=q)
    _step(system, context)
    plant = make_arm_model()  # a separately built model
    plant_context = plant.CreateDefaultContext()
    plant.SetPositions(plant_context, q)
    expected = -plant.CalcGravityGeneralizedForces(plant_context)[3:]
    np.testing.assert_allclose(_out(system, context, "tau"), expected, atol=1e-9)


def test_position_error_at_q0_by_hand():
    # q_cmd - q_w = (0, 0.01, 0) at q = 0, v = 0, zero wrench: eq. (19) gives
    # qddot_wrist_ref = K_p (0, 0.01, 0) = (0, 4, 0) rad/s^2. At q = 0 all wrist COMs lie
    # on the x axis and the bodies' principal axes are aligned with W, so H[3:6, 3:6] is
    # diagonal and tau_5 = I_55 * 4 + gravity, tau_4 = tau_6 = 0.
    system = _make(K_p=400.0)
    context = _context(system, q_cmd=[0.0, 0.01, 0.0])
    _step(system, context)
    np.testing.assert_allclose(
        _out(system, context, "tau"), [0.0, I_55_AT_0 * 4.0 + TAU_GRAVITY_5_AT_0, 0.0],
        atol=1e-9)


def test_pd_and_bias_at_a_general_state():
    q = np.array([0.3, -0.4, 0.6, 0.8, -0.5, 0.9])
    v = np.array([0.2, -0.1, 0.3, 0.5, -0.4, 0.6])
    q_cmd = q[3:] + np.array([0.02, -0.01, 0.03])
    K_p, K_d = np.array([400.0, 300.0, 200.0]), np.array([40.0, 30.0, 20.0])
    system = _make(K_p=K_p, K_d=K_d)
    context = _context(system, q=q, v=v, q_cmd=q_cmd)
    _step(system, context)
    plant = make_arm_model()
    plant_context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(plant_context, np.concatenate([q, v]))
    H = plant.CalcMassMatrix(plant_context)[3:, 3:]
    bias = plant.CalcBiasTerm(plant_context) - plant.CalcGravityGeneralizedForces(plant_context)
    expected = H @ (K_p * (q_cmd - q[3:]) - K_d * v[3:]) + bias[3:]
    np.testing.assert_allclose(_out(system, context, "tau"), expected, atol=1e-9)


def test_torque_saturates_at_the_effort_limits():
    # Joint efforts in the URDF: 120, 120, 80 N m. With K_p = 1e4 and errors of 1 rad
    # the demanded torques (I_ii * 1e4 > 200 N m) exceed them.
    system = _make(K_p=1e4)
    context = _context(system, q_cmd=[1.0, -1.0, 1.0])
    _step(system, context)
    np.testing.assert_allclose(_out(system, context, "tau"), [120.0, -120.0, 80.0])
    np.testing.assert_allclose(system.GetSubsystemByName("block").effort_limit,
                               [120.0, 120.0, 80.0])


@pytest.mark.parametrize("bad_input", ["measured_state", "wrench", "q_cmd"])
def test_nan_input_holds_the_previous_torque_and_state(bad_input):
    system = _make()
    q = np.array([0.1, 0.2, -0.3, 0.4, 0.3, -0.2])
    wrench = np.array([0.5, -1.0, 0.2, 3.0, -4.0, 5.0])
    q_cmd = q[3:] + 0.01
    context = _context(system, q=q, wrench=wrench, q_cmd=q_cmd)
    _step(system, context, 5)
    before = {name: _out(system, context, name) for name in ("tau", "q_ref", "tau_reac")}
    assert np.all(np.isfinite(before["tau"])) and np.any(before["tau"] != 0)
    size = system.GetInputPort(bad_input).size()
    corrupt = np.full(size, 1.0)
    corrupt[size // 2] = math.nan
    system.GetInputPort(bad_input).FixValue(context, corrupt)
    _step(system, context, 3)
    for name, value in before.items():
        np.testing.assert_array_equal(_out(system, context, name), value)
    # and the admittance resumes from the held state once the data is back
    _fix(system, context, q=q, v=np.zeros(6), wrench=wrench, q_cmd=q_cmd)
    _step(system, context)
    assert np.all(np.isfinite(_out(system, context, "tau")))
    assert not np.array_equal(_out(system, context, "q_ref"), before["q_ref"])


def test_ports_initial_outputs_and_no_feedthrough():
    system = _make()
    context = system.CreateDefaultContext()
    for name, size in (("measured_state", 12), ("wrench", 6), ("q_cmd", 3)):
        assert system.GetInputPort(name).size() == size
    for name in ("tau", "q_ref", "tau_reac"):
        port = system.GetOutputPort(name)
        assert port.size() == 3
        np.testing.assert_array_equal(port.Eval(context), np.zeros(3))  # before any update
        for i in range(system.num_input_ports()):
            assert not system.HasDirectFeedthrough(input_port=i, output_port=port.get_index())
    assert system.GetUniquePeriodicDiscreteUpdateAttribute().period_sec() == H_S


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(M_i=0.0), "M_i"),
        (dict(M_i=[1.0, 2.0]), "M_i"),
        (dict(D_i=-1.0), "D_i"),
        (dict(K_i=math.inf), "K_i"),
        (dict(K_i=[1.0, 0.0, 1.0]), "K_i"),
        (dict(K_p=-1.0), "K_p"),
        (dict(K_d="fast"), "K_d"),
        (dict(K_reac=math.nan), "K_reac"),
        (dict(control_period_s=0.0), "control_period_s"),
        (dict(control_period_s=None), "control_period_s"),
    ],
)
def test_bad_arguments_raise(kwargs, name):
    with pytest.raises(ValueError, match=name):
        _make(**kwargs)


def test_bad_plant_raises():
    from pydrake.multibody.plant import MultibodyPlant

    with pytest.raises(ValueError, match="plant"):
        WristAdmittance("arm", 1.0, 1.0, 1.0, 1.0, 1.0)
    unfinalized = MultibodyPlant(0.0)
    with pytest.raises(ValueError, match="plant"):
        WristAdmittance(unfinalized, 1.0, 1.0, 1.0, 1.0, 1.0)
    empty = MultibodyPlant(0.0)
    empty.Finalize()
    with pytest.raises(ValueError, match="plant"):
        WristAdmittance(empty, 1.0, 1.0, 1.0, 1.0, 1.0)


def test_axle_torque_mean_is_held_by_joint_4_and_its_share_by_joints_5_6():
    # At q = 0 joint 4 is the disc axle: a 2 N m axle torque is all joint 4's. With a
    # 0.2 s low-pass, after 3 s the held mean is 2 (1 - exp(-15)) ~ 2 N m, so joint 4's
    # admittance yields to nothing (q_ref_4 -> 0) and its motor holds -2 N m on top of
    # the gravity and PD terms.
    system = _make(axle_torque_time_constant_s=0.2)
    context = _context(system, wrench=[2.0, 0, 0, 0, 0, 0])
    _step(system, context, 3000)
    assert abs(_out(system, context, "q_ref")[0]) < 1e-4
    reference = _make(axle_torque_time_constant_s=0.2)
    quiet = _context(reference, wrench=np.zeros(6))
    _step(reference, quiet, 3000)
    tau_4 = _out(system, context, "tau")[0] - _out(reference, quiet, "tau")[0]
    assert tau_4 == pytest.approx(-2.0, abs=0.01)


def test_axle_torque_share_on_a_bent_wrist_is_held_not_yielded_to():
    # With q6 = 0.5 the disc axle x_T = R_z(0.5) x: a 2 N m axle torque puts
    # 2 (x_T . y_5) = 2 sin(0.5) = 0.959 N m on joint 5 (y_5 = y at q5 = 0, in the frame
    # before joint 6) and 0 on joint 6 (z). Joints 5-6 hold their share: q_ref_5 stays 0.
    q = np.array([0, 0, 0, 0, 0, 0.5])
    system = _make(axle_torque_time_constant_s=0.2)
    context = _context(system, q=q, q_cmd=q[3:], wrench=[2.0, 0, 0, 0, 0, 0])
    _step(system, context, 500)
    np.testing.assert_allclose(_out(system, context, "tau_reac")[1:], [2 * math.sin(0.5), 0],
                               atol=1e-9)
    assert abs(_out(system, context, "q_ref")[1]) < 1e-12


def test_friction_at_the_disc_face_is_held_not_yielded_to():
    # 2 N of friction along +y_T at the disc centre (0.22 m ahead of So): at So the wrench
    # is f = (0, 2, 0), m = (0.22, 0, 0) x (0, 2, 0) = (0, 0, 0.44). About the disc centre
    # its moment is zero, so the admittance does not yield (q_ref_6 = 0): the pressure
    # stays centred. Joint 6 (z, at the wrist centre 0.32 m behind the disc) feels
    # 0.32 * 2 = 0.64 N m and holds it: its torque is 0.64 N m below the quiet one.
    system = _make()
    context = _context(system, wrench=[0, 0, 0.44, 0, 2.0, 0])
    quiet = _context(system)
    _step(system, context, 300)
    _step(system, quiet, 300)
    np.testing.assert_allclose(_out(system, context, "tau_reac"), [0, 0, 0.64], atol=1e-9)
    np.testing.assert_allclose(_out(system, context, "q_ref"), 0.0, atol=1e-12)
    assert (_out(system, context, "tau")[2] - _out(system, quiet, "tau")[2]
            == pytest.approx(-0.64, abs=1e-9))


def test_feedthrough_gain_is_the_first_steps_torque_per_unit_moment():
    # A pure 1 N m moment about y at q = 0 is all joint 5's, about the disc centre too
    # (tau_cop_5 = 1, nothing held): the first update's torque on joint 5 changes by
    # I_55 (1 - D b_v - K b_p) / M + I_55 (K_p b_p + K_d b_v). To first order in h:
    # I_55 (1 + K_d h + K_p h^2 / 2) / M = 0.2676 * (1 + 0.04 + 0.0002) / 0.1 = 2.784.
    system = _make()
    pushed, quiet = _context(system, wrench=[0, 1.0, 0, 0, 0, 0]), _context(system)
    _step(system, pushed)
    _step(system, quiet)
    gain = feedthrough_gain([1.0, I_55_AT_0, 1.0], 0.1, 2.0, 20.0, 400.0, 40.0, H_S)[1]
    assert _out(system, pushed, "tau")[1] - _out(system, quiet, "tau")[1] == \
        pytest.approx(gain, rel=1e-9)
    assert gain == pytest.approx(I_55_AT_0 * (1 + 40.0 * H_S + 400.0 * H_S**2 / 2) / 0.1,
                                 rel=2e-2)
    assert I_55_AT_0 == pytest.approx(0.2676, abs=1e-4)


def test_updates_equal_the_numpy_formula_at_random_states():
    # Three updates of the compiled law from rest against steps 1-6 written with numpy
    # (the zero-order hold by the matrix exponential), at random states and wrenches.
    from scipy.linalg import expm

    from rigs import fix_arm_state

    plant = make_arm_model()
    M, D, K, K_p, K_d = np.array([0.1, 0.2, 0.3]), 2.0, 20.0, 400.0, 40.0
    system = WristAdmittance(plant, M_i=M, D_i=D, K_i=K, K_p=K_p, K_d=K_d, K_reac=0.8,
                             control_period_s=H_S)
    context = system.CreateDefaultContext()
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-np.diag(K / M), -np.diag(D / M)]])
    B = np.vstack([np.zeros((3, 3)), np.diag(1.0 / M)])
    E = expm(np.block([[A, B], [np.zeros((3, 9))]]) * H_S)
    A_d, B_d = E[:6, :6], E[:6, 6:]
    pointing = np.array([False, True, True])  # this arm: joint 4 along the axle
    lag = np.where(pointing, -np.expm1(-H_S / 0.01), -np.expm1(-H_S / 0.2))
    tcp = plant.GetFrameByName("tcp").CalcPose(plant.CreateDefaultContext(),
                                                plant.GetBodyByName("tool").body_frame())
    p_tcp = tcp.translation()
    x, held = np.zeros(6), np.zeros(3)
    rng = np.random.default_rng(7)
    for _ in range(3):
        q, v = rng.uniform(-1.0, 1.0, 6), rng.uniform(-1.0, 1.0, 6)
        wrench, q_cmd = rng.normal(size=6) * [2, 2, 2, 30, 30, 30], rng.normal(size=3)
        fix_arm_state(system, context, q, v)
        system.GetInputPort("wrench").FixValue(context, wrench)
        system.GetInputPort("q_cmd").FixValue(context, q_cmd)
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
        arm = system.GetInputPort("arm_state").Eval(context)
        J_w, R = arm.J_WS[:, 3:], arm.R_WS
        t_S, f_S = wrench[:3], wrench[3:]
        tau_reac = J_w.T @ np.r_[R @ t_S, R @ f_S]
        m_tcp = t_S - np.cross(p_tcp, f_S)
        tau_cop = J_w[:3].T @ (R[:, 1:] @ m_tcp[1:])
        tau_axle = J_w[:3].T @ (R[:, 0] * t_S[0])
        held = held + lag * (np.where(pointing, tau_reac - tau_cop, tau_axle) - held)
        tau_ext = 0.8 * np.where(pointing, tau_cop, tau_reac - held)
        x = A_d @ x + B_d @ tau_ext
        qddot_ref = (tau_ext - D * x[3:] - K * x[:3]) / M
        qddot = qddot_ref + K_p * (q_cmd + x[:3] - q[3:]) + K_d * (x[3:] - v[3:])
        tau = arm.H[3:, 3:] @ qddot + arm.Cv[3:] - arm.tau_g[3:] - held
        np.testing.assert_allclose(_out(system, context, "q_ref"), x[:3], rtol=1e-9,
                                   atol=1e-12)
        np.testing.assert_allclose(_out(system, context, "tau_reac"), tau_reac, rtol=1e-12,
                                   atol=1e-12)
        np.testing.assert_allclose(_out(system, context, "tau"),
                                   np.clip(tau, -system.effort_limit, system.effort_limit),
                                   rtol=1e-9, atol=1e-9)
