"""Joint-space admittance of the wrist, joints 4-6 (paper Sec. II-D, Fig. 3, eqs. 15-20)."""

import math

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import DiscreteTimeApproximation
from pydrake.systems.framework import LeafSystem
from pydrake.systems.primitives import LinearSystem

from grinding.plant.arm import TCP_FRAME
from grinding.systems.arm_model import (check_wrist_model, declare_model_context_cache,
                                        joint_state_indices)

_N = 3  # joints 4, 5, 6


def _per_joint(value, name, *, allow_zero):
    """A gain given as a scalar or a length-3 vector, as a (3,) float array.

    Raises ValueError naming the argument unless every entry is finite and > 0 (or >= 0
    when ``allow_zero``).
    """
    bound = ">= 0" if allow_zero else "> 0"
    try:
        gain = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(
            f"{name} must be a scalar or a length-3 vector, each entry finite and {bound}; "
            f"got {value!r}"
        ) from None
    if gain.ndim == 0:
        gain = np.full(_N, float(gain))
    if gain.shape != (_N,):
        raise ValueError(
            f"{name} must be a scalar or a length-3 vector (joints 4-6); got shape {gain.shape}"
        )
    ok = gain >= 0.0 if allow_zero else gain > 0.0
    if not np.all(np.isfinite(gain)) or not np.all(ok):
        raise ValueError(f"{name} must be finite and {bound} on every joint; got {gain.tolist()}")
    return gain


def admittance_gains(omega_i, zeta_i, M_i):
    """(M_i, D_i, K_i) of eq. (18) for a natural frequency and damping ratio.

    ``K_i = M_i omega_i^2`` and ``D_i = 2 zeta_i sqrt(M_i K_i) = 2 zeta_i M_i omega_i``, with
    ``omega_i`` in rad/s (> 0), ``zeta_i`` dimensionless (>= 0) and ``M_i`` in kg m^2 (> 0);
    D_i in N m s/rad, K_i in N m/rad. Scalars give floats; vectors broadcast to arrays.
    """
    values = {}
    for name, value, allow_zero in (
        ("omega_i", omega_i, False), ("zeta_i", zeta_i, True), ("M_i", M_i, False)
    ):
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be a number or an array of numbers, got {value!r}")
        ok = arr >= 0.0 if allow_zero else arr > 0.0
        if not np.all(np.isfinite(arr)) or not np.all(ok):
            bound = ">= 0" if allow_zero else "> 0"
            raise ValueError(f"{name} must be finite and {bound}, got {value!r}")
        values[name] = arr
    omega, zeta, M = np.broadcast_arrays(values["omega_i"], values["zeta_i"], values["M_i"])
    K = M * omega**2
    D = 2.0 * zeta * np.sqrt(M * K)
    if M.ndim == 0:
        return float(M), float(D), float(K)
    return M.copy(), D, K


