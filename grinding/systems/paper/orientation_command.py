"""Tool orientation from the radars (paper Sec. II-E): the wrist's command q_cmd."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from grinding.model.robot import TCP_FRAME
from grinding.systems.arguments import number
from grinding.model.arm_state import ArmState, check_wrist_model, wrist_roles

_N = 3  # wrist joints 4, 5, 6


def wall_normal_in_tool(theta) -> np.ndarray:
    """Unit wall normal in T from the radar orientation's (theta_y, theta_z), eq. (21).

    The fitted plane x = a + b y + c z has theta_y = atan(c), theta_z = -atan(b), so its
    normal (into the wall) is proportional to (1, -b, -c) = (1, tan theta_z, -tan theta_y).
    """
    n = np.array([1.0, math.tan(theta[1]), -math.tan(theta[0])])
    return n / math.sqrt(n @ n)


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _rotate(axis, angle, v):
    """Rot(axis, angle) v (Rodrigues; ``axis`` a unit 3-tuple), as a tuple."""
    c, s = math.cos(angle), math.sin(angle)
    k = (1.0 - c) * _dot(axis, v)
    w = _cross(axis, v)
    return tuple(v[i] * c + w[i] * s + axis[i] * k for i in range(3))


def pointing_angles(w1, w2, p, q, near):
    """(theta1, theta2) with Rot(w1, theta1) Rot(w2, theta2) p = q: two rotations about
    intersecting unit axes w1, w2 (not parallel) that turn the unit direction p onto q
    (Paden-Kahan subproblem 2). Of its two solutions, the one on the side of ``near``
    (theta1, theta2, rad: the measured joints), each angle within pi of it. If q is out of
    the wrist's reach (further from w1's cone than p can turn), the nearest reachable.

    The intermediate direction z = Rot(w2, theta2) p = Rot(-w1, theta1) q has w2 . z =
    w2 . p, w1 . z = w1 . q and |z| = |p|, so z = a w1 + b w2 + g (w1 x w2) in closed form;
    each angle then turns one direction onto another about one axis (subproblem 1).
    All 3-tuples, plain floats: a few microseconds."""
    c12 = _dot(w1, w2)
    w12 = _cross(w1, w2)
    s2 = 1.0 - c12 * c12
    w2p, w1q = _dot(w2, p), _dot(w1, q)
    a = (c12 * w2p - w1q) / -s2
    b = (c12 * w1q - w2p) / -s2
    g = math.sqrt(max((_dot(p, p) - a * a - b * b - 2.0 * a * b * c12) / s2, 0.0))
    # The side of the measured wrist: the sign of w12 . Rot(w2, near[1]) p.
    if _dot(w12, _rotate(w2, near[1], p)) < 0.0:
        g = -g
    z = tuple(a * w1[i] + b * w2[i] + g * w12[i] for i in range(3))
    theta2 = math.atan2(_dot(w2, _cross(p, z)), _dot(p, z) - w2p * _dot(w2, z))
    theta1 = math.atan2(_dot(w1, _cross(z, q)), _dot(z, q) - _dot(w1, z) * w1q)
    return (near[0] + math.remainder(theta1 - near[0], 2.0 * math.pi),
            near[1] + math.remainder(theta2 - near[1], 2.0 * math.pi))


def pointing_solver(w1, w2, p):
    """``pointing_angles`` for fixed w1, w2, p: a function (q, near) -> (theta1, theta2)
    with every product of the constants computed once (about 2 us a call)."""
    w1, w2, p = (tuple(float(x) for x in v) for v in (w1, w2, p))  # floats, not numpy's
    c12 = _dot(w1, w2)
    w12 = _cross(w1, w2)
    s2 = 1.0 - c12 * c12
    w2p, pp = _dot(w2, p), _dot(p, p)
    w2xp = _cross(w2, p)
    # w12 . Rot(w2, t) p = cos t (w12 . p) + sin t (w12 . (w2 x p)): the measured side.
    g_cos, g_sin = _dot(w12, p), _dot(w12, w2xp)
    (ax, ay, az), (bx, by, bz), (cx, cy, cz) = w1, w2, w12
    (px, py, pz), (ex, ey, ez) = p, w2xp
    cos, sin, atan2, sqrt, remainder = math.cos, math.sin, math.atan2, math.sqrt, math.remainder
    tau = 2.0 * math.pi

    def solve(q, near):
        qx, qy, qz = q
        n1, n2 = near
        w1q = ax * qx + ay * qy + az * qz
        a = (w1q - c12 * w2p) / s2
        b = (w2p - c12 * w1q) / s2
        g = sqrt(max((pp - a * a - b * b - 2.0 * a * b * c12) / s2, 0.0))
        if cos(n2) * g_cos + sin(n2) * g_sin < 0.0:
            g = -g
        zx, zy, zz = a * ax + b * bx + g * cx, a * ay + b * by + g * cy, a * az + b * bz + g * cz
        # theta2 turns p onto z about w2: w2 . (p x z) = z . (w2 x p)
        t2 = atan2(zx * ex + zy * ey + zz * ez,
                   px * zx + py * zy + pz * zz - w2p * (bx * zx + by * zy + bz * zz))
        # theta1 turns z onto q about w1: w1 . (z x q) = q . (w1 x z)
        t1 = atan2(qx * (ay * zz - az * zy) + qy * (az * zx - ax * zz) + qz * (ax * zy - ay * zx),
                   zx * qx + zy * qy + zz * qz - (ax * zx + ay * zy + az * zz) * w1q)
        return n1 + remainder(t1 - n1, tau), n2 + remainder(t2 - n2, tau)
    return solve


class OrientationCommand(LeafSystem):
    r"""The wrist command q_cmd (joints 4-6) that holds the disc axis on the wall normal.

    .. pydrake_system::

        name: OrientationCommand
        input_ports:
        - theta
        - valid
        - arm_state
        - normal_ref
        - feature
        output_ports:
        - q_cmd
        - axis_W

    **Ports.** ``theta`` (2, rad): (theta_y, theta_z) from WallEstimator, the rotation
    of the tool about y_T, z_T that brings its disc axis x_T onto the wall normal (eq. 21).
    ``valid`` (1): 1 when theta is usable. ``arm_state`` (abstract ``ArmState``): the
    model of the arm at the encoders' reading (``ArmModel``: q, R_WT, R_WP).
    ``normal_ref`` (3): the disc's normal the plan asks, in W (TrajectorySource's, from the
    surface the scan saw); non-finite: none. ``feature`` (4): WallEstimator's per radar (0:
    the radar sees the surface the fit describes). ``q_cmd``
    (3, rad): the command of joints 4-6 for WristAdmittance (eq. 19). ``axis_W`` (3): the
    disc-axis direction it holds, in W. Both outputs are discrete state (no feedthrough).

    **State: the desired disc axis n_d in W**, initialized to the measured x_T. At each
    ``control_period_s`` h the normal it is to take, n_wall, pulls it: n_d <- unit(n_d +
    (1 - exp(-gain h)) (n_wall - n_d)), the turn limited to ``max_rate`` h. n_wall is the
    plan's ``normal_ref`` where it gives one, but near a feature (a radar flagged) with a
    valid estimate, where the estimator's fit, which leaves the feature out, follows the
    wall under the disc as it is now: then, and without a plan, the radars' wall normal
    R_WT wall_normal_in_tool(theta); the lag and the rate limit smooth the change from one
    to the other. With neither (no plan, no valid estimate) n_d holds: the tool keeps its
    direction in the world while the radars cannot see the wall.

    **Command.** The wrist's roles (``roles``, ``grinding.model.arm_state.WristRoles``):
    the axle joint keeps its initial command (it absorbs the grinding torque, Fig. 16); every
    period the two pointing joints i < j point the disc axis at n_d exactly, from the
    measured joints before them and the measured axle joint, by the closed form of
    :func:`pointing_angles` with the model's axes: n_d in the frame F_i of joint i is
    Rot(a_i, q_i) C Rot(a_j, q_j) u, C the rotation from joint i's child frame to joint j's
    frame and u the disc axis in joint j's child frame, both fixed (read from the model at
    q = 0) but for the axle joint's rotation where it sits between or after them. So a
    roll-pitch-yaw wrist (the project's: axle joint 4, then pitch and yaw) and a
    roll-bend-roll one (KUKA, ABB, PUMA: pointing joints 4, 5, axle joint 6) alike. When
    the axle rolls or the arm moves, the pointing joints follow at the control rate, not at
    the radars' rate: on a bent wrist a roll swings the disc axis, and an axis 0.1 degree
    off the wall moves the centre of pressure by ~8 mm. The command is clipped to the
    joints' limits.

    Arguments: ``plant`` (the controller's model of the arm, finalized, with the tool),
    ``gain`` (1/s, > 0), ``max_rate`` (rad/s, > 0, may be inf), ``control_period_s`` (s,
    > 0), ``roles`` (``WristRoles``; default ``wrist_roles(plant)``, at q = 0).
    """

    def __init__(self, plant, gain=5.0, max_rate=0.2, control_period_s=1e-3, roles=None):
        super().__init__()
        _, _, joints, _ = check_wrist_model(plant)
        roles = wrist_roles(plant) if roles is None else roles
        self._axle, (i, j) = roles.axle, roles.pointing
        self._i, self._j = i, j
        self._q_lower = np.array([w.position_lower_limits()[0] for w in joints])
        self._q_upper = np.array([w.position_upper_limits()[0] for w in joints])
        self._gain = number(gain, "gain", above=0.0, unit="1/s")
        self._max_rate = number(max_rate, "max_rate", above=0.0, allow_inf=True, unit="rad/s")
        self._h = number(control_period_s, "control_period_s", above=0.0, unit="s")
        self._step_fraction = -math.expm1(-self._gain * self._h)
        self._kinematics(plant, joints)

        self._theta_port = self.DeclareVectorInputPort(name="theta", size=2)
        self._valid_port = self.DeclareVectorInputPort(name="valid", size=1)
        self._state_port = self.DeclareAbstractInputPort(
            "arm_state", AbstractValue.Make(ArmState(np.zeros(6), np.zeros(6))))
        self._normal_ref_port = self.DeclareVectorInputPort(name="normal_ref", size=3)
        self._feature_port = self.DeclareVectorInputPort(name="feature", size=4)
        self._q_cmd_index = self.DeclareDiscreteState(_N)
        self._axis_index = self.DeclareDiscreteState(3)  # n_d
        self._axle_index = self.DeclareDiscreteState(2)  # [the axle's command, initialized]
        self.DeclareInitializationDiscreteUpdateEvent(
            lambda context, state: self._update(context, state, turn=False))
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._h, offset_sec=0.0, update=self._update)
        self.DeclareStateOutputPort("q_cmd", self._q_cmd_index)
        self.DeclareStateOutputPort("axis_W", self._axis_index)

    def _kinematics(self, plant, joints):
        """The fixed parts of the pointing problem, from the model at q = 0."""
        context = plant.CreateDefaultContext()
        i, j, k = self._i, self._j, self._axle

        def R(frame_a, frame_b):
            return frame_a.CalcPoseInWorld(context).rotation().inverse().multiply(
                frame_b.CalcPoseInWorld(context).rotation()).matrix()

        F = [w.frame_on_parent() for w in joints]
        M = [w.frame_on_child() for w in joints]
        a = [tuple(w.revolute_axis()) for w in joints]
        tcp = plant.GetFrameByName(TCP_FRAME)
        x = np.array([1.0, 0.0, 0.0])
        # n_d in F_i = R_PF_i^T R_WP^T n_d, P the body joint i is mounted on (ArmState.R_WP).
        R_PF = R(joints[i].parent_body().body_frame(), F[i])
        self._R_WF_from_P = None if np.allclose(R_PF, np.eye(3), atol=1e-15) else R_PF
        self._w1 = a[i]
        self._a_k = a[k]
        # w2 = C a_j and p = C u, with C = R_{M_i F_j}; the axle's rotation enters C where it
        # sits between i and j (C = R_{M_i F_k} Rot(a_k, q_k) R_{M_k F_j}) and u where it
        # sits after j (u = R_{M_j F_k} Rot(a_k, q_k) u_k): (A, b) with w2 or p = A Rot b.
        if i < k < j:
            A, B = R(M[i], F[k]), R(M[k], F[j])
            self._w2 = (A, tuple(B @ a[j]))
            self._p = (A, tuple(B @ R(M[j], tcp) @ x))
        elif k > j:
            C = R(M[i], F[j])
            self._w2 = tuple(C @ a[j])
            self._p = (C @ R(M[j], F[k]), tuple(R(M[k], tcp) @ x))
        else:
            C = R(M[i], F[j])
            self._w2, self._p = tuple(C @ a[j]), tuple(C @ R(M[j], tcp) @ x)
        # Constant where the axle's rotation leaves the vector where it is (u along it).
        for name in ("_w2", "_p"):
            value = getattr(self, name)
            if isinstance(value[0], np.ndarray) and \
                    math.hypot(*_cross(self._a_k, value[1])) < 1e-12:
                setattr(self, name, tuple(value[0] @ value[1]))
        # Both fixed (the axle before the pointing joints, or after them along the axle):
        # the solver with its constants folded in.
        self._solver = (pointing_solver(self._w1, self._w2, self._p)
                        if not isinstance(self._w2[0], np.ndarray)
                        and not isinstance(self._p[0], np.ndarray) else None)

    def _axle_rotated(self, value, q_k):
        if not isinstance(value[0], np.ndarray):
            return value
        return tuple(value[0] @ _rotate(self._a_k, q_k, value[1]))

    def _update(self, context, discrete_state, turn=True):
        arm = self._state_port.Eval(context)
        if not arm.finite:
            return  # hold everything
        q_axle, initialized = context.get_discrete_state(self._axle_index).get_value()
        n_d = context.get_discrete_state(self._axis_index).get_value()
        R_WT = arm.R_WT
        q_w = arm.q[3:].tolist()
        if initialized < 0.5:  # first finite measurement: hold the tool where it is
            n_d, q_axle = R_WT[:, 0].copy(), q_w[self._axle]
            discrete_state.set_value(self._axle_index, [q_axle, 1.0])
        if turn:
            n_wall = self._target(context, R_WT)
            if n_wall is not None:
                n_d = self._turn(n_d, n_wall)
        n_F = arm.R_WP.T @ n_d
        if self._R_WF_from_P is not None:
            n_F = self._R_WF_from_P.T @ n_F
        i, j, k = self._i, self._j, self._axle
        if self._solver is not None:
            q_i, q_j = self._solver(n_F.tolist(), (q_w[i], q_w[j]))
        else:
            q_i, q_j = pointing_angles(self._w1, self._axle_rotated(self._w2, q_w[k]),
                                       self._axle_rotated(self._p, q_w[k]), n_F.tolist(),
                                       (q_w[i], q_w[j]))
        q_cmd = [0.0] * _N
        q_cmd[i], q_cmd[j], q_cmd[k] = q_i, q_j, q_axle
        discrete_state.set_value(self._axis_index, n_d)
        discrete_state.set_value(
            self._q_cmd_index, np.minimum(np.maximum(q_cmd, self._q_lower), self._q_upper))

    def _target(self, context, R_WT):
        """The normal n_d is to take (W): the plan's, the estimator's near a feature or
        without a plan, or None."""
        theta = self._theta_port.Eval(context)
        estimated = (self._valid_port.Eval(context)[0] > 0.5
                     and math.isfinite(theta[0]) and math.isfinite(theta[1]))
        n_ref = self._normal_ref_port.Eval(context)
        planned = math.isfinite(n_ref[0] + n_ref[1] + n_ref[2])
        if planned and not (estimated and np.any(self._feature_port.Eval(context) != 0.0)):
            return n_ref / math.sqrt(n_ref @ n_ref)
        return R_WT @ wall_normal_in_tool(theta) if estimated else None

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


__all__ = ["OrientationCommand", "pointing_angles", "pointing_solver", "wall_normal_in_tool"]
