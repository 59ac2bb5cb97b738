"""The wrist orientation command from the radars' tool-to-wall angles (paper Sec. II-E, Fig. 3)."""

import math

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem

from grinding.systems.arm_model import (check_wrist_model, declare_model_context_cache,
                                        joint_state_indices)

_N = 3  # joints 4, 5, 6

#: Damped least squares: no damping while the smallest singular value of the 2x2 pitch-yaw
#: Jacobian (|cos q_6| for this wrist) is above this; below it the damping grows smoothly.
DLS_SINGULAR_THRESHOLD = 0.1
#: Damped least squares: the damping factor lambda reached at the singularity (rad).
DLS_MAX_DAMPING = 0.1


def damped_least_squares(J, b, threshold=DLS_SINGULAR_THRESHOLD, max_damping=DLS_MAX_DAMPING):
    """x minimising |J x - b|^2 + lambda^2 |x|^2, lambda^2 = 0 unless J is near singular.

    ``lambda^2 = (1 - (sigma_min / threshold)^2) max_damping^2`` when the smallest singular
    value sigma_min < threshold, else 0 (the exact inverse), so the solution is exact away
    from the singularity and bounded at it.
    """
    sigma_min = np.linalg.svd(J, compute_uv=False)[-1]
    damping2 = 0.0
    if sigma_min < threshold:
        damping2 = (1.0 - (sigma_min / threshold) ** 2) * max_damping**2
    return J.T @ np.linalg.solve(J @ J.T + damping2 * np.eye(J.shape[0]), b)


