"""The arm's joint state from its encoders and its model: a Kalman observer of q and v."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from grinding.compiled import kernel
from grinding.model import arm_terms
from grinding.model.arm_state import ArmState
from grinding.model.estimation import observer_gain
from grinding.model.robot import NUM_JOINTS, arm_joints
from grinding.systems.arguments import number

_N = NUM_JOINTS


class JointStateObserver(LeafSystem):
    r"""The joint state [q; v] the controller computes with, from the encoders' quantized
    positions and noisy velocities and the arm's model driven by the torques the controller
    applied and the wrench the F/T sensor measures.

    .. pydrake_system::

        name: JointStateObserver
        input_ports:
        - measured_state
        - arm_state
        - tau
        - wrench
        output_ports:
        - state_estimate

    **Ports.** ``measured_state`` (12): the encoders, [q (rad); v (rad/s)], joint_1 ..
    joint_6. ``arm_state`` (abstract ``ArmState``): the model at this block's own estimate
    (``ArmModel`` reads ``state_estimate``): H, C v, tau_g, R_WS, J_WS. ``tau`` (6, N m): the
    joint torques the controller applies over the coming period (its ``actuation``).
    ``wrench`` (6): the F/T reading [torque (N m); force (N)] on the tool at So in S, with the
    tool's weight and inertia removed; NaN = a dropped sample. ``state_estimate`` (12): the
    estimate [q; v] at this period, never NaN once one reading was finite.

    **Model** (per joint, the arm's rigid-body dynamics at the estimate), over a period h::

        a = H^-1 (tau + J_S^T F_S,W + tau_g - C v - D v)
        q- = q + h v + h^2 a / 2,      v- = v + h a

    with F_S,W = [R_WS t_S; R_WS f_S] the environment's wrench at So in W (the contact and the
    grinding torque: the F/T sees every force on the tool but its weight and inertia), J_S
    the sensor frame's spatial Jacobian, D the model's joint damping; the last finite
    wrench's joint torques are held over a dropped sample. **Correction** with the encoders'
    z = (q_m, v_m), joint by joint, with the steady-state Kalman gain L of
    :func:`observer_gain`::

        (q, v) = (q-, v-) + L (z - (q-, v-))

    The output is that correction at the present reading (direct feedthrough from
    ``measured_state``: no sample of delay); the update predicts the next period from it.
    The noise figures are the encoders' data sheet's: q_m rounded to a count of
    ``position_resolution`` (sigma = count / sqrt(12)), v_m with ``velocity_noise_std``;
    ``acceleration_std`` is the model's error (the F/T reading is a period old, the contact's
    force changes within the period). Ideal encoders (both zero) pass through, L = I. A
    non-finite reading is no measurement: the prediction stands. Before the first finite
    reading the output is the reading.

    Arguments: ``plant`` the controller's model (joint damping read from it);
    ``position_resolution`` (rad, >= 0), ``velocity_noise_std`` (rad/s, >= 0),
    ``acceleration_std`` (rad/s^2, > 0), ``control_period_s`` (s, > 0).
    """

    def __init__(self, plant, position_resolution=0.0, velocity_noise_std=0.0,
                 acceleration_std=0.3, control_period_s=1e-3):
        super().__init__()
        self._h = number(control_period_s, "control_period_s", above=0.0, unit="s")
        resolution = number(position_resolution, "position_resolution", minimum=0.0,
                            unit="rad")
        velocity_std = number(velocity_noise_std, "velocity_noise_std", minimum=0.0,
                              unit="rad/s")
        acceleration = number(acceleration_std, "acceleration_std", above=0.0, unit="rad/s^2")
        self._gain, self._covariance = observer_gain(
            resolution / math.sqrt(12.0), velocity_std, acceleration, self._h)
        self._pass_through = bool(np.array_equal(self._gain, np.eye(2)))
        self._damping = np.array([j.default_damping_vector()[0] for j in arm_joints(plant)])

        self._measured_port = self.DeclareVectorInputPort(name="measured_state", size=2 * _N)
        self._arm_port = self.DeclareAbstractInputPort(
            "arm_state", AbstractValue.Make(ArmState(np.zeros(_N), np.zeros(_N))))
        self._tau_port = self.DeclareVectorInputPort(name="tau", size=_N)
        self._wrench_port = self.DeclareVectorInputPort(name="wrench", size=6)
        # [q- (6), v- (6), held external joint torques (6), predicted (0/1)]
        self._state = self.DeclareDiscreteState(3 * _N + 1)
        prerequisites = {self._measured_port.ticket()}
        if not self._pass_through:  # ideal encoders: no state to update, none read
            self.DeclarePeriodicDiscreteUpdateEvent(period_sec=self._h, offset_sec=0.0,
                                                    update=self._update)
            prerequisites.add(self.xd_ticket())
        self._output = self.DeclareVectorOutputPort(
            name="state_estimate", size=2 * _N, calc=self._calc,
            prerequisites_of_calc=prerequisites)

    @property
    def gain(self):
        """The Kalman gain L (2x2) of every joint (a copy)."""
        return self._gain.copy()

    @property
    def position_std(self):
        """rad: the standard deviation of each joint's position estimate (steady state)."""
        return math.sqrt(self._covariance[0, 0])

    @property
    def velocity_std(self):
        """rad/s: the standard deviation of each joint's velocity estimate (steady state)."""
        return math.sqrt(self._covariance[1, 1])

    def _calc(self, context, output):
        z = self._measured_port.Eval(context)
        if self._pass_through:
            output.SetFromVector(z)
        else:
            _correct(z, context.get_discrete_state(self._state).get_value(), self._gain,
                     output.get_mutable_value())

    def _update(self, context, discrete_state):
        arm = self._arm_port.Eval(context)
        if arm.finite:  # else hold: no prediction without a state
            _predict(self._output.Eval(context), arm.terms, self._tau_port.Eval(context),
                     self._wrench_port.Eval(context), self._damping, self._h,
                     discrete_state.get_mutable_value(self._state))


