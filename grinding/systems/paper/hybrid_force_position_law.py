"""Operational-space hybrid force/position law for joints 1-3 (paper Fig. 2; eqs. 1-6)."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from grinding.compiled import kernel
from grinding.model.robot import joint_limits
from grinding.model import arm_terms
from grinding.model.arm_state import ArmState, ArmStateEvaluator
from grinding.systems.arguments import number

_N = 3  # operational-space dimension, joints 1-3 (paper, Sec. II-A: n = 3)
_NUM_JOINTS = 6  # measured_state covers the arm's six joints, base to flange


class HybridForcePositionLaw(LeafSystem):
    r"""Hybrid force/position control in operational space, eqs. (1)-(6) of Mohy El
    Dine et al. (ROBIO 2017), Sec. II-A, with the printed equations' typos corrected,
    and a damping term on the force-controlled axis (our addition).

    .. pydrake_system::

        name: HybridForcePositionLaw
        input_ports:
        - arm_state
        - alpha_v
        - f_cmd
        - s_f
        - s_v
        output_ports:
        - tau

    Ports (W world frame, z up; T the frame ``tcp`` of the model, origin Tcp at the
    disc face centre, +x_T along the disc axis):

    - ``arm_state`` (abstract ``ArmState``): the controller's model of the arm at the
      encoders' reading (``ArmModel``): H, C v, tau_g, the pose, velocity, Jacobian and
      bias acceleration of Tcp, computed once per reading for every model-based block.
    - ``alpha_v`` (3, m/s^2): acceleration command for Tcp, expressed in W (eq. 8).
    - ``f_cmd`` (1, N): force command F_cmd along n (eq. 7), positive = push into the
      wall.
    - ``s_f``, ``s_v`` (1 each): the selection elements of the force-controlled
      direction (eqs. 10-11), normally in [0, 1]; used as given.
    - ``tau`` (3, N m): torques of joints 1-3 (eq. 6), a zero-order hold
      updated every ``control_period_s`` (and once at initialization), saturated at
      the effort limits of the model's actuators. Joints 4-6 are the wrist
      admittance's (Fig. 3).

    **Operational point** is the tool centre point Tcp (not the wrist centre): the
    trajectory, the position loop and the force all refer to the disc face centre.

    **Force direction.** n = x_T expressed in W at the measured configuration. The
    wrist admittance keeps the disc normal to the wall, so x_T is the controller's
    estimate of the wall normal (the controller never sees the wall's pose). The
    paper's diagonal selection matrices are generalised to W:

    .. math::

        S_f = s_f\, n n^T, \qquad S_v = (I - n n^T) + s_v\, n n^T,

    i.e. the directions tangent to the wall are always position controlled.

    **The 3x3 model** (the paper's n = 3). With v_a = v_1..3:
    J_a = the translational Jacobian of Tcp in W with respect to v_a (3x3) and
    H_a = H(q)[0:3, 0:3], the inertia of the arm with the wrist joints locked. The
    wrist is servoed by its own admittance controller: its velocity enters through
    the full bias terms below, while its accelerations (J_w vdot_w in the Tcp
    acceleration, H_aw vdot_w in the torques) are left out and act as a disturbance
    the position and force loops reject. Then

    .. math::

        \Lambda &= (J_a H_a^{-1} J_a^T)^{-1}                          &(2) \\
        \mu &= J_a^{-T} \big[(C(q,v) v)_{1..3} + (D v)_{1..3}\big]
               - \Lambda\, \dot J v                                    &(3, 4) \\
        \eta &= J_a^{-T} g_{1..3}(q), \quad g = -\tau_g                &(5) \\
        h_c &= \Lambda S_v \alpha_v + s_f F_{cmd}\, n
               - s_f \Lambda K_{Dn}\, n n^T v_{Tcp} + \mu + \eta       &(1) \\
        \tau_{1..3} &= J_a^T h_c                                       &(6)

    C v is the model's Coriolis/centripetal term at the full measured (q, v)
    (``CalcBiasTerm``), D v the model's (URDF) viscous joint damping of joints 1-3:
    the paper's "friction" term in eq. (4), part of the model like the rest.
    Jdot v is the full bias acceleration of Tcp (``CalcBiasTranslationalAcceleration``,
    wrist velocities included), tau_g from ``CalcGravityGeneralizedForces``. With the
    wrist locked the closed loop gives a_Tcp = S_v alpha_v in the position-controlled
    directions (tests check this on a SAP plant). J_a is square, so eq. (2) is computed
    as Lambda = J_a^-T H_a J_a^-1 and every J_a^-T in eqs. (3)-(5) from the one inverse.

    **Added normal damping** (our addition): once s_f reaches 1 nothing in eq. (1)
    damps the motion along n. The term -s_f Lambda K_Dn (n n^T v_Tcp) commands a
    deceleration K_Dn v_n along n, faded in with s_f. ``K_Dn`` (1/s) >= 0; 0 recovers
    the paper's law. v_Tcp = J v with the full measured v.

    **Robustness.** If any input is non-finite, J_a is (near-)singular (its Frobenius
    condition number ||J_a|| ||J_a^-1||, between the 2-norm one and 3 times it, above
    ``max_jacobian_condition``) or the result is non-finite, the update holds the previous
    ``tau`` (zero before the first good update), so a NaN never reaches the joints.

    Constructor arguments:

    - ``plant``: the controller's model, a finalized MultibodyPlant holding the arm
      (``grinding.model.robot.make_arm_model()``), with actuators on joints 1-3: their
      effort limits and viscous damping are read from it.
    - ``K_Dn`` (1/s, >= 0): normal damping gain; 0 (default) is the paper's law.
    - ``control_period_s`` (s, > 0): the update period of the zero-order hold.
    - ``max_jacobian_condition`` (> 1): the condition number of J_a above which the
      update holds. The default 1e3 is reached within ~6 mrad of the stretched
      elbow (q_3 = -pi/2); the working configurations have ~3-4.
    """

    def __init__(self, plant, K_Dn=0.0, control_period_s=1e-3, max_jacobian_condition=1e3):
        super().__init__()
        self._K_Dn = number(K_Dn, "K_Dn", minimum=0.0, unit="1/s")
        self._period = number(control_period_s, "control_period_s", above=0.0, unit="s")
        self._max_cond = number(max_jacobian_condition, "max_jacobian_condition", above=1.0)
        self._model = ArmStateEvaluator(plant)
        # Joints 1-3 by name: the first three of the arm's chain (ArmState's order).
        arm_joints = self._model.joint_names[:_N]
        joints = [plant.GetJointByName(name) for name in arm_joints]
        self._damping = np.array([j.default_damping_vector()[0] for j in joints])
        self._effort_limit = joint_limits(plant, arm_joints)["effort"]
        # The kernel's constants: [damping (3), effort limit (3), K_Dn, max condition].
        self._constants = np.r_[self._damping, self._effort_limit, self._K_Dn, self._max_cond]

        self._state_port = self.DeclareAbstractInputPort(
            "arm_state", AbstractValue.Make(ArmState(np.zeros(_NUM_JOINTS),
                                                     np.zeros(_NUM_JOINTS))))
        self._alpha_v_port = self.DeclareVectorInputPort(name="alpha_v", size=_N)
        self._f_cmd_port = self.DeclareVectorInputPort(name="f_cmd", size=1)
        self._s_f_port = self.DeclareVectorInputPort(name="s_f", size=1)
        self._s_v_port = self.DeclareVectorInputPort(name="s_v", size=1)

        self._tau_state = self.DeclareDiscreteState(_N)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._period, offset_sec=0.0, update=self._update
        )
        self.DeclareInitializationDiscreteUpdateEvent(update=self._update)
        self._tau_port = self.DeclareStateOutputPort(name="tau", state_index=self._tau_state)

    @property
    def K_Dn(self):
        """The normal damping gain K_Dn (1/s)."""
        return self._K_Dn

    @property
    def control_period_s(self):
        """The update period of ``tau`` (s)."""
        return self._period

    @property
    def effort_limit(self):
        """The saturation of ``tau`` (N m, joints 1-3), from the model's actuators; a copy."""
        return self._effort_limit.copy()

    def operational_inertia(self, q):
        """Lambda(q) of eq. (2) (kg, 3x3, at Tcp in W) for the arm's joints q (rad).

        A diagnostic on a fresh model context (no state kept); the same computation as
        the control update.
        """
        q = np.asarray(q, dtype=float)
        if q.shape != (_NUM_JOINTS,):
            raise ValueError(f"q must have shape ({_NUM_JOINTS},), got {q.shape}")
        state = self._model.evaluate(q, np.zeros(_NUM_JOINTS))
        return _operational_inertia(_inverse(state.J_WT)[0], state.H)

    def _update(self, context, discrete_state):
        arm = self._state_port.Eval(context)
        if arm.finite:  # else hold the previous torque (the discrete state as it was)
            _law(arm.terms, self._alpha_v_port.Eval(context), self._f_cmd_port.Eval(context),
                 self._s_f_port.Eval(context), self._s_v_port.Eval(context), self._constants,
                 discrete_state.get_mutable_value(self._tau_state))


@kernel
def _inverse(J_WT):
    """(J_a^-1, its Frobenius condition number) of J_a = J_WT[:, :3]: the adjugate over the
    determinant; (NaN, inf) when J_a is singular."""
    (a, b, c), (d, e, f), (g, h, i) = J_WT[0, :3], J_WT[1, :3], J_WT[2, :3]
    A, B, C = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * A + b * B + c * C
    if det == 0.0 or not np.isfinite(det):
        return np.full((3, 3), np.nan), np.inf
    J_inv = np.array([[A, c * h - b * i, b * f - c * e],
                      [B, a * i - c * g, c * d - a * f],
                      [C, b * g - a * h, a * e - b * d]]) / det
    J_a = J_WT[:, :3]
    return J_inv, np.sqrt(np.sum(J_a * J_a) * np.sum(J_inv * J_inv))


@kernel
def _operational_inertia(J_inv, H):
    """Lambda of eq. (2), corrected: (J_a H_a^-1 J_a^T)^-1 = J_a^-T H_a J_a^-1 (J_a square),
    H_a = H[:3, :3], symmetrized."""
    L = np.empty((3, 3))
    for r in range(3):
        for k in range(3):
            x = 0.0
            for m in range(3):
                x += J_inv[m, r] * (H[m, 0] * J_inv[0, k] + H[m, 1] * J_inv[1, k]
                                    + H[m, 2] * J_inv[2, k])
            L[r, k] = x
    return 0.5 * (L + L.T)


@kernel
def _law(a, alpha_v, f_cmd, s_f, s_v, constants, tau):
    """Writes into ``tau`` eq. (6) saturated at the effort limits, from the ArmState's
    ``terms`` a and the inputs; leaves it as it is (the update holds) on a non-finite
    input or result, or J_a singular or worse conditioned than the maximum (the class's
    docstring). constants: [damping (3), effort limit (3), K_Dn, max condition]."""
    f_cmd, s_f, s_v = f_cmd[0], s_f[0], s_v[0]
    if not (np.isfinite(f_cmd) and np.isfinite(s_f) and np.isfinite(s_v)):
        return
    for k in range(3):
        if not np.isfinite(alpha_v[k]):
            return
    J_WT, v = arm_terms.J_WT(a), arm_terms.v(a)
    J_inv, condition = _inverse(J_WT)
    if not condition <= constants[7]:
        return
    Lambda = _operational_inertia(J_inv, arm_terms.H(a))
    n, v_WT, Jdot_v = arm_terms.R_WT(a)[:, 0], arm_terms.v_WT(a), arm_terms.Jdot_v_WT(a)
    Cv, tau_g = arm_terms.Cv(a), arm_terms.tau_g(a)
    n_alpha = n[0] * alpha_v[0] + n[1] * alpha_v[1] + n[2] * alpha_v[2]
    n_v = n[0] * v_WT[0] + n[1] * v_WT[1] + n[2] * v_WT[2]
    # S_v alpha_v = alpha_v + (s_v - 1) (n . alpha_v) n; the damping along n (our addition)
    scale = (s_v - 1.0) * n_alpha - s_f * constants[6] * n_v
    # mu and eta (eqs. 3-5) together: J_a^-T (C v + D v - tau_g) - Lambda Jdot v
    w0 = Cv[0] + constants[0] * v[0] - tau_g[0]
    w1 = Cv[1] + constants[1] * v[1] - tau_g[1]
    w2 = Cv[2] + constants[2] * v[2] - tau_g[2]
    h_c = np.empty(3)
    for r in range(3):
        mu_eta = (J_inv[0, r] * w0 + J_inv[1, r] * w1 + J_inv[2, r] * w2
                  - (Lambda[r, 0] * Jdot_v[0] + Lambda[r, 1] * Jdot_v[1]
                     + Lambda[r, 2] * Jdot_v[2]))
        h_c[r] = (Lambda[r, 0] * (alpha_v[0] + scale * n[0])
                  + Lambda[r, 1] * (alpha_v[1] + scale * n[1])
                  + Lambda[r, 2] * (alpha_v[2] + scale * n[2])
                  + s_f * f_cmd * n[r] + mu_eta)  # eq. (1)
    result = np.empty(3)
    for r in range(3):
        result[r] = J_WT[0, r] * h_c[0] + J_WT[1, r] * h_c[1] + J_WT[2, r] * h_c[2]  # eq. (6)
        if not np.isfinite(result[r]):  # (h_c is finite where tau is: J_a is regular)
            return
    for r in range(3):
        tau[r] = min(max(result[r], -constants[3 + r]), constants[3 + r])


__all__ = ["HybridForcePositionLaw"]
