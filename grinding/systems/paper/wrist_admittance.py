"""Joint-space admittance of the wrist, joints 4-6 (paper Sec. II-D, Fig. 3, eqs. 15-20)."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from grinding.compiled import kernel
from grinding.model import arm_terms
from grinding.model.arm_state import ArmState, check_wrist_model, wrist_roles
from grinding.model.gains import admittance_zoh
from grinding.model.robot import TCP_FRAME
from grinding.systems.arguments import number, vector

_N = 3  # joints 4, 5, 6


class WristAdmittance(LeafSystem):
    r"""Admittance control of the wrist joints 4-6, eqs. (15)-(20) of Mohy El Dine et al.

    .. pydrake_system::

        name: WristAdmittance
        input_ports:
        - arm_state
        - wrench
        - q_cmd
        output_ports:
        - tau
        - q_ref
        - tau_reac

    **Ports.**

    - ``arm_state`` (abstract ``ArmState``): the controller's model of the arm at the
      encoders' reading (``ArmModel``): q, v, H, C v, tau_g, R_WS and S's Jacobian.
    - ``wrench`` (6): F_Se_S = [torque (N m); force (N)], the wrench the environment applies
      on the tool, about the sensor origin So, expressed in the sensor frame S (the tool body
      frame), with the tool's weight and inertia already removed.
    - ``q_cmd`` (3, rad): the orientation command of joints 4-6 (OrientationCommand).
    - ``tau`` (3, N m): the wrist joint torques, joints 4-6.
    - ``q_ref`` (3, rad): the admittance's position compensation q_ref (the paper's
      q_ref^total, Fig. 17).
    - ``tau_reac`` (3, N m): the wrist reaction torques tau_reac (Fig. 14).

    Every output is discrete state, updated by a periodic event every ``control_period_s``
    (offset 0) and held in between (a zero-order hold): no direct feedthrough.

    **Law**, at each update t_k, with q, v the measured state, q_w, v_w its wrist part and
    H, C v, tau_g the controller's model at that state (``arm_state``):

    1. Reaction torques. The sensor wrench is mapped to the world,
       F_Se_W = [R_WS t_S; R_WS f_S], applied at So, and projected on the wrist joints,
       ``tau_reac = J_w^T F_Se_W``, where J_w (6x3) is the spatial velocity Jacobian of
       the frame S at So (in W) with respect to v_4..v_6. tau_reac is thus the torque the
       environment exerts on each wrist joint (virtual work; positive = it pushes the joint
       towards positive angles).
    2. Eq. (15), split into what each joint yields to and what it holds, by the wrist's
       roles (``roles``, ``grinding.model.arm_state.WristRoles``). The two pointing
       joints (5-6 of the project's arm, 4-5 of a roll-bend-roll wrist) yield to tau_cop,
       the contact's moment about the disc centre in the disc plane (pressure off centre:
       yielding lays the disc flat) and hold the rest, tau_reac - tau_cop (the friction's
       moment at the 0.32 m lever, the axle torque's share on a bent wrist). The axle
       joint, the one along the disc axle at the working pose (4, or 6), holds the axle
       torque's mean and yields to its fluctuations. What is held is low-passed
       (``held_moment_time_constant_s`` for the pointing joints,
       ``axle_torque_time_constant_s`` for the axle joint; exact first-order steps) and fed
       forward in step 5: ``tau_ext = K_reac (tau_cop on the pointing joints;
       tau_reac - held on the axle joint)``.
    3. Eqs. (16)-(17) (eq. 17 with the s on D_i the print drops), per joint:
       ``M_i qddot_ref + D_i qdot_ref + K_i q_ref = tau_ext``. **Discretization: exact
       zero-order hold** (tau_ext held over the period; ``DiscreteTimeApproximation`` of the
       2-state linear system): ``x_{k+1} = A_d x_k + B_d tau_ext_k`` with x = (q_ref,
       qdot_ref). Its eigenvalues are exp(h lambda) of the continuous poles, so it is stable
       for any positive gains and any period, and the samples equal the continuous step
       response exactly. The update advances the admittance first, so the torque of the
       period [t_k, t_k+1) tracks the reference at t_k+1 (no extra sample of delay);
       ``qddot_ref = (tau_ext_k - D_i qdot_ref - K_i q_ref) / M_i`` at x_{k+1}.
    4. Eq. (19), with the signs made consistent:
       ``qddot_wrist_ref = qddot_ref + K_p (q_cmd + q_ref - q_w) + K_d (qdot_ref - v_w)``
       (qdot_cmd = 0, measured: see the design notes, docs/design-notes.md). The paper
       prints ``-qddot_ref``, ``-q_ref``, ``-qdot_ref`` because its tau_reac is the wrist's
       reaction on the environment, the negative of ours; with
       tau_ext the environment's torque on the joints, the compliant target is
       q_cmd + q_ref: the wrist yields in the direction it is pushed, by tau_ext / K_i in
       steady state.
    5. Eq. (20): ``tau = I_wrist qddot_wrist_ref + (C(q, v) v - tau_g(q))[3:6]``, with
       ``I_wrist = H(q)[3:6, 3:6]``, minus the held torques of step 2. The bias term is
       **our addition**: it compensates the wrist's gravity and velocity-product torques
       from the model (``CalcBiasTerm``, ``CalcGravityGeneralizedForces``), so the 5 kg
       tool does not sag. Inertial coupling
       to the arm's accelerations (H[3:6, 0:3] qddot_arm) and joint friction/damping are not
       compensated; the PD terms absorb them.
    6. ``tau`` is clipped to the wrist actuators' effort limits (from ``plant``).

    **Stiff walls.** Pressed on a wall, a joint torque comes straight back in the reading.
    Two paths then close a loop at the control rate: the held feed-forward (gain 1 if it
    were not low-passed) and the admittance's own feedthrough, the torque answering tau_ext
    in the same period with gain I_wrist (1 + K_d h + K_p h^2 / 2) / M_i
    (``feedthrough_gain``). On a wall ten times the nominal stiffness, M_i = 0.14 kg m^2
    (gain 2.3 on joints 5-6) alternated the force 0/250 N every millisecond. The gain must
    stay below 1, M_i above about I_wrist (1 + K_d h + K_p h^2 / 2) (``grinding.scenario``
    checks it).

    **Missing data.** If any input entry is non-finite (NaN, inf), or the computed torque is,
    the update holds everything: the previous tau, admittance state and tau_reac. tau is
    therefore never NaN (it starts at 0 before the first update).

    Args:
        plant: the controller's finalized model of the arm (``make_arm_model()``); must hold
            the arm's six joints, the tool body and the frame ``tcp``; only read (the effort
            limits and the tcp's offset from the sensor frame).
        M_i: admittance inertia (kg m^2), > 0; scalar or per joint (length 3).
        D_i: admittance damping (N m s/rad), >= 0; scalar or per joint.
        K_i: admittance stiffness (N m/rad), > 0; scalar or per joint. See
            :func:`admittance_gains` (eq. 18).
        K_p: position gain of eq. (19) (1/s^2), >= 0; scalar or per joint.
        K_d: velocity gain of eq. (19) (1/s), >= 0; scalar or per joint.
        K_reac: eq. (15) gain (dimensionless), >= 0; scalar or per joint.
        control_period_s: the control period h (s), > 0.
        axle_torque_time_constant_s, held_moment_time_constant_s: the low-pass time
            constants of step 2 (s), > 0; inf holds nothing.
        roles: the wrist's ``WristRoles`` at the working pose (default
            ``wrist_roles(plant)``, at q = 0).
    """

    def __init__(self, plant, M_i, D_i, K_i, K_p, K_d, K_reac=1.0, control_period_s=1e-3,
                 axle_torque_time_constant_s=0.2, held_moment_time_constant_s=0.01,
                 roles=None):
        super().__init__()
        _, _, joints, sensor_frame = check_wrist_model(plant)
        # The pointing joints yield to the moment in the disc plane and hold the rest; the
        # axle joint holds the axle torque's mean (step 2).
        self._pointing = (wrist_roles(plant) if roles is None else roles).pointing_mask
        x, y, z = plant.GetFrameByName(TCP_FRAME).CalcPose(
            plant.CreateDefaultContext(), sensor_frame).translation()
        # m_Tcp = m_So - p_SoTcp x f: the cross product as a matrix, p_SoTcp in S.
        self._p_S_tcp_cross = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
        self._M = vector(M_i, "M_i", _N, unit="kg m^2")
        self._D = vector(D_i, "D_i", _N, allow_zero=True, unit="N m s/rad")
        self._K = vector(K_i, "K_i", _N, unit="N m/rad")
        self._K_p = vector(K_p, "K_p", _N, allow_zero=True, unit="1/s^2")
        self._K_d = vector(K_d, "K_d", _N, allow_zero=True, unit="1/s")
        self._K_reac = vector(K_reac, "K_reac", _N, allow_zero=True)
        self._h = h = number(control_period_s, "control_period_s", above=0.0, unit="s")
        lags = []
        for name, T in (("held_moment_time_constant_s", held_moment_time_constant_s),
                        ("axle_torque_time_constant_s", axle_torque_time_constant_s)):
            T = number(T, name, above=0.0, allow_inf=True, unit="s")
            lags.append(-math.expm1(-h / T))  # exact first-order low-pass step
        # The axle joint low-passes the axle torque, the pointing joints the moments they hold.
        self._held_lag = np.where(self._pointing, lags[0], lags[1])

        # Effort limits of the wrist actuators (inf where a joint has none).
        self._effort_limit = np.full(_N, np.inf)
        for index in plant.GetJointActuatorIndices():
            actuator = plant.get_joint_actuator(index)
            for i, joint in enumerate(joints):
                if actuator.joint().index() == joint.index():
                    self._effort_limit[i] = actuator.effort_limit()

        self._A_d, self._B_d = admittance_zoh(self._M, self._D, self._K, h)
        self._A_d_q, self._A_d_qdot = self._A_d[:, :_N].copy(), self._A_d[:, _N:].copy()
        self._gains = np.array([self._D, self._K, self._M, self._K_p, self._K_d])

        self._state_port = self.DeclareAbstractInputPort(
            "arm_state", AbstractValue.Make(ArmState(np.zeros(6), np.zeros(6))))
        self._wrench_port = self.DeclareVectorInputPort(name="wrench", size=6)
        self._q_cmd_port = self.DeclareVectorInputPort(name="q_cmd", size=_N)

        self._q_ref_index = self.DeclareDiscreteState(_N)
        self._qdot_ref_index = self.DeclareDiscreteState(_N)
        self._tau_index = self.DeclareDiscreteState(_N)
        self._tau_reac_index = self.DeclareDiscreteState(_N)
        self._held_index = self.DeclareDiscreteState(_N)  # low-passed held torques
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=h, offset_sec=0.0, update=self._update
        )

        self._tau_port = self.DeclareStateOutputPort("tau", self._tau_index)
        self._q_ref_port = self.DeclareStateOutputPort("q_ref", self._q_ref_index)
        self._tau_reac_port = self.DeclareStateOutputPort("tau_reac", self._tau_reac_index)

    @property
    def control_period_s(self):
        """The control period h (s)."""
        return self._h

    @property
    def effort_limit(self):
        """The wrist actuators' effort limits (N m), joints 4-6 (a copy)."""
        return self._effort_limit.copy()

    def _update(self, context, discrete_state):
        arm = self._state_port.Eval(context)
        if not arm.finite:
            return  # hold tau, the admittance state and tau_reac (discrete state unchanged)
        state = discrete_state.get_mutable_value  # (the state as it is, written in place)
        _admittance(
            arm.terms, self._wrench_port.Eval(context), self._q_cmd_port.Eval(context),
            state(self._q_ref_index), state(self._qdot_ref_index), state(self._tau_index),
            state(self._tau_reac_index), state(self._held_index), self._pointing,
            self._p_S_tcp_cross, self._held_lag, self._K_reac, self._A_d_q, self._A_d_qdot,
            self._B_d, self._gains, self._effort_limit)


