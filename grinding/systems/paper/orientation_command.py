"""Tool orientation from the radars (paper Sec. II-E): the wrist's command q_cmd."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from grinding.compiled import kernel
from grinding.model import arm_terms
from grinding.model.arm_state import ArmState, check_wrist_model, wrist_roles
from grinding.model.robot import TCP_FRAME
from grinding.systems.arguments import number

_N = 3  # wrist joints 4, 5, 6


def wall_normal_in_tool(theta) -> np.ndarray:
    """Unit wall normal in T from the radar orientation's (theta_y, theta_z), eq. (21).

    The fitted plane x = a + b y + c z has theta_y = atan(c), theta_z = -atan(b), so its
    normal (into the wall) is proportional to (1, -b, -c) = (1, tan theta_z, -tan theta_y).
    """
    return _normal_in_tool(float(theta[0]), float(theta[1]))


@kernel
def _normal_in_tool(theta_y, theta_z):
    n = np.array([1.0, np.tan(theta_z), -np.tan(theta_y)])
    return n / np.sqrt(n @ n)


@kernel
def _rotate(axis, angle, v):
    """Rot(axis, angle) v (Rodrigues; ``axis`` a unit 3-vector)."""
    c, s = np.cos(angle), np.sin(angle)
    k = (1.0 - c) * (axis[0] * v[0] + axis[1] * v[1] + axis[2] * v[2])
    return v * c + np.cross(axis, v) * s + axis * k


@kernel
def _pointing(w1, w2, p, q, near1, near2):
    """``pointing_angles`` on 3-vectors (numpy arrays), near = (near1, near2)."""
    c12 = w1 @ w2
    w12 = np.cross(w1, w2)
    s2 = 1.0 - c12 * c12
    w2p, w1q = w2 @ p, w1 @ q
    a = (c12 * w2p - w1q) / -s2
    b = (c12 * w1q - w2p) / -s2
    g = np.sqrt(max((p @ p - a * a - b * b - 2.0 * a * b * c12) / s2, 0.0))
    # The side of the measured wrist: the sign of w12 . Rot(w2, near2) p.
    if w12 @ _rotate(w2, near2, p) < 0.0:
        g = -g
    z = a * w1 + b * w2 + g * w12
    theta2 = np.arctan2(w2 @ np.cross(p, z), p @ z - w2p * (w2 @ z))
    theta1 = np.arctan2(w1 @ np.cross(z, q), z @ q - (w1 @ z) * w1q)
    return (near1 + _remainder(theta1 - near1, 2.0 * np.pi),
            near2 + _remainder(theta2 - near2, 2.0 * np.pi))


@kernel
def _remainder(x, y):
    """IEEE remainder (``math.remainder``): x - n y with n the integer nearest x / y, ties
    to even."""
    return x - y * np.round(x / y)


def pointing_angles(w1, w2, p, q, near):
    """(theta1, theta2) with Rot(w1, theta1) Rot(w2, theta2) p = q: two rotations about
    intersecting unit axes w1, w2 (not parallel) that turn the unit direction p onto q
    (Paden-Kahan subproblem 2). Of its two solutions, the one on the side of ``near``
    (theta1, theta2, rad: the measured joints), each angle within pi of it. If q is out of
    the wrist's reach (further from w1's cone than p can turn), the nearest reachable.

    The intermediate direction z = Rot(w2, theta2) p = Rot(-w1, theta1) q has w2 . z =
    w2 . p, w1 . z = w1 . q and |z| = |p|, so z = a w1 + b w2 + g (w1 x w2) in closed form;
    each angle then turns one direction onto another about one axis (subproblem 1)."""
    w1, w2, p, q = (np.asarray(x, dtype=float) for x in (w1, w2, p, q))
    return _pointing(w1, w2, p, q, float(near[0]), float(near[1]))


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
    surface the scan saw; its direction, any length); non-finite or of no length (its squared
    norm below 1e-12): none. ``feature`` (4): WallEstimator's per radar (0:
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
        self._q_limits = np.array([[w.position_lower_limits()[0] for w in joints],
                                   [w.position_upper_limits()[0] for w in joints]])
        self._gain = number(gain, "gain", above=0.0, unit="1/s")
        self._max_rate = number(max_rate, "max_rate", above=0.0, allow_inf=True, unit="rad/s")
        self._h = number(control_period_s, "control_period_s", above=0.0, unit="s")
        self._lag = np.array([-math.expm1(-self._gain * self._h), self._max_rate * self._h])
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
        """The fixed parts of the pointing problem, from the model at q = 0: w1, and w2 and
        p as A Rot(a_k, q_k) b with the axle joint k's rotation where it sits between i and
        j (for w2) or after j (for p), else constant (A = I, no turn)."""
        context = plant.CreateDefaultContext()
        i, j, k = self._i, self._j, self._axle

        def R(frame_a, frame_b):
            return frame_a.CalcPoseInWorld(context).rotation().inverse().multiply(
                frame_b.CalcPoseInWorld(context).rotation()).matrix()

        F = [w.frame_on_parent() for w in joints]
        M = [w.frame_on_child() for w in joints]
        a = [w.revolute_axis() for w in joints]
        u = R(M[j], plant.GetFrameByName(TCP_FRAME)) @ [1.0, 0.0, 0.0]  # the disc axis
        # n_d in F_i = R_PF_i^T R_WP^T n_d, P the body joint i is mounted on (ArmState.R_WP).
        R_PF = R(joints[i].parent_body().body_frame(), F[i])
        R_FP = np.eye(3) if np.allclose(R_PF, np.eye(3), atol=1e-15) else R_PF
        # w2 = C a_j and p = C u, with C = R_{M_i F_j}; the axle's rotation enters C where it
        # sits between i and j (C = R_{M_i F_k} Rot(a_k, q_k) R_{M_k F_j}) and u where it
        # sits after j (u = R_{M_j F_k} Rot(a_k, q_k) u_k).
        eye = np.eye(3)
        if i < k < j:
            A, B = R(M[i], F[k]), R(M[k], F[j])
            w2, p = (A, B @ a[j], True), (A, B @ u, True)
        elif k > j:
            C = R(M[i], F[j])
            w2 = (eye, C @ a[j], False)
            p = (C @ R(M[j], F[k]), R(M[k], plant.GetFrameByName(TCP_FRAME)) @ [1, 0, 0], True)
        else:
            C = R(M[i], F[j])
            w2, p = (eye, C @ a[j], False), (eye, C @ u, False)
        # Constant where the axle's rotation leaves the vector where it is (b along it).
        w2, p = ((eye, A @ b, False) if turns and np.linalg.norm(np.cross(a[k], b)) < 1e-12
                 else (A, b, turns) for A, b, turns in (w2, p))
        # The kernel's constants: [w1; a_k], the matrices [A_w2, A_p, R_FP], the vectors
        # [b_w2, b_p] and which of them turn with the axle, [i, j, k].
        self._axes = np.array([a[i], a[k]], dtype=float)
        self._frames = np.array([w2[0], p[0], R_FP], dtype=float)
        self._vectors = np.array([w2[1], p[1]], dtype=float)
        self._turns = np.array([w2[2], p[2]])
        self._joints = np.array([i, j, k])

    def _update(self, context, discrete_state, turn=True):
        arm = self._state_port.Eval(context)
        if arm.finite:  # else hold everything
            theta, valid = self._theta_port.Eval(context), self._valid_port.Eval(context)
            estimated = valid[0] > 0.5 and math.isfinite(theta[0]) and math.isfinite(theta[1])
            n_ref = self._normal_ref_port.Eval(context)
            # The plan's normal where it gives one, the estimator's near a feature.
            x, y, z = float(n_ref[0]), float(n_ref[1]), float(n_ref[2])
            length = x * x + y * y + z * z  # Python floats: an overflow is inf, no warning
            use_plan = math.isfinite(length) and length > 1e-12 and not (
                estimated and np.any(self._feature_port.Eval(context) != 0.0))
            state = discrete_state.get_mutable_value  # (the state as it is, written in place)
            _command(arm.terms, theta, n_ref, turn and (use_plan or estimated), use_plan,
                     state(self._axis_index), state(self._axle_index),
                     state(self._q_cmd_index), self._axes, self._frames, self._vectors,
                     self._turns, self._joints, self._lag, self._q_limits)


@kernel
def _command(a, theta, n_ref, turn, use_plan, n_d, axle, q_cmd, axes, frames, vectors, turns,
             joints, lag, q_limits):
    """The update (the class's docstring) at the ArmState's ``terms`` a: n_d, the axle's
    [command, initialized] and q_cmd written in place; n_d turns (``turn``) towards the
    plan's n_ref (``use_plan``) or the radars' normal from theta. The constants:
    ``_kinematics``'s;
    lag: [the lag's step fraction, the largest turn a period (rad)]; q_limits: the wrist's
    [lower; upper] (rad)."""
    q_w = arm_terms.q(a)[3:]
    R_WT = arm_terms.R_WT(a)
    i, j, k = joints[0], joints[1], joints[2]
    if axle[1] < 0.5:  # first finite measurement: hold the tool where it is
        n_d[:] = R_WT[:, 0]
        axle[0], axle[1] = q_w[k], 1.0
    n_F = _axis_command(n_d, R_WT, arm_terms.R_WP(a), frames[2], theta, n_ref, turn, use_plan,
                        lag[0], lag[1])
    w2, p = vectors[0], vectors[1]
    if turns[0]:
        w2 = frames[0] @ _rotate(axes[1], q_w[k], w2)
    if turns[1]:
        p = frames[1] @ _rotate(axes[1], q_w[k], p)
    q_i, q_j = _pointing(axes[0], w2, p, n_F, q_w[i], q_w[j])
    q_cmd[i], q_cmd[j], q_cmd[k] = q_i, q_j, axle[0]
    for m in range(3):
        q_cmd[m] = min(max(q_cmd[m], q_limits[0, m]), q_limits[1, m])


@kernel
def _axis_command(n_d, R_WT, R_WP, R_FP, theta, n_ref, turn, use_plan, step_fraction, limit):
    """n_d in the frame F_i of the first pointing joint, R_FP^T R_WP^T n_d, after turning
    the desired disc axis n_d (W, in place), when ``turn``, towards the plan's normal n_ref
    (W; ``use_plan``) or else the radars' wall normal R_WT wall_normal_in_tool(theta) by the
    lag's ``step_fraction``, the turn limited to ``limit`` (rad)."""
    if turn:
        if use_plan:
            n_wall = n_ref / np.sqrt(n_ref @ n_ref)
        else:
            n_wall = R_WT @ _normal_in_tool(theta[0], theta[1])
        target = n_d + step_fraction * (n_wall - n_d)
        target /= np.sqrt(target @ target)
        cosine = n_d @ target
        if np.arccos(max(-1.0, min(1.0, cosine))) <= limit:
            n_d[:] = target
        else:  # rotate n_d towards target by the limit, in their common plane
            ortho = target - cosine * n_d
            ortho /= np.sqrt(ortho @ ortho)
            n_d[:] = np.cos(limit) * n_d + np.sin(limit) * ortho
    return R_FP.T @ (R_WP.T @ n_d)


__all__ = ["OrientationCommand", "pointing_angles", "wall_normal_in_tool"]