class WristAdmittance(LeafSystem):
    r"""Admittance control of the wrist joints 4-6, eqs. (15)-(20) of Mohy El Dine et al.

    .. pydrake_system::

        name: WristAdmittance
        input_ports:
        - measured_state
        - wrench
        - q_cmd
        output_ports:
        - tau
        - q_ref
        - tau_reac

    **Ports.**

    - ``measured_state`` (12): the encoders, [q (rad); v (rad/s)] in the plant's order
      (joints 1..6).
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
    H, C v, tau_g from the controller's model ``plant`` (a scratch context in a cache entry):

    1. Reaction torques. The sensor wrench is mapped to the world,
       F_Se_W = [R_WS t_S; R_WS f_S], applied at So, and projected on the wrist joints,
       ``tau_reac = J_w^T F_Se_W``, where J_w (6x3) is the spatial velocity Jacobian of
       the frame S at So (in W) with respect to v_4..v_6. tau_reac is thus the torque the
       environment exerts on each wrist joint (virtual work; positive = it pushes the joint
       towards positive angles).
    2. Eq. (15): ``tau_ext = K_reac tau_reac``.
    3. Eqs. (16)-(17) (corrected, DESIGN.md section 2), per joint:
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
       (qdot_cmd = 0). The paper prints ``-qddot_ref``, ``-q_ref``, ``-qdot_ref`` because its
       tau_reac is the wrist's reaction on the environment, the negative of ours; with
       tau_ext the environment's torque on the joints, the compliant target is
       q_cmd + q_ref: the wrist yields in the direction it is pushed, by tau_ext / K_i in
       steady state.
    5. Eq. (20): ``tau = I_wrist qddot_wrist_ref + (C(q, v) v - tau_g(q))[3:6]``, with
       ``I_wrist = H(q)[3:6, 3:6]``. The bias term is **our addition**: it compensates the
       wrist's gravity and velocity-product torques from the model (``CalcBiasTerm``,
       ``CalcGravityGeneralizedForces``), so the 5 kg tool does not sag. Inertial coupling
       to the arm's accelerations (H[3:6, 0:3] qddot_arm) and joint friction/damping are not
       compensated; the PD terms absorb them.
    6. ``tau`` is clipped to the wrist actuators' effort limits (from ``plant``).

    **Missing data.** If any input entry is non-finite (NaN, inf), or the computed torque is,
    the update holds everything: the previous tau, admittance state and tau_reac. tau is
    therefore never NaN (it starts at 0 before the first update).

    Args:
        plant: the controller's finalized model of the arm (``make_arm_model()``); must hold
            joints 4-6 and the tool body, and is only read (a scratch context is kept in the
            system's context).
        M_i: admittance inertia (kg m^2), > 0; scalar or per joint (length 3).
        D_i: admittance damping (N m s/rad), >= 0; scalar or per joint.
        K_i: admittance stiffness (N m/rad), > 0; scalar or per joint. See
            :func:`admittance_gains` (eq. 18).
        K_p: position gain of eq. (19) (1/s^2), >= 0; scalar or per joint.
        K_d: velocity gain of eq. (19) (1/s), >= 0; scalar or per joint.
        K_reac: eq. (15) gain (dimensionless), >= 0; scalar or per joint.
        control_period_s: the control period h (s), > 0.
    """

    def __init__(self, plant, M_i, D_i, K_i, K_p, K_d, K_reac=1.0, control_period_s=1e-3,
                 axle_torque_time_constant_s=0.2):
        super().__init__()
        self._wrist_q, self._wrist_v, joints, self._sensor_frame = check_wrist_model(plant)
        self._p_S_tcp = plant.GetFrameByName(TCP_FRAME).CalcPose(
            plant.CreateDefaultContext(), self._sensor_frame).translation().copy()
        self._plant = plant
        self._M = _per_joint(M_i, "M_i", allow_zero=False)
        self._D = _per_joint(D_i, "D_i", allow_zero=True)
        self._K = _per_joint(K_i, "K_i", allow_zero=False)
        self._K_p = _per_joint(K_p, "K_p", allow_zero=True)
        self._K_d = _per_joint(K_d, "K_d", allow_zero=True)
        self._K_reac = _per_joint(K_reac, "K_reac", allow_zero=True)
        try:
            h = float(control_period_s)
        except (TypeError, ValueError):
            h = math.nan
        if not (math.isfinite(h) and h > 0.0):
            raise ValueError(
                f"control_period_s must be a finite period > 0 s, got {control_period_s!r}"
            )
        self._h = h
        T = float(axle_torque_time_constant_s)
        if not T > 0.0:
            raise ValueError("axle_torque_time_constant_s must be a time > 0 s (inf: joint 4 "
                             f"yields to all of it), got {axle_torque_time_constant_s!r}")
        self._axle_lag = -math.expm1(-h / T)  # exact first-order low-pass step (0 for inf)

        # Effort limits of the wrist actuators (inf where a joint has none).
        self._effort_limit = np.full(_N, np.inf)
        for index in plant.GetJointActuatorIndices():
            actuator = plant.get_joint_actuator(index)
            for i, joint in enumerate(joints):
                if actuator.joint().index() == joint.index():
                    self._effort_limit[i] = actuator.effort_limit()

        # Exact zero-order-hold discretization of eqs. (16)-(17); state (q_ref(3), qdot_ref(3)).
        A = np.block([[np.zeros((_N, _N)), np.eye(_N)],
                      [-np.diag(self._K / self._M), -np.diag(self._D / self._M)]])
        B = np.vstack([np.zeros((_N, _N)), np.diag(1.0 / self._M)])
        discrete = DiscreteTimeApproximation(
            LinearSystem(A, B, np.zeros((0, 2 * _N)), np.zeros((0, _N))), h
        )
        self._A_d = np.array(discrete.A())
        self._B_d = np.array(discrete.B())

        nx = plant.num_positions() + plant.num_velocities()
        self._nq = plant.num_positions()
        self._state_port = self.DeclareVectorInputPort(name="measured_state", size=nx)
        self._wrench_port = self.DeclareVectorInputPort(name="wrench", size=6)
        self._q_cmd_port = self.DeclareVectorInputPort(name="q_cmd", size=_N)
        self._model_cache = declare_model_context_cache(
            self, plant, self._state_port, *joint_state_indices(plant))

        self._admittance_index = self.DeclareDiscreteState(2 * _N)  # (q_ref, qdot_ref)
        self._tau_index = self.DeclareDiscreteState(_N)
        self._tau_reac_index = self.DeclareDiscreteState(_N)
        self._axle_mean_index = self.DeclareDiscreteState(_N)  # low-passed tau_axle
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=h, offset_sec=0.0, update=self._update
        )

        self._tau_port = self.DeclareStateOutputPort("tau", self._tau_index)
        self._q_ref_port = self.DeclareVectorOutputPort(
            name="q_ref", size=_N, calc=self._calc_q_ref,
            prerequisites_of_calc={self.discrete_state_ticket(self._admittance_index)},
        )
        self._tau_reac_port = self.DeclareStateOutputPort("tau_reac", self._tau_reac_index)

    @property
    def control_period_s(self):
        """The control period h (s)."""
        return self._h

    @property
    def effort_limit(self):
        """The wrist actuators' effort limits (N m), joints 4-6 (a copy)."""
        return self._effort_limit.copy()

    @property
    def zoh_matrices(self):
        """(A_d, B_d) of the admittance's exact zero-order-hold discretization (copies)."""
        return self._A_d.copy(), self._B_d.copy()

    def _calc_q_ref(self, context, output):
        output.SetFromVector(context.get_discrete_state(self._admittance_index).get_value()[:_N])

    def _update(self, context, discrete_state):
        x_meas = self._state_port.Eval(context)
        wrench = self._wrench_port.Eval(context)
        q_cmd = self._q_cmd_port.Eval(context)
        if not (np.all(np.isfinite(x_meas)) and np.all(np.isfinite(wrench))
                and np.all(np.isfinite(q_cmd))):
            return  # hold tau, the admittance state and tau_reac (discrete state unchanged)

        plant = self._plant
        plant_context = self._model_cache.Eval(context)
        w = self._wrist_v
        q_w = x_meas[:self._nq][self._wrist_q]
        v_w = x_meas[self._nq:][w]

        # 1. tau_reac = J_w^T F_Se_W (wrench applied at So, expressed in W).
        R_WS = plant.CalcRelativeTransform(
            plant_context, plant.world_frame(), self._sensor_frame).rotation().matrix()
        F_Se_W = np.concatenate([R_WS @ wrench[:3], R_WS @ wrench[3:]])
        J = plant.CalcJacobianSpatialVelocity(
            plant_context, JacobianWrtVariable.kV, self._sensor_frame, np.zeros(3),
            plant.world_frame(), plant.world_frame())
        tau_reac = J[:, w].T @ F_Se_W
        # What each joint yields to, and what it holds (adds to its torque) instead:
        # joints 5-6 yield to the contact's moment about the disc centre in the disc plane
        # (the pressure off centre: yielding to it lays the disc flat and centres the
        # force) and hold the rest, the moments of friction at the 0.32 m lever and of the
        # grinding torque about the axle. Joint 4 yields to the axle torque's fluctuations
        # (the shock absorber of Fig. 16) and holds its low-passed mean.
        m_tcp_S = wrench[:3] - np.cross(self._p_S_tcp, wrench[3:])
        tau_cop = J[:3, w].T @ (R_WS[:, 1:] @ m_tcp_S[1:])
        tau_axle = J[:, w].T @ np.concatenate([R_WS[:, 0] * wrench[0], np.zeros(3)])
        axle_mean = context.get_discrete_state(self._axle_mean_index).get_value()
        axle_mean = axle_mean + self._axle_lag * (tau_axle - axle_mean)
        held = np.where(_PITCH_YAW > 0, tau_reac - tau_cop, axle_mean)
        # 2. eq. (15)
        tau_ext = self._K_reac * (tau_reac - held)
        # 3. eqs. (16)-(17), exact ZOH step.
        x_adm = context.get_discrete_state(self._admittance_index).get_value()
        x_next = self._A_d @ x_adm + self._B_d @ tau_ext
        q_ref, qdot_ref = x_next[:_N], x_next[_N:]
        qddot_ref = (tau_ext - self._D * qdot_ref - self._K * q_ref) / self._M
        # 4. eq. (19), signs consistent with tau_ext = the environment's torque on the joints.
        qddot_wrist_ref = (qddot_ref + self._K_p * (q_cmd + q_ref - q_w)
                           + self._K_d * (qdot_ref - v_w))
        # 5. eq. (20) plus the model's gravity and velocity-product torques.
        H = plant.CalcMassMatrix(plant_context)
        bias = (plant.CalcBiasTerm(plant_context)
                - plant.CalcGravityGeneralizedForces(plant_context))
        tau = H[np.ix_(w, w)] @ qddot_wrist_ref + bias[w] - held
        if not np.all(np.isfinite(tau)) or not np.all(np.isfinite(x_next)):
            return  # hold
        # 6. actuator saturation
        tau = np.clip(tau, -self._effort_limit, self._effort_limit)

        discrete_state.get_mutable_vector(self._admittance_index).SetFromVector(x_next)
        discrete_state.get_mutable_vector(self._tau_index).SetFromVector(tau)
        discrete_state.get_mutable_vector(self._tau_reac_index).SetFromVector(tau_reac)
        discrete_state.get_mutable_vector(self._axle_mean_index).SetFromVector(axle_mean)


_PITCH_YAW = np.array([0.0, 1.0, 1.0])
"""Selects joints 5-6: the ones that hold, not absorb, the disc axle's torque."""

__all__ = ["WristAdmittance", "admittance_gains"]