class OrientationCommand(LeafSystem):
    r"""Orientation command q_cmd of the wrist joints 4-6, from the radar angles (Sec. II-E).

    .. pydrake_system::

        name: OrientationCommand
        input_ports:
        - theta
        - valid
        - measured_state
        output_ports:
        - q_cmd

    **Ports.**

    - ``theta`` (2, rad): (theta_y, theta_z) from RadarOrientation (eq. 21): the rotations
      of the tool about its own axes y_T and z_T that bring the disc axis x_T onto the wall
      normal.
    - ``valid`` (1): 1.0 when theta is a usable estimate, else 0.0.
    - ``measured_state`` (12): the encoders, [q (rad); v (rad/s)], joints 1..6.
    - ``q_cmd`` (3, rad): the orientation command of joints 4-6, for WristAdmittance's
      ``q_cmd`` input (eq. 19). Discrete state, no direct feedthrough.

    Frames: W world, T the tool body frame (the tcp frame has the same orientation), x_T
    the disc axis.

    **Initialization.** An initialization event sets q_cmd to the measured wrist joints
    q_w. If the measured state is non-finite then, q_cmd keeps its default (0) and the first
    periodic update with a finite measurement initializes it instead (an ``initialized``
    flag is kept in the state).

    **Update**, every ``control_period_s`` h, when ``valid`` > 0.5 and theta and the
    measured state are finite (otherwise q_cmd is held: the wrist keeps its orientation
    while the radars cannot estimate):

    1. The rotation the tool needs, omega_T = (0, theta_y, theta_z) about its own axes. In
       the world it is omega_W = R_WT omega_T, with R_WT from the model at the measured q.
    2. The wrist's angular velocity Jacobian J_w (3x3, joints 4-6, in W, from the model).
       A rotation about x_T does not move the disc axis, so only the y_T, z_T components
       of the rotation matter. The roll joint 4 is kept at its initial command, and
       joints 5 and 6 solve the 2x2 system
       ``P R_WT^T J_w[:, 5:6] dq_56 = P R_WT^T omega_W = (theta_y, theta_z)``,
       P = the rows y_T, z_T. For this wrist the matrix is [[cos q6, 0], [0, 1]]
       (joint 6 is z_T; joint 5 is y_T rotated by -q6 about z_T), so
       dq_5 = theta_y / cos q6, dq_6 = theta_z: the angles themselves at q6 = 0. The x_T
       (roll) component that joint 5 adds when q6 != 0 spins the disc about its own axis
       and is harmless. It is singular at q6 = +-pi/2 (pitch and yaw axes aligned): a
       damped least-squares inverse (:func:`damped_least_squares`) keeps dq bounded there
       and is exact elsewhere. This is a first-order (small angle) map; the radars
       re-measure theta every period, so the loop closes the remaining error.
    3. Target ``q_target = (q_cmd_4, q_w5 + dq_5, q_w6 + dq_6)``, clipped to the joints'
       position limits. q_cmd moves towards it as a first-order lag of rate ``gain``,
       discretized exactly (stable for any gain and period), with each joint's rate
       limited to ``max_rate``:
       ``q_cmd <- q_cmd + clip((1 - exp(-gain h)) (q_target - q_cmd), -max_rate h,
       +max_rate h)``.
       With the measured wrist standing still q_cmd converges to q_w + dq.

    Args:
        plant: the controller's finalized model of the arm (``make_arm_model()``).
        gain: the lag's rate (1/s), > 0.
        max_rate: the command's rate limit per joint (rad/s), > 0 (may be inf).
        control_period_s: the control period h (s), > 0.
    """

    def __init__(self, plant, gain=5.0, max_rate=0.5, control_period_s=1e-3):
        super().__init__()
        self._wrist_q, self._wrist_v, joints, self._tool_frame = check_wrist_model(plant)
        self._plant = plant
        self._gain = self._positive(gain, "gain", "1/s")
        self._max_rate = self._positive(max_rate, "max_rate", "rad/s", allow_inf=True)
        self._h = self._positive(control_period_s, "control_period_s", "s")
        self._step_fraction = -math.expm1(-self._gain * self._h)  # 1 - exp(-gain h)
        self._q_lower = plant.GetPositionLowerLimits()[self._wrist_q]
        self._q_upper = plant.GetPositionUpperLimits()[self._wrist_q]
        self._nq = plant.num_positions()

        self._theta_port = self.DeclareVectorInputPort(name="theta", size=2)
        self._valid_port = self.DeclareVectorInputPort(name="valid", size=1)
        self._state_port = self.DeclareVectorInputPort(
            name="measured_state", size=plant.num_positions() + plant.num_velocities())
        self._model_cache = declare_model_context_cache(
            self, plant, self._state_port, *joint_state_indices(plant))

        self._q_cmd_index = self.DeclareDiscreteState(_N)
        self._initialized_index = self.DeclareDiscreteState(1)
        self.DeclareInitializationDiscreteUpdateEvent(update=self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._h, offset_sec=0.0, update=self._update
        )
        self._q_cmd_port = self.DeclareStateOutputPort("q_cmd", self._q_cmd_index)

    @staticmethod
    def _positive(value, name, unit, allow_inf=False):
        try:
            number = float(value)
        except (TypeError, ValueError):
            number = math.nan
        if math.isnan(number) or not number > 0.0 or (math.isinf(number) and not allow_inf):
            kind = "> 0 (inf allowed)" if allow_inf else "finite and > 0"
            raise ValueError(f"{name} must be {kind}, in {unit}; got {value!r}")
        return number

    @property
    def gain(self):
        """The lag's rate (1/s)."""
        return self._gain

    @property
    def max_rate(self):
        """The rate limit per joint (rad/s)."""
        return self._max_rate

    @property
    def control_period_s(self):
        """The control period h (s)."""
        return self._h

    def _measured_wrist(self, context):
        x = self._state_port.Eval(context)
        if not np.all(np.isfinite(x)):
            return None
        return x[:self._nq][self._wrist_q]

    def _initialize(self, context, discrete_state):
        q_w = self._measured_wrist(context)
        if q_w is not None:
            discrete_state.get_mutable_vector(self._q_cmd_index).SetFromVector(q_w)
            discrete_state.get_mutable_vector(self._initialized_index).SetAtIndex(0, 1.0)

    def _wrist_increment(self, context, theta):
        """dq (3): 0 on joint 4, joints 5-6 from step 2 of the class docstring."""
        plant = self._plant
        plant_context = self._model_cache.Eval(context)
        R_WT = plant.CalcRelativeTransform(
            plant_context, plant.world_frame(), self._tool_frame).rotation().matrix()
        J_w = plant.CalcJacobianAngularVelocity(
            plant_context, JacobianWrtVariable.kV, self._tool_frame,
            plant.world_frame(), plant.world_frame())[:, self._wrist_v]
        # omega_W = R_WT omega_T is the rotation needed; J_w dq = omega_W is solved in T,
        # on its rows y_T, z_T (R_TW omega_W = omega_T, whose y_T, z_T part is theta),
        # with the columns of joints 5 and 6.
        J_T = (R_WT.T @ J_w)[1:, 1:]
        return np.concatenate([[0.0], damped_least_squares(J_T, np.asarray(theta))])

    def _update(self, context, discrete_state):
        initialized = context.get_discrete_state(self._initialized_index).get_value()[0] > 0.5
        if not initialized:
            self._initialize(context, discrete_state)
            return
        valid = self._valid_port.Eval(context)[0]
        theta = self._theta_port.Eval(context)
        q_w = self._measured_wrist(context)
        if not (valid > 0.5 and np.all(np.isfinite(theta)) and q_w is not None):
            return  # hold q_cmd
        dq = self._wrist_increment(context, theta)
        q_cmd = context.get_discrete_state(self._q_cmd_index).get_value()
        q_target = q_w + dq
        q_target[0] = q_cmd[0]  # the roll joint keeps its initial command
        q_target = np.clip(q_target, self._q_lower, self._q_upper)
        step = np.clip(self._step_fraction * (q_target - q_cmd),
                       -self._max_rate * self._h, self._max_rate * self._h)
        q_next = q_cmd + step
        if np.all(np.isfinite(q_next)):
            discrete_state.get_mutable_vector(self._q_cmd_index).SetFromVector(q_next)


__all__ = ["OrientationCommand", "damped_least_squares"]
