"""HybridForcePositionLaw (eqs. 1-6, corrected) against independently computed values.

The reference numbers come from a separately built plant and different algorithms:
the tcp Jacobian by central finite differences of the tcp position, the inertia by
``CalcMassMatrixViaInverseDynamics``, statics by hand at q = 0, and the closed-loop
acceleration from a discrete SAP plant with the wrist locked.
"""

import numpy as np
import pytest
from pydrake.multibody.plant import DiscreteContactApproximation, MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator

from rigs import fix_arm_state

from grinding.model.robot import add_arm, make_arm_model
from grinding.systems.paper.hybrid_force_position_law import HybridForcePositionLaw

JOINTS = tuple(f"joint_{i}" for i in range(1, 7))  # urdf/grinding_arm.urdf
WRIST_JOINTS = JOINTS[3:]

Q_WORK = np.array([0.0, 0.35198, -0.05166, 0.0, -0.30032, 0.0])
CONFIGURATIONS = [
    np.zeros(6),
    Q_WORK,
    np.array([0.5, -0.3, 0.8, 0.3, 0.5, -0.4]),
    np.array([-1.0, 0.6, -0.9, -0.7, 0.4, 0.9]),
    np.array([2.0, 0.2, 0.4, 1.2, -0.8, 0.3]),
]
EFFORT_LIMIT = np.array([600.0, 900.0, 450.0])  # urdf/grinding_arm.urdf, joints 1-3


class Reference:
    """Independent computations on a separately built model of the arm."""

    def __init__(self):
        self.plant = make_arm_model()
        self.context = self.plant.CreateDefaultContext()
        self.tcp = self.plant.GetFrameByName("tcp")
        self.q_index = [self.plant.GetJointByName(j).position_start() for j in JOINTS]
        self.v_index = [self.plant.GetJointByName(j).velocity_start() for j in JOINTS]

    def set_q(self, q):
        q_full = np.zeros(self.plant.num_positions())
        q_full[self.q_index] = q
        self.plant.SetPositions(self.context, q_full)

    def p_tcp(self, q):
        self.set_q(q)
        return self.tcp.CalcPoseInWorld(self.context).translation().copy()

    def n(self, q):
        self.set_q(q)
        return self.tcp.CalcPoseInWorld(self.context).rotation().matrix()[:, 0].copy()

    def jacobian_fd(self, q, joints=range(3), eps=1e-6):
        """d p_tcp / d q_j by central differences (for revolute joints dq = dv)."""
        columns = []
        for j in joints:
            dq = np.zeros(6)
            dq[j] = eps
            columns.append((self.p_tcp(q + dq) - self.p_tcp(q - dq)) / (2 * eps))
        return np.array(columns).T

    def mass_matrix_id(self, q):
        self.set_q(q)
        self.plant.SetVelocities(self.context, np.zeros(6))
        H = self.plant.CalcMassMatrixViaInverseDynamics(self.context)
        return H[np.ix_(self.v_index, self.v_index)]

    def Lambda(self, q):
        J = self.jacobian_fd(q)
        H_a = self.mass_matrix_id(q)[:3, :3]
        return np.linalg.inv(J @ np.linalg.inv(H_a) @ J.T)

    def gravity_torque(self, q):
        """Holding torque of joints 1-3 at rest: -tau_g."""
        self.set_q(q)
        tau_g = self.plant.CalcGravityGeneralizedForces(self.context)
        return -tau_g[self.v_index][:3]


@pytest.fixture(scope="module")
def ref():
    return Reference()


@pytest.fixture(scope="module")
def model():
    return make_arm_model()


def _context(law, q, v=np.zeros(6), alpha_v=np.zeros(3), f_cmd=0.0, s_f=0.0, s_v=1.0):
    context = law.CreateDefaultContext()
    _fix(law, context, q, v, alpha_v, f_cmd, s_f, s_v)
    return context


