"""The arm's joint state from its encoders and its model: a Kalman observer of q and v."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem
from scipy.linalg import lapack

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
        x = context.get_discrete_state(self._state).get_value()
        if self._pass_through or x[-1] < 0.5:
            output.SetFromVector(z)
            return
        q, v = x[:_N], x[_N:2 * _N]
        if not all(map(math.isfinite, z.tolist())):
            output.SetFromVector(x[:2 * _N])
            return
        (l11, l12), (l21, l22) = self._gain.tolist()
        e_q, e_v = z[:_N] - q, z[_N:] - v
        output.SetFromVector(np.concatenate([q + l11 * e_q + l12 * e_v,
                                             v + l21 * e_q + l22 * e_v]))

    def _update(self, context, discrete_state):
        x = self._output.Eval(context)
        arm = self._arm_port.Eval(context)
        tau = self._tau_port.Eval(context)
        if not (arm.finite and all(map(math.isfinite, x.tolist()))
                and all(map(math.isfinite, tau.tolist()))):
            return  # hold: no prediction without a state and the torques
        q, v = x[:_N], x[_N:]
        state = context.get_discrete_state(self._state).get_value()
        wrench = self._wrench_port.Eval(context)
        if all(map(math.isfinite, wrench.tolist())):
            R_WS = arm.R_WS
            tau_ext = arm.J_WS.T @ np.concatenate([R_WS @ wrench[:3], R_WS @ wrench[3:]])
        else:
            tau_ext = state[2 * _N:3 * _N]  # a dropped sample: the last one's
        rhs = tau + tau_ext + arm.tau_g - arm.Cv - self._damping * v
        _, a, info = lapack.dposv(arm.H, rhs)
        if info != 0:
            return
        h = self._h
        discrete_state.set_value(self._state, np.concatenate(
            [q + h * v + (0.5 * h * h) * a, v + h * a, tau_ext, [1.0]]))


__all__ = ["JointStateObserver"]