@kernel
def _correct(z, x, gain, out):
    """out = the estimate after the reading z = [q; v]: the prediction x[:12] corrected by
    the gain L (2x2, per joint); the reading itself before the first prediction, the
    prediction alone for a reading with a non-finite entry."""
    if x[-1] < 0.5:
        out[:] = z
        return
    if not np.isfinite(np.sum(z)):
        out[:] = x[:2 * _N]
        return
    for i in range(_N):
        e_q, e_v = z[i] - x[i], z[_N + i] - x[_N + i]
        out[i] = x[i] + gain[0, 0] * e_q + gain[0, 1] * e_v
        out[_N + i] = x[_N + i] + gain[1, 0] * e_q + gain[1, 1] * e_v


@kernel
def _predict(x, a, tau, wrench, damping, h, state):
    """The prediction for the next period, in place in ``state`` [q- (6), v- (6), held
    external joint torques (6), predicted (0/1)]: the model's acceleration H^-1 (tau +
    tau_ext + tau_g - C v - D v) at the estimate x, with tau_ext = J_WS^T [R_WS t; R_WS f]
    of the wrench (the last one's for a dropped sample); held on a non-finite estimate or
    torque."""
    if not (np.isfinite(np.sum(x)) and np.isfinite(np.sum(tau))):
        return
    tau_ext = state[2 * _N:3 * _N].copy()  # a dropped sample: the last one's
    if np.isfinite(np.sum(wrench)):
        R_WS, J_WS = arm_terms.R_WS(a), arm_terms.J_WS(a)
        spatial = np.concatenate((R_WS @ wrench[:3], R_WS @ wrench[3:]))
        tau_ext = J_WS.T @ spatial
    v = x[_N:]
    rhs = tau + tau_ext + arm_terms.tau_g(a) - arm_terms.Cv(a) - damping * v
    L = np.linalg.cholesky(arm_terms.H(a))
    acceleration = np.linalg.solve(L.T, np.linalg.solve(L, rhs))
    state[:_N] = x[:_N] + h * v + (0.5 * h * h) * acceleration
    state[_N:2 * _N] = v + h * acceleration
    state[2 * _N:3 * _N] = tau_ext
    state[-1] = 1.0


__all__ = ["JointStateObserver"]
