"""Tool orientation from the radars (paper Sec. II-E): the wrist's command q_cmd."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from grinding.systems.arguments import number
from grinding.systems.arm_model import ArmState, check_wrist_model

_N = 3  # wrist joints 4, 5, 6


def wall_normal_in_tool(theta) -> np.ndarray:
    """Unit wall normal in T from the radar orientation's (theta_y, theta_z), eq. (21).

    The fitted plane x = a + b y + c z has theta_y = atan(c), theta_z = -atan(b), so its
    normal (into the wall) is proportional to (1, -b, -c) = (1, tan theta_z, -tan theta_y).
    """
    n = np.array([1.0, math.tan(theta[1]), -math.tan(theta[0])])
    return n / math.sqrt(n @ n)


def pitch_yaw_for_axis(u) -> tuple[float, float]:
    """(q5, q6) that point the disc axis along ``u``, a unit vector in link_4's frame.

    The wrist pitches about y (joint 5) then yaws about z (joint 6), and the tool frame is
    link_6's: x_T = R_y(q5) R_z(q6) x = (cos q5 cos q6, sin q6, -sin q5 cos q6), so
    q6 = asin(u_y) and q5 = atan2(-u_z, u_x) (the branch |q6| < pi/2).
    """
    return math.atan2(-u[2], u[0]), math.asin(max(-1.0, min(1.0, u[1])))


class OrientationCommand(LeafSystem):
    r"""The wrist command q_cmd (joints 4-6) that holds the disc axis on the wall normal.

    .. pydrake_system::

        name: OrientationCommand
        input_ports:
        - theta
        - valid
        - arm_state
        output_ports:
        - q_cmd
        - axis_W

    **Ports.** ``theta`` (2, rad): (theta_y, theta_z) from WallEstimator, the rotation
    of the tool about y_T, z_T that brings its disc axis x_T onto the wall normal (eq. 21).
    ``valid`` (1): 1 when theta is usable. ``arm_state`` (abstract ``ArmState``): the
    model of the arm at the encoders' reading (``ArmModel``: q, R_WT, R_W4). ``q_cmd``
    (3, rad): the command of joints 4-6 for WristAdmittance (eq. 19). ``axis_W`` (3): the
    disc-axis direction it holds, in W. Both outputs are discrete state (no feedthrough).

    **State: the desired disc axis n_d in W**, initialized to the measured x_T. At each
    ``control_period_s`` h with a valid estimate, the radars' wall normal in W,
    n_wall = R_WT wall_normal_in_tool(theta), pulls it: n_d <- unit(n_d + (1 - exp(-gain h))
    (n_wall - n_d)), the turn limited to ``max_rate`` h. Without a valid estimate n_d holds:
    the tool keeps its direction in the world while the radars cannot see the wall.

    **Command.** Every period, from the measured q_1..q_4, joints 5-6 point the disc axis
    at n_d exactly (:func:`pitch_yaw_for_axis` with u = R_W4^T n_d, R_W4 link_4's
    orientation); joint 4 keeps its initial command. So when joint 4 rolls (it absorbs the
    grinding torque, Fig. 16) or the arm moves, joints 5-6 follow at the control rate,
    not at the radars' rate: on a bent wrist a roll of joint 4 swings the disc axis, and
    an axis 0.1 degree off the wall moves the centre of pressure by ~8 mm.
    """

    def __init__(self, plant, gain=5.0, max_rate=0.2, control_period_s=1e-3):
        super().__init__()
        _, _, joints, _ = check_wrist_model(plant)
        for joint, axis in zip(joints[1:], ([0, 1, 0], [0, 0, 1])):
            if not np.allclose(joint.revolute_axis(), axis):
                raise ValueError(f"plant: {joint.name()} must turn about {axis} "
                                 "(pitch then yaw, as in urdf/grinding_arm.urdf)")
        self._q_lower = np.array([j.position_lower_limits()[0] for j in joints])
        self._q_upper = np.array([j.position_upper_limits()[0] for j in joints])
        self._gain = number(gain, "gain", above=0.0, unit="1/s")
        self._max_rate = number(max_rate, "max_rate", above=0.0, allow_inf=True, unit="rad/s")
        self._h = number(control_period_s, "control_period_s", above=0.0, unit="s")
        self._step_fraction = -math.expm1(-self._gain * self._h)

        self._theta_port = self.DeclareVectorInputPort(name="theta", size=2)
        self._valid_port = self.DeclareVectorInputPort(name="valid", size=1)
        self._state_port = self.DeclareAbstractInputPort(
            "arm_state", AbstractValue.Make(ArmState(np.zeros(6), np.zeros(6))))
        self._q_cmd_index = self.DeclareDiscreteState(_N)
        self._axis_index = self.DeclareDiscreteState(3)  # n_d
        self._q4_index = self.DeclareDiscreteState(2)  # [joint 4's command, initialized]
        self.DeclareInitializationDiscreteUpdateEvent(
            lambda context, state: self._update(context, state, turn=False))
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._h, offset_sec=0.0, update=self._update)
        self.DeclareStateOutputPort("q_cmd", self._q_cmd_index)
        self.DeclareStateOutputPort("axis_W", self._axis_index)

    def _update(self, context, discrete_state, turn=True):
        arm = self._state_port.Eval(context)
        if not arm.finite:
            return  # hold everything
        q4, initialized = context.get_discrete_state(self._q4_index).get_value()
        n_d = context.get_discrete_state(self._axis_index).get_value()
        R_WT = arm.R_WT
        if initialized < 0.5:  # first finite measurement: hold the tool where it is
            n_d, q4 = R_WT[:, 0].copy(), arm.q[3]
            discrete_state.set_value(self._q4_index, [q4, 1.0])
        theta = self._theta_port.Eval(context)
        if (turn and self._valid_port.Eval(context)[0] > 0.5
                and math.isfinite(theta[0]) and math.isfinite(theta[1])):
            n_d = self._turn(n_d, R_WT @ wall_normal_in_tool(theta))
        q5, q6 = pitch_yaw_for_axis(arm.R_W4.T @ n_d)
        discrete_state.set_value(self._axis_index, n_d)
        discrete_state.set_value(
            self._q_cmd_index, np.minimum(np.maximum([q4, q5, q6], self._q_lower), self._q_upper))

    def _turn(self, n_d, n_wall):
        """n_d moved towards n_wall by the lag, its turn limited to max_rate h."""
        target = n_d + self._step_fraction * (n_wall - n_d)
        target /= math.sqrt(target @ target)
        angle = math.acos(max(-1.0, min(1.0, float(n_d @ target))))
        limit = self._max_rate * self._h
        if angle <= limit:
            return target
        # Rotate n_d towards target by the limit, in their common plane.
        ortho = target - (n_d @ target) * n_d
        ortho /= math.sqrt(ortho @ ortho)
        return math.cos(limit) * n_d + math.sin(limit) * ortho


__all__ = ["OrientationCommand", "pitch_yaw_for_axis", "wall_normal_in_tool"]
