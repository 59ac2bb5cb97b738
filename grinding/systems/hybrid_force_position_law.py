"""Operational-space hybrid force/position law for joints 1-3 (paper Fig. 2; eqs. 1-6)."""

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem

from grinding.plant.arm import ARM_JOINTS, TCP_FRAME, joint_limits
from grinding.systems.arguments import number
from grinding.systems.arm_model import (
    declare_model_context_cache,
    joint_state_indices,
)

_N = 3  # operational-space dimension, joints 1-3 (paper, Sec. II-A: n = 3)
_NUM_JOINTS = 6  # measured_state covers joint_1 .. joint_6


class HybridForcePositionLaw(LeafSystem):
    r"""Hybrid force/position control in operational space, eqs. (1)-(6) of Mohy El
    Dine et al. (ROBIO 2017), Sec. II-A, in the corrected form of DESIGN.md section 2,
    with a damping term on the force-controlled axis (DESIGN.md 4b).

    .. pydrake_system::

        name: HybridForcePositionLaw
        input_ports:
        - measured_state
        - alpha_v
        - f_cmd
        - s_f
        - s_v
        output_ports:
        - tau
        - h_c

    Ports (W world frame, z up; T the frame ``tcp`` of the model, origin Tcp at the
    disc face centre, +x_T along the disc axis):

    - ``measured_state`` (12): [q (6, rad); v (6, rad/s)] of joint_1 .. joint_6 from
      the encoders.
    - ``alpha_v`` (3, m/s^2): acceleration command for Tcp, expressed in W (eq. 8).
    - ``f_cmd`` (1, N): force command F_cmd along n (eq. 7), positive = push into the
      wall.
    - ``s_f``, ``s_v`` (1 each): the selection elements of the force-controlled
      direction (eqs. 10-11), normally in [0, 1]; used as given.
    - ``tau`` (3, N m): torques of joint_1 .. joint_3 (eq. 6), a zero-order hold
      updated every ``control_period_s`` (and once at initialization), saturated at
      the effort limits of the model's actuators. Joints 4-6 are the wrist
      admittance's (Fig. 3).
    - ``h_c`` (3, N): the operational-space force h_c of eq. (1) on Tcp, expressed in
      W, as computed at the same update (before saturation), for logging.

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
    directions (tests check this on a SAP plant).

    **Added normal damping** (DESIGN.md 4b): once s_f reaches 1 nothing in eq. (1)
    damps the motion along n. The term -s_f Lambda K_Dn (n n^T v_Tcp) commands a
    deceleration K_Dn v_n along n, faded in with s_f. ``K_Dn`` (1/s) >= 0; 0 recovers
    the paper's law. v_Tcp = J v with the full measured v.

    **Robustness.** If any input is non-finite, J_a is (near-)singular (condition
    number above ``max_jacobian_condition``) or the result is non-finite, the update
    holds the previous ``tau`` and ``h_c`` (zero before the first good update), so a
    NaN never reaches the joints.

    Constructor arguments:

    - ``plant``: the controller's model, a finalized MultibodyPlant holding the arm
      (``grinding.plant.arm.make_arm_model()``), with actuators on joints 1-3. A
      scratch context of it lives in a cache entry of this system's context.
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
        q_index, v_index = joint_state_indices(plant)
        if not plant.HasFrameNamed(TCP_FRAME):
            raise ValueError(f"plant must hold the frame {TCP_FRAME!r} (grinding.plant.arm)")
        self._plant = plant
        self._tcp = plant.GetFrameByName(TCP_FRAME)
        self._q_index = q_index
        self._va = v_index[:_N]  # joint_1 .. joint_3 in the model's v
        joints = [plant.GetJointByName(name) for name in ARM_JOINTS]
        self._damping = np.array([j.default_damping_vector()[0] for j in joints])
        self._effort_limit = joint_limits(plant, ARM_JOINTS)["effort"]

        self._state_port = self.DeclareVectorInputPort(
            name="measured_state", size=2 * _NUM_JOINTS
        )
        self._alpha_v_port = self.DeclareVectorInputPort(name="alpha_v", size=_N)
        self._f_cmd_port = self.DeclareVectorInputPort(name="f_cmd", size=1)
        self._s_f_port = self.DeclareVectorInputPort(name="s_f", size=1)
        self._s_v_port = self.DeclareVectorInputPort(name="s_v", size=1)
        self._model_context = declare_model_context_cache(
            self, plant, self._state_port, q_index, v_index
        )

        self._tau_state = self.DeclareDiscreteState(_N)
        self._h_c_state = self.DeclareDiscreteState(_N)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._period, offset_sec=0.0, update=self._update
        )
        self.DeclareInitializationDiscreteUpdateEvent(update=self._update)
        self._tau_port = self.DeclareStateOutputPort(name="tau", state_index=self._tau_state)
        self._h_c_port = self.DeclareStateOutputPort(name="h_c", state_index=self._h_c_state)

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
        """Lambda(q) of eq. (2) (kg, 3x3, at Tcp in W) for q = joint_1 .. joint_6 (rad).

        A diagnostic on a fresh model context (no state kept); the same computation as
        the control update.
        """
        q = np.asarray(q, dtype=float)
        if q.shape != (_NUM_JOINTS,):
            raise ValueError(f"q must have shape ({_NUM_JOINTS},), got {q.shape}")
        plant_context = self._plant.CreateDefaultContext()
        q_full = self._plant.GetPositions(plant_context).copy()
        q_full[self._q_index] = q
        self._plant.SetPositions(plant_context, q_full)
        J_a = self._jacobian(plant_context)[:, self._va]
        H_a = self._plant.CalcMassMatrix(plant_context)[np.ix_(self._va, self._va)]
        return self._lambda(J_a, H_a)

    def _jacobian(self, plant_context):
        world = self._plant.world_frame()
        return self._plant.CalcJacobianTranslationalVelocity(
            plant_context, JacobianWrtVariable.kV, self._tcp, np.zeros(3), world, world
        )

    @staticmethod
    def _lambda(J_a, H_a):
        # eq. (2), corrected: Lambda = (J_a H_a^-1 J_a^T)^-1
        Lambda = np.linalg.inv(J_a @ np.linalg.solve(H_a, J_a.T))
        return 0.5 * (Lambda + Lambda.T)

    def _calc_h_c(self, context):
        """Returns h_c (eq. 1) and tau (eq. 6, unsaturated), or None to hold."""
        x = self._state_port.Eval(context)
        alpha_v = self._alpha_v_port.Eval(context)
        f_cmd = self._f_cmd_port.Eval(context)[0]
        s_f = self._s_f_port.Eval(context)[0]
        s_v = self._s_v_port.Eval(context)[0]
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(alpha_v))
                and np.isfinite(f_cmd) and np.isfinite(s_f) and np.isfinite(s_v)):
            return None
        plant, va = self._plant, self._va
        plant_context = self._model_context.Eval(context)
        J = self._jacobian(plant_context)
        J_a = J[:, va]
        if not np.linalg.cond(J_a) <= self._max_cond:
            return None
        v = plant.GetVelocities(plant_context)
        H_a = plant.CalcMassMatrix(plant_context)[np.ix_(va, va)]
        Cv = plant.CalcBiasTerm(plant_context)[va]
        g = -plant.CalcGravityGeneralizedForces(plant_context)[va]
        Dv = self._damping * v[va]
        world = plant.world_frame()
        Jdot_v = plant.CalcBiasTranslationalAcceleration(
            plant_context, JacobianWrtVariable.kV, self._tcp, np.zeros((3, 1)), world, world
        )[:, 0]
        n = self._tcp.CalcPoseInWorld(plant_context).rotation().matrix()[:, 0]
        v_tcp = J @ v
        nnT = np.outer(n, n)
        S_v = (np.eye(_N) - nnT) + s_v * nnT
        try:
            Lambda = self._lambda(J_a, H_a)
            mu = np.linalg.solve(J_a.T, Cv + Dv) - Lambda @ Jdot_v  # eqs. (3)-(4)
            eta = np.linalg.solve(J_a.T, g)  # eq. (5)
        except np.linalg.LinAlgError:
            return None
        h_c = (Lambda @ (S_v @ alpha_v) + s_f * f_cmd * n
               - s_f * self._K_Dn * (Lambda @ (nnT @ v_tcp)) + mu + eta)  # eq. (1)
        tau = J_a.T @ h_c  # eq. (6)
        if not (np.all(np.isfinite(h_c)) and np.all(np.isfinite(tau))):
            return None
        return h_c, tau

    def _update(self, context, discrete_state):
        result = self._calc_h_c(context)
        if result is None:  # hold the previous torque and h_c
            tau = context.get_discrete_state(self._tau_state).get_value()
            h_c = context.get_discrete_state(self._h_c_state).get_value()
        else:
            h_c, tau = result
            tau = np.clip(tau, -self._effort_limit, self._effort_limit)
        discrete_state.get_mutable_vector(self._tau_state).SetFromVector(tau)
        discrete_state.get_mutable_vector(self._h_c_state).SetFromVector(h_c)


__all__ = ["HybridForcePositionLaw"]