def _fix(law, context, q, v=np.zeros(6), alpha_v=np.zeros(3), f_cmd=0.0, s_f=0.0, s_v=1.0):
    fix_arm_state(law, context, q, v)
    law.GetInputPort("alpha_v").FixValue(context, np.asarray(alpha_v, dtype=float))
    law.GetInputPort("f_cmd").FixValue(context, [f_cmd])
    law.GetInputPort("s_f").FixValue(context, [s_f])
    law.GetInputPort("s_v").FixValue(context, [s_v])


def _update(law, context):
    """Runs one control update and returns tau."""
    context.SetDiscreteState(law.EvalUniquePeriodicDiscreteUpdate(context))
    return law.GetOutputPort("tau").Eval(context).copy()


def _tau(law, q, **inputs):
    return _update(law, _context(law, q, **inputs))


@pytest.mark.parametrize("q", CONFIGURATIONS, ids=range(len(CONFIGURATIONS)))
def test_operational_inertia(model, ref, q):
    law = HybridForcePositionLaw(model)
    Lambda = law.operational_inertia(q)
    np.testing.assert_allclose(Lambda, ref.Lambda(q), rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(Lambda, Lambda.T, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(Lambda) > 0)


@pytest.mark.parametrize("q", CONFIGURATIONS, ids=range(len(CONFIGURATIONS)))
def test_position_control_at_rest_is_J_T_Lambda_alpha(model, ref, q):
    # v = 0: mu = 0, so tau - gravity = J^T Lambda S_v alpha_v (eqs. 1, 6).
    law = HybridForcePositionLaw(model, K_Dn=30.0)
    alpha_v = np.array([0.4, -0.7, 0.25])
    J = ref.jacobian_fd(q)
    n = ref.n(q)
    expected = J.T @ ref.Lambda(q) @ alpha_v
    tau = _tau(law, q, alpha_v=alpha_v) - ref.gravity_torque(q)
    np.testing.assert_allclose(tau, expected, rtol=1e-6, atol=1e-6)
    # s_v = 0 removes the normal component of alpha_v: S_v = I - n n^T.
    expected = J.T @ ref.Lambda(q) @ (alpha_v - n * (n @ alpha_v))
    tau = _tau(law, q, alpha_v=alpha_v, s_v=0.0) - ref.gravity_torque(q)
    np.testing.assert_allclose(tau, expected, rtol=1e-6, atol=1e-6)


def test_gravity_at_q_zero_by_hand(model):
    # At q = 0 joints 2 and 3 both sit at x = 0.15 m, every link beyond them hangs off
    # along +x. Centre-of-mass x offsets from x = 0.15 (URDF): link_2 0, link_3 8 kg at
    # 0.125, link_4 5 kg at 0.475, link_5 1.5 kg at 0.7, link_6 1 kg at 0.75, tool 5 kg
    # at 0.8 + 0.11676 = 0.91676: sum m x = 9.7588 kg m. Gravity (9.81 m/s^2 along -z)
    # pulls with +9.81 * 9.7588 N m about +y; the motors hold with the opposite.
    # Joint 1 (z) carries no gravity torque.
    hold = -9.81 * (8 * 0.125 + 5 * 0.475 + 1.5 * 0.7 + 1.0 * 0.75 + 5 * 0.91676)
    law = HybridForcePositionLaw(model)
    np.testing.assert_allclose(_tau(law, np.zeros(6)), [0.0, hold, hold], atol=1e-9)


@pytest.mark.parametrize("q", CONFIGURATIONS, ids=range(len(CONFIGURATIONS)))
def test_gravity_compensation_at_rest(model, ref, q):
    law = HybridForcePositionLaw(model, K_Dn=30.0)
    np.testing.assert_allclose(_tau(law, q), ref.gravity_torque(q), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("q", CONFIGURATIONS[1:], ids=range(1, len(CONFIGURATIONS)))
def test_force_control_pushes_along_the_disc_axis(model, ref, q):
    # Statics: to push with F along x_T the joints add J^T (F n) to the holding torque.
    F = 90.0
    law = HybridForcePositionLaw(model, K_Dn=30.0)
    tau = _tau(law, q, f_cmd=F, s_f=1.0, s_v=0.0) - ref.gravity_torque(q)
    np.testing.assert_allclose(tau, ref.jacobian_fd(q).T @ (F * ref.n(q)), rtol=1e-6, atol=1e-6)
    # s_f scales the force term (S_f = s_f n n^T).
    tau_half = _tau(law, q, f_cmd=F, s_f=0.5, s_v=0.5) - ref.gravity_torque(q)
    np.testing.assert_allclose(tau_half, 0.5 * tau, rtol=1e-6, atol=1e-6)


def test_force_at_working_configuration_by_hand(model, ref):
    # At the working configuration the disc axis is +x and the tcp at (1.38, 0, 1.2):
    # pushing 90 N along +x needs, on top of gravity, tau_i = (z_i x r_i) . F with r_i
    # from joint i's axis to the tcp:
    # joint 1 (z through the origin): the tcp has y = 0, so no torque;
    # joint 2 (y through (0.15, 0, 0.75)): r_z F_x = (1.2 - 0.75) * 90 = 40.5 N m;
    # joint 3 (y through the elbow, 0.7 m up the upper arm tilted by q_2 = 0.35198:
    # z = 0.75 + 0.7 cos(0.35198) = 1.40708): r_z F_x = (1.2 - 1.40708) * 90 = -18.64.
    # p_tcp is within 1e-4 m of (1.38, 0, 1.2), hence atol = 90 * 1e-4 ~ 0.01 N m.
    law = HybridForcePositionLaw(model)
    tau = _tau(law, Q_WORK, f_cmd=90.0, s_f=1.0, s_v=0.0) - ref.gravity_torque(Q_WORK)
    z_elbow = 0.75 + 0.7 * np.cos(0.35198)
    np.testing.assert_allclose(
        tau, [0.0, 0.45 * 90.0, (1.2 - z_elbow) * 90.0], atol=0.01
    )


@pytest.mark.parametrize("s_f", [0.0, 0.4, 1.0])
def test_normal_damping_term(model, ref, s_f):
    # The added term -s_f Lambda K_Dn n n^T v_tcp (our addition): the difference between
    # K_Dn = 25 and K_Dn = 0 at the same state isolates it.
    q = CONFIGURATIONS[2]
    v = np.array([0.3, -0.2, 0.4, 0.5, -0.6, 0.7])
    K_Dn = 25.0
    inputs = dict(v=v, alpha_v=[0.1, 0.2, -0.3], f_cmd=50.0, s_f=s_f, s_v=1.0 - s_f)
    tau_damped = _tau(HybridForcePositionLaw(model, K_Dn=K_Dn), q, **inputs)
    tau_paper = _tau(HybridForcePositionLaw(model, K_Dn=0.0), q, **inputs)
    J_full = ref.jacobian_fd(q, joints=range(6))
    v_tcp = J_full @ v
    n = ref.n(q)
    expected = -s_f * K_Dn * ref.jacobian_fd(q).T @ ref.Lambda(q) @ (n * (n @ v_tcp))
    if s_f > 0:
        assert np.linalg.norm(expected) > 1.0
    np.testing.assert_allclose(tau_damped - tau_paper, expected, rtol=1e-5, atol=1e-6)


def _make_sap_arm(time_step):
    plant = MultibodyPlant(time_step)
    plant.set_discrete_contact_approximation(DiscreteContactApproximation.kSap)
    add_arm(plant)
    plant.Finalize()
    return plant


def _measured_state(plant, context):
    joints = [plant.GetJointByName(name) for name in JOINTS]
    return np.r_[[j.get_angle(context) for j in joints],
                 [j.get_angular_rate(context) for j in joints]]


@pytest.mark.parametrize("v_arm", [[0.0, 0.0, 0.0], [0.3, -0.2, 0.4]])
def test_closed_loop_tcp_acceleration_equals_alpha_v(model, ref, v_arm):
    """Dynamics check on a discrete SAP plant of the arm with the wrist locked.

    With the wrist locked the plant is exactly the 3x3 model of the law, so one step
    from (q_k, v_k) with the law's tau gives a_tcp = alpha_v up to the time
    discretisation: SAP treats joint damping implicitly (-D v_k+1 where the law
    compensates D v_k), an acceleration error of ~ h D H_a^-1 alpha_v, i.e. about
    1e-4 * 5 N m s / ~5 kg m^2 ~ 1e-4 relative at h = 1e-4 s; the Jacobian's change
    over a step is O(h |v|^2) ~ 1e-5 m/s^2. The tolerance 2e-3 m/s^2 (~2e-3 relative)
    leaves a factor of ten over these and is far below the velocity-dependent terms
    the law compensates (checked below to exceed 0.1 m/s^2 when v != 0).
    """
    h = 1e-4
    plant = _make_sap_arm(h)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, Q_WORK)
    plant.SetVelocities(context, np.r_[v_arm, 0.0, 0.0, 0.0])
    for name in WRIST_JOINTS:
        plant.GetJointByName(name).Lock(context)
    tcp = plant.GetFrameByName("tcp")

    law = HybridForcePositionLaw(model, control_period_s=h)
    law_context = law.CreateDefaultContext()
    alpha_v = np.array([0.5, -0.3, 0.8])
    simulator = Simulator(plant, context)
    actuation = plant.get_actuation_input_port()
    if np.any(v_arm):
        # The uncompensated velocity-dependent tcp acceleration (C v + D v through
        # J H^-1, plus Jdot v) must be large against the tolerance.
        J = ref.jacobian_fd(Q_WORK)
        H_a = ref.mass_matrix_id(Q_WORK)[:3, :3]
        Cv = plant.CalcBiasTerm(context)[:3]
        Dv = np.array([5.0, 5.0, 3.0]) * np.asarray(v_arm)  # URDF joint damping
        Jdot_v = plant.CalcBiasTranslationalAcceleration(
            context, JacobianWrtVariable.kV, tcp, np.zeros((3, 1)), plant.world_frame(), plant.world_frame())[:, 0]
        assert np.linalg.norm(-J @ np.linalg.solve(H_a, Cv + Dv) + Jdot_v) > 0.1

    for k in range(10):
        _fix(law, law_context, *np.split(_measured_state(plant, context), 2), alpha_v=alpha_v)
        tau = _update(law, law_context)
        assert np.all(np.abs(tau) < EFFORT_LIMIT)
        actuation.FixValue(context, np.r_[tau, 0.0, 0.0, 0.0])
        v_before = tcp.CalcSpatialVelocityInWorld(context).translational().copy()
        # Stop between sample times: exactly one plant update (at k h) per call.
        simulator.AdvanceTo((k + 0.5) * h)
        v_after = tcp.CalcSpatialVelocityInWorld(context).translational().copy()
        a_tcp = (v_after - v_before) / h
        np.testing.assert_allclose(a_tcp, alpha_v, atol=2e-3, err_msg=f"step {k}")
    np.testing.assert_allclose(plant.GetVelocities(context)[3:], 0.0, atol=1e-12)


@pytest.mark.parametrize("port", ["arm_state", "alpha_v", "f_cmd", "s_f", "s_v"])
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_input_holds_the_previous_torque(model, port, bad):
    law = HybridForcePositionLaw(model, K_Dn=10.0)
    v = np.full(6, 0.1)
    context = _context(law, Q_WORK, v=v, alpha_v=[0.1, 0.2, 0.3],
                       f_cmd=20.0, s_f=0.5, s_v=0.5)
    tau_good = _update(law, context)
    assert np.linalg.norm(tau_good) > 10.0
    if port == "arm_state":  # a non-finite encoder reading
        fix_arm_state(law, context, Q_WORK, np.r_[v[:5], bad])
    else:
        value = law.GetInputPort(port).Eval(context).copy()
        value[-1] = bad
        law.GetInputPort(port).FixValue(context, value)
    tau = _update(law, context)
    assert np.all(np.isfinite(tau))
    np.testing.assert_array_equal(tau, tau_good)


def test_non_finite_before_any_good_update_gives_zero(model):
    law = HybridForcePositionLaw(model)
    context = _context(law, Q_WORK, alpha_v=[np.nan, 0.0, 0.0])
    tau = _update(law, context)
    np.testing.assert_array_equal(tau, np.zeros(3))


def test_singular_jacobian_holds_the_previous_torque(model):
    # q_3 = -pi/2 stretches the forearm along the upper arm (the elbow singularity):
    # J_a loses rank (condition number ~1e17).
    law = HybridForcePositionLaw(model)
    context = _context(law, Q_WORK, alpha_v=[0.2, 0.0, 0.1])
    tau_good = _update(law, context)
    q_singular = np.array([0.0, 0.0, -np.pi / 2, 0.0, 0.0, 0.0])
    for q3 in [-np.pi / 2, -np.pi / 2 + 1e-4]:
        q_singular[2] = q3
        _fix(law, context, q_singular, alpha_v=[0.2, 0.0, 0.1])
        tau = _update(law, context)
        np.testing.assert_array_equal(tau, tau_good)
    # Away from it (condition number ~112 at 0.05 rad) the law runs again.
    q_singular[2] = -np.pi / 2 + 0.05
    _fix(law, context, q_singular)
    tau = _update(law, context)
    assert not np.array_equal(tau, tau_good)
    assert np.all(np.isfinite(tau))


def test_torque_saturates_at_the_effort_limits(model, ref):
    law = HybridForcePositionLaw(model)
    np.testing.assert_array_equal(law.effort_limit, EFFORT_LIMIT)
    q = CONFIGURATIONS[2]
    F = 5e3
    unsaturated = ref.gravity_torque(q) + ref.jacobian_fd(q).T @ (F * ref.n(q))
    assert np.any(np.abs(unsaturated) > EFFORT_LIMIT)
    context = _context(law, q, f_cmd=F, s_f=1.0, s_v=0.0)
    tau = _update(law, context)
    np.testing.assert_allclose(tau, np.clip(unsaturated, -EFFORT_LIMIT, EFFORT_LIMIT), rtol=1e-6)
    _fix(law, context, q, f_cmd=-F, s_f=1.0, s_v=0.0)
    tau = _update(law, context)
    assert np.all(np.abs(tau) <= EFFORT_LIMIT)
    assert np.any(np.abs(tau) == EFFORT_LIMIT)


def test_zero_order_hold_at_the_control_rate(model, ref):
    law = HybridForcePositionLaw(model, control_period_s=2e-3)
    attribute = law.GetUniquePeriodicDiscreteUpdateAttribute()
    assert attribute.period_sec() == 2e-3
    assert attribute.offset_sec() == 0.0
    context = _context(law, Q_WORK)
    np.testing.assert_array_equal(law.GetOutputPort("tau").Eval(context), np.zeros(3))
    simulator = Simulator(law, context)
    simulator.Initialize()  # the initialization update computes the first torque
    np.testing.assert_allclose(
        law.GetOutputPort("tau").Eval(context), ref.gravity_torque(Q_WORK), rtol=1e-9, atol=1e-9
    )
    simulator.AdvanceTo(0.5e-3)  # the periodic update at t = 0
    np.testing.assert_allclose(
        law.GetOutputPort("tau").Eval(context), ref.gravity_torque(Q_WORK), rtol=1e-9, atol=1e-9
    )
    # A new input shows up only at the next sample time (t = 2 ms).
    q_new = CONFIGURATIONS[2]
    _fix(law, context, q_new)
    simulator.AdvanceTo(1.5e-3)
    np.testing.assert_allclose(
        law.GetOutputPort("tau").Eval(context), ref.gravity_torque(Q_WORK), rtol=1e-9, atol=1e-9
    )
    simulator.AdvanceTo(2.5e-3)
    np.testing.assert_allclose(
        law.GetOutputPort("tau").Eval(context), ref.gravity_torque(q_new), rtol=1e-9, atol=1e-9
    )


def test_ports(model):
    law = HybridForcePositionLaw(model)
    sizes_in = dict(arm_state=None, alpha_v=3, f_cmd=1, s_f=1, s_v=1)
    sizes_out = dict(tau=3)
    assert law.num_input_ports() == len(sizes_in)
    assert law.num_output_ports() == len(sizes_out)
    for name, size in sizes_in.items():
        if size is not None:  # arm_state is abstract (an ArmState)
            assert law.GetInputPort(name).size() == size
    for name, size in sizes_out.items():
        port = law.GetOutputPort(name)
        assert port.size() == size
        for input_name in sizes_in:
            # tau is sampled state: no direct feedthrough (no algebraic loop).
            assert not law.HasDirectFeedthrough(
                input_port=law.GetInputPort(input_name).get_index(),
                output_port=port.get_index(),
            )


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(K_Dn=-1.0), "K_Dn"),
        (dict(K_Dn=np.nan), "K_Dn"),
        (dict(K_Dn="fast"), "K_Dn"),
        (dict(K_Dn=np.inf), "K_Dn"),
        (dict(control_period_s=0.0), "control_period_s"),
        (dict(control_period_s=-1e-3), "control_period_s"),
        (dict(control_period_s=np.inf), "control_period_s"),
        (dict(control_period_s=None), "control_period_s"),
        (dict(max_jacobian_condition=0.5), "max_jacobian_condition"),
        (dict(max_jacobian_condition=np.nan), "max_jacobian_condition"),
    ],
)
def test_bad_arguments(model, kwargs, name):
    with pytest.raises(ValueError, match=name):
        HybridForcePositionLaw(model, **kwargs)