@kernel
def _admittance(a, wrench, q_cmd, q_ref, qdot_ref, tau, tau_reac, held, pointing,
                p_S_tcp_cross, held_lag, K_reac, A_d_q, A_d_qdot, B_d, gains, limit):
    """Steps 1-6 of the class's docstring from the ArmState's ``terms`` a: q_ref, qdot_ref,
    tau, tau_reac and held (the state) at the next sample, written in place; all left as
    they are (the update holds) on a non-finite wrench, q_cmd or torque. gains: the rows D,
    K, M, K_p, K_d (3 each)."""
    for k in range(6):
        if not np.isfinite(wrench[k]):
            return
    for k in range(_N):
        if not np.isfinite(q_cmd[k]):
            return
    J_WS, R_WS = arm_terms.J_WS(a), arm_terms.R_WS(a)
    q, v, H = arm_terms.q(a), arm_terms.v(a), arm_terms.H(a)
    Cv, tau_g = arm_terms.Cv(a), arm_terms.tau_g(a)
    D, K, M, K_p, K_d = gains[0], gains[1], gains[2], gains[3], gains[4]
    t_S, f_S = wrench[:3], wrench[3:]
    t_W, f_W = R_WS @ t_S, R_WS @ f_S
    # 1. tau_reac = J_w^T F_Se_W (the wrench at So, in W). What each joint yields to, and
    # what it holds (adds to its torque) instead: the pointing joints yield to the contact's
    # moment about the disc centre in the disc plane (the pressure off centre: yielding to
    # it lays the disc flat) and hold the rest; the axle joint yields to the axle torque's
    # fluctuations (the shock absorber of Fig. 16) and holds its low-passed mean. What is
    # held is fed forward low-passed: against a stiff wall the joint torque comes straight
    # back in the reading, and at full bandwidth it would close a loop of gain 1.
    m_tcp_S = t_S - p_S_tcp_cross @ f_S
    m_plane_W = R_WS[:, 1] * m_tcp_S[1] + R_WS[:, 2] * m_tcp_S[2]
    m_axle_W = R_WS[:, 0] * t_S[0]
    reac, hold, tau_ext = np.empty(_N), np.empty(_N), np.empty(_N)
    for k in range(_N):
        j = 3 + k  # J_w: the sensor frame's Jacobian, [angular; translational], joints 4-6
        reac[k] = (J_WS[0, j] * t_W[0] + J_WS[1, j] * t_W[1] + J_WS[2, j] * t_W[2]
                   + J_WS[3, j] * f_W[0] + J_WS[4, j] * f_W[1] + J_WS[5, j] * f_W[2])
        tau_cop = J_WS[0, j] * m_plane_W[0] + J_WS[1, j] * m_plane_W[1] \
            + J_WS[2, j] * m_plane_W[2]
        tau_axle = J_WS[0, j] * m_axle_W[0] + J_WS[1, j] * m_axle_W[1] \
            + J_WS[2, j] * m_axle_W[2]
        target = reac[k] - tau_cop if pointing[k] else tau_axle
        hold[k] = held[k] + held_lag[k] * (target - held[k])
        tau_ext[k] = K_reac[k] * (tau_cop if pointing[k] else reac[k] - hold[k])  # 2. (15)
    x_next = np.empty(2 * _N)
    for k in range(2 * _N):  # 3. eqs. (16)-(17), exact ZOH step: x = (q_ref, qdot_ref)
        x_q, x_qdot, x_tau = 0.0, 0.0, 0.0
        for m in range(_N):
            x_q += A_d_q[k, m] * q_ref[m]
            x_qdot += A_d_qdot[k, m] * qdot_ref[m]
            x_tau += B_d[k, m] * tau_ext[m]
        x_next[k] = x_q + x_qdot + x_tau
    qddot_wrist_ref, torque = np.empty(_N), np.empty(_N)
    for k in range(_N):
        qr, qdr = x_next[k], x_next[_N + k]
        qddot_ref = (tau_ext[k] - D[k] * qdr - K[k] * qr) / M[k]
        # 4. eq. (19), signs consistent with tau_ext = the environment's torque on the joints
        qddot_wrist_ref[k] = (qddot_ref + K_p[k] * (q_cmd[k] + qr - q[3 + k])
                              + K_d[k] * (qdr - v[3 + k]))
    for k in range(_N):
        # 5. eq. (20) plus the model's gravity and velocity-product torques
        torque[k] = (H[3 + k, 3] * qddot_wrist_ref[0] + H[3 + k, 4] * qddot_wrist_ref[1]
                     + H[3 + k, 5] * qddot_wrist_ref[2] + (Cv[3 + k] - tau_g[3 + k])
                     - hold[k])
        if not np.isfinite(torque[k]):  # (x_next is finite where tau is)
            return
    for k in range(_N):
        q_ref[k], qdot_ref[k] = x_next[k], x_next[_N + k]
        tau[k] = min(max(torque[k], -limit[k]), limit[k])  # 6. actuator saturation
        tau_reac[k], held[k] = reac[k], hold[k]


__all__ = ["WristAdmittance"]