def test_bad_plant():
    unfinalized = MultibodyPlant(0.0)
    add_arm(unfinalized)
    with pytest.raises(ValueError, match="finalized"):
        HybridForcePositionLaw(unfinalized)
    with pytest.raises(ValueError, match="MultibodyPlant"):
        HybridForcePositionLaw(None)
    no_motor = MultibodyPlant(0.0)
    add_arm(no_motor)
    no_motor.RemoveJointActuator(no_motor.GetJointActuatorByName("joint_2_motor"))
    no_motor.Finalize()
    with pytest.raises(ValueError, match="joint_2"):
        HybridForcePositionLaw(no_motor)


def test_operational_inertia_bad_q(model):
    law = HybridForcePositionLaw(model)
    with pytest.raises(ValueError, match="q"):
        law.operational_inertia(np.zeros(3))


@pytest.mark.parametrize("seed", range(5))
def test_update_equals_the_numpy_formula_at_random_states(seed):
    # The compiled update against eqs. (1)-(6) written with numpy, at a random state and
    # command: tau = J_a^T h_c to roundoff.
    rng = np.random.default_rng(seed)
    q, v = rng.uniform(-1.0, 1.0, 6), rng.uniform(-1.0, 1.0, 6)
    alpha_v, (f_cmd, s_f, s_v) = rng.normal(size=3), rng.uniform(0.0, 1.0, 3) * [90, 1, 1]
    system = HybridForcePositionLaw(make_arm_model(), K_Dn=150.0)
    context = system.CreateDefaultContext()
    fix_arm_state(system, context, q, v)
    for name, value in (("alpha_v", alpha_v), ("f_cmd", [f_cmd]), ("s_f", [s_f]),
                        ("s_v", [s_v])):
        system.GetInputPort(name).FixValue(context, value)
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    arm = system.GetInputPort("arm_state").Eval(context)
    J_a, H_a = arm.J_WT[:, :3], arm.H[:3, :3]
    Lambda = np.linalg.inv(J_a @ np.linalg.inv(H_a) @ J_a.T)
    damping = np.array([5.0, 5.0, 3.0])  # urdf/grinding_arm.urdf, joints 1-3
    n = arm.R_WT[:, 0]
    S_v = np.eye(3) - np.outer(n, n) + s_v * np.outer(n, n)
    h_c = (Lambda @ S_v @ alpha_v + s_f * f_cmd * n - s_f * 150.0 * Lambda @ np.outer(n, n)
           @ arm.v_WT + np.linalg.solve(J_a.T, arm.Cv[:3] + damping * v[:3] - arm.tau_g[:3])
           - Lambda @ arm.Jdot_v_WT)
    np.testing.assert_allclose(system.GetOutputPort("tau").Eval(context),
                               np.clip(J_a.T @ h_c, -EFFORT_LIMIT, EFFORT_LIMIT), rtol=1e-10,
                               atol=1e-9)
