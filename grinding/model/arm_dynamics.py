"""The arm's rigid-body terms as one compiled kernel, from the parameters of its model.

``ArmDynamics(plant, ...)`` reads, once, what a finalized MultibodyPlant of the arm holds:
its bodies (in a tree, each hung from its parent by a revolute or a weld joint), their
spatial inertias, the joints' fixed frames and axes, the actuators' reflected inertia and
gravity. ``evaluate(x, out)`` then writes into ``out`` (``grinding.model.arm_terms``' layout),
at the joint state x = [q; v], in a single call of a numba kernel, what ``CalcMassMatrix``, ``CalcBiasTerm``,
``CalcGravityGeneralizedForces``, ``CalcPoseInWorld``, ``CalcJacobianTranslationalVelocity``,
``CalcBiasTranslationalAcceleration`` and ``CalcJacobianSpatialVelocity`` give for the
frames it was built with (tests/test_arm_dynamics.py checks each against Drake's to 1e-9).

The algorithm, in W, body by body from the base out (each body's pose, angular velocity
w, its origin's velocity, and the bias accelerations alpha, a at v-dot = 0; a revolute
joint's axis u, fixed in its parent, through the point o)::

    w_B = w_P + u qdot,            v_B = v_P + w_P x r + qdot u x (p_B - o)
    alpha_B = alpha_P + qdot w_P x u
    a_B = a_P + alpha_P x r + w_P x (w_P x r) + 2 w_P x v_rel + qdot u x v_rel

(r = p_B - p_P, v_rel = qdot u x (p_B - o)); then Newton-Euler at each body's centre of
mass (f = m a_cm, n = I alpha + w x I w) and, for each joint j, the generalized force
u_j . sum over the bodies outboard of j of (n + (p_cm - o_j) x f): C(q, v) v (Drake's
bias term). The gravity forces the same way with f = m g alone, and the mass matrix as
H = sum over bodies of m J_cm^T J_cm + J_w^T I J_w (J the body's Jacobians at its centre
of mass), plus each actuator's reflected inertia on its joint's diagonal.
"""

import numpy as np
from pydrake.multibody.tree import JointIndex, RevoluteJoint, WeldJoint

from grinding.compiled import kernel
from grinding.model import arm_terms

NUM_JOINTS = 6
# Per body, in ``reals``: R_PF (9), p_PF (3), axis in F (3), R_MB (9), p_MB (3), mass (1),
# p_BoBcm in B (3), I about Bcm in B (9).
_PER_BODY = 40


def supports(plant) -> bool:
    """Whether ``plant`` (finalized) is a tree of revolute and weld joints with
    NUM_JOINTS velocities, the models ``ArmDynamics`` computes."""
    if plant.num_velocities() != NUM_JOINTS or plant.num_positions() != NUM_JOINTS:
        return False
    return all(isinstance(plant.get_joint(i), (RevoluteJoint, WeldJoint))
               for i in map(JointIndex, range(plant.num_joints())))


class ArmDynamics:
    """The terms of ``grinding.model.arm_state.ArmState`` of the arm in ``plant`` (a
    finalized MultibodyPlant that ``supports`` accepts) for the frames ``tcp`` (T),
    ``sensor`` (a body frame, S) and ``pointing`` (a body frame, P), read from the plant's
    default parameters once. Joint vectors are in the plant's velocity order."""

    def __init__(self, plant, tcp, sensor, pointing):
        if not supports(plant):
            raise ValueError("ArmDynamics: the plant must hold six revolute joints in a tree "
                             "of revolute and weld joints")
        context = plant.CreateDefaultContext()
        inboard = {}
        for i in map(JointIndex, range(plant.num_joints())):
            joint = plant.get_joint(i)
            inboard[int(joint.child_body().index())] = joint
        world = int(plant.world_body().index())

        def depth(body):
            return 0 if body == world else 1 + depth(int(inboard[body].parent_body().index()))

        bodies = sorted((b for b in inboard), key=depth)
        slot = {world: -1, **{body: k for k, body in enumerate(bodies)}}
        reals, parents, dofs = [], [], []
        for body in bodies:
            joint = inboard[body]
            X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame()
            X_MB = joint.frame_on_child().GetFixedPoseInBodyFrame().inverse()
            if isinstance(joint, WeldJoint):
                X_MB = joint.X_FM().multiply(X_MB)  # the weld's fixed X_FM, folded in
                axis, dof = np.zeros(3), -1
            else:
                axis, dof = joint.revolute_axis(), joint.velocity_start()
            M = plant.get_body(joint.child_body().index()).CalcSpatialInertiaInBodyFrame(
                context)
            com = M.get_com()
            I_cm = M.Shift(com).CalcRotationalInertia().CopyToFullMatrix3()
            reals.extend([*X_PF.rotation().matrix().ravel(), *X_PF.translation(), *axis,
                          *X_MB.rotation().matrix().ravel(), *X_MB.translation(),
                          M.get_mass(), *com, *I_cm.ravel()])
            parents.append(slot[int(joint.parent_body().index())])
            dofs.append(dof)
        reflected = np.zeros(NUM_JOINTS)
        for i in plant.GetJointActuatorIndices():
            actuator = plant.get_joint_actuator(i)
            reflected[actuator.joint().velocity_start()] += actuator.default_reflected_inertia()
        X_BT = tcp.GetFixedPoseInBodyFrame()
        reals.extend([*reflected, *plant.gravity_field().gravity_vector(),
                      *X_BT.rotation().matrix().ravel(), *X_BT.translation()])
        self._reals = np.array(reals, dtype=float)
        self._ints = np.array(
            [len(bodies), slot[int(tcp.body().index())], slot[int(sensor.body().index())],
             slot[int(pointing.body().index())], *parents, *dofs], dtype=np.int64)
        for frame in (sensor, pointing):
            if not np.allclose(frame.GetFixedPoseInBodyFrame().GetAsMatrix4(), np.eye(4)):
                raise ValueError(f"ArmDynamics: {frame.name()!r} must be a body frame")

    def evaluate(self, x, out) -> bool:
        """Writes the terms at the joint state ``x`` = [q (rad); v (rad/s)] (12) into
        ``out`` (``arm_terms.SIZE``, ``arm_terms.LAYOUT``); False (``out`` unspecified) when
        ``x`` has a non-finite entry or the terms are not finite (a finite reading no arm
        can give, such as 1e308 rad/s: its velocities overflow), so that a reading like that
        is no reading, as a NaN is."""
        return _evaluate(x, self._ints, self._reals, out)


@kernel
def _cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@kernel
def _add(out, a, b):
    for i in range(3):
        out[i] = a[i] + b[i]


@kernel
def _sub(out, a, b):
    for i in range(3):
        out[i] = a[i] - b[i]


@kernel
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@kernel
def _mat_vec(A, x, out):
    """out = A x, A 3x3 (stored row by row, 9), x 3."""
    for i in range(3):
        out[i] = A[3 * i] * x[0] + A[3 * i + 1] * x[1] + A[3 * i + 2] * x[2]


@kernel
def _mat_mat(A, B, out):
    """out = A B, 3x3 each, row by row (9)."""
    for i in range(3):
        for j in range(3):
            out[3 * i + j] = (A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j]
                              + A[3 * i + 2] * B[6 + j])


@kernel
def _axis_rotation(axis, angle, out):
    """out = Rot(axis, angle) (row by row, 9), axis a unit 3-vector (Rodrigues)."""
    c, s = np.cos(angle), np.sin(angle)
    t = 1.0 - c
    x, y, z = axis[0], axis[1], axis[2]
    out[0], out[1], out[2] = c + t * x * x, t * x * y - s * z, t * x * z + s * y
    out[3], out[4], out[5] = t * x * y + s * z, c + t * y * y, t * y * z - s * x
    out[6], out[7], out[8] = t * x * z - s * y, t * y * z + s * x, c + t * z * z


@kernel
def _evaluate(x, ints, reals, out):
    """Writes the terms at x into out; False if x or the terms are not finite."""
    for value in x:
        if not np.isfinite(value):
            return False
    n = NUM_JOINTS
    nb, tcp, sensor, pointing = ints[0], ints[1], ints[2], ints[3]
    parent, dof = ints[4:4 + nb], ints[4 + nb:4 + 2 * nb]
    q, v = x[:n], x[n:2 * n]
    R, kin, u, o, outboard = _kinematics(q, v, nb, parent, dof, reals)
    H, Cv, tau_g = _joint_terms(R, kin, u, o, outboard, nb, reals)
    _frames(x, v, R, kin, u, o, outboard, nb, tcp, sensor, pointing, reals, H, Cv, tau_g,
            out)
    for value in out:
        if not np.isfinite(value):
            return False
    return True


@kernel
def _kinematics(q, v, nb, parent, dof, reals):
    """Per body, in W, at (q, v): R_WB (9, row by row), [p_WB, w, v, alpha, a] (5 x 3: the
    kinematics; row nb is the world), the joints' axes u and a point o on each (n x 3), and
    which joints each body moves with (nb x n)."""
    n = NUM_JOINTS
    R = np.empty((nb + 1, 9))
    kin = np.zeros((nb + 1, 5, 3))  # p, w, v, alpha, a; row nb: the world
    R[nb] = 0.0
    R[nb, 0] = R[nb, 4] = R[nb, 8] = 1.0
    u = np.zeros((n, 3))  # the joints' axes in W
    o = np.zeros((n, 3))  # a point on each axis, in W
    outboard = np.zeros((nb, n), dtype=np.bool_)  # body b moves with joint j
    R_WF, R_WM, R_FM = np.empty(9), np.empty(9), np.empty(9)
    p_WF, r, v_rel = np.empty(3), np.empty(3), np.empty(3)
    t1, t2, t3 = np.empty(3), np.empty(3), np.empty(3)
    for b in range(nb):
        k = b * _PER_BODY
        a = parent[b] if parent[b] >= 0 else nb
        if parent[b] >= 0:
            outboard[b] = outboard[a]
        R_P, (p_P, w_P, v_P, al_P, a_P) = R[a], kin[a]
        p_B, w_B, v_B, al_B, a_B = kin[b]
        _mat_mat(R_P, reals[k:k + 9], R_WF)
        _mat_vec(R_P, reals[k + 9:k + 12], p_WF)
        _add(p_WF, p_WF, p_P)
        j = dof[b]
        if j >= 0:
            _axis_rotation(reals[k + 12:k + 15], q[j], R_FM)
            _mat_mat(R_WF, R_FM, R_WM)
        else:
            for i in range(9):
                R_WM[i] = R_WF[i]
        _mat_mat(R_WM, reals[k + 15:k + 24], R[b])
        _mat_vec(R_WM, reals[k + 24:k + 27], p_B)
        _add(p_B, p_B, p_WF)
        _sub(r, p_B, p_P)
        _cross(w_P, r, t1)
        _cross(w_P, t1, t2)
        _cross(al_P, r, t3)
        for i in range(3):
            w_B[i], v_B[i], al_B[i] = w_P[i], v_P[i] + t1[i], al_P[i]
            a_B[i] = a_P[i] + t3[i] + t2[i]
        if j >= 0:
            outboard[b, j] = True
            _mat_vec(R_WF, reals[k + 12:k + 15], u[j])
            o[j] = p_WF
            qd = v[j]
            _sub(r, p_B, p_WF)
            _cross(u[j], r, t1)
            for i in range(3):
                v_rel[i] = qd * t1[i]
                w_B[i] += qd * u[j, i]
                v_B[i] += v_rel[i]
            _cross(w_P, u[j], t2)
            for i in range(3):
                al_B[i] += qd * t2[i]
            _cross(w_P, v_rel, t2)
            _cross(u[j], v_rel, t3)
            for i in range(3):
                a_B[i] += 2.0 * t2[i] + qd * t3[i]
    return R, kin, u, o, outboard


@kernel
def _joint_terms(R, kin, u, o, outboard, nb, reals):
    """(H, C v, tau_g) in joint space from the bodies' kinematics (``_kinematics``)."""
    n = NUM_JOINTS
    t1, t2, t3 = np.empty(3), np.empty(3), np.empty(3)
    H = np.zeros((n, n))
    Cv = np.zeros(n)
    tau_g = np.zeros(n)
    m_base = nb * _PER_BODY
    g = reals[m_base + n:m_base + n + 3]
    J = np.zeros((n, 3))  # per joint, the body's Jacobian at its centre of mass
    c, f, torque, lever = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    I_B, I_W, Iw, Iu = np.empty(9), np.empty(9), np.empty(3), np.empty((n, 3))
    for b in range(nb):
        k = b * _PER_BODY
        m = reals[k + 27]
        R_B, (p_B, w_B, v_B, al_B, a_B) = R[b], kin[b]
        _mat_vec(R_B, reals[k + 28:k + 31], c)
        # I_W = R I_B R^T
        _mat_mat(R_B, reals[k + 31:k + 40], I_B)
        for i in range(3):
            for jj in range(3):
                I_W[3 * i + jj] = (I_B[3 * i] * R_B[3 * jj] + I_B[3 * i + 1] * R_B[3 * jj + 1]
                                   + I_B[3 * i + 2] * R_B[3 * jj + 2])
        _cross(w_B, c, t1)
        _cross(w_B, t1, t2)
        _cross(al_B, c, t3)
        for i in range(3):
            f[i] = m * (a_B[i] + t3[i] + t2[i])
        _mat_vec(I_W, w_B, Iw)
        _cross(w_B, Iw, t1)
        _mat_vec(I_W, al_B, torque)
        _add(torque, torque, t1)
        for jj in range(n):
            if outboard[b, jj]:
                for i in range(3):
                    lever[i] = p_B[i] + c[i] - o[jj, i]
                _cross(lever, f, t1)
                Cv[jj] += _dot(u[jj], torque) + _dot(u[jj], t1)
                _cross(u[jj], lever, t2)  # u x lever: the centre of mass's Jacobian column
                tau_g[jj] += m * _dot(t2, g)
                J[jj, 0], J[jj, 1], J[jj, 2] = t2[0], t2[1], t2[2]
                _mat_vec(I_W, u[jj], Iu[jj])
        for i in range(n):
            if outboard[b, i]:
                for jj in range(i + 1):
                    if outboard[b, jj]:
                        h = m * _dot(J[i], J[jj]) + _dot(u[i], Iu[jj])
                        H[i, jj] += h
                        if jj != i:
                            H[jj, i] += h
    for jj in range(n):
        H[jj, jj] += reals[m_base + jj]
    return H, Cv, tau_g


@kernel
def _frames(x, v, R, kin, u, o, outboard, nb, tcp, sensor, pointing, reals, H, Cv, tau_g,
            out):
    """The tcp's pose, velocity, Jacobians and J-dot v, the sensor's Jacobian, and every
    term written into ``out`` (``_write``)."""
    n = NUM_JOINTS
    m_base = nb * _PER_BODY
    r, t1, t2, t3 = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    # The frames: T on its body by X_BT, S and P body frames.
    R_WT, p_WT = np.empty(9), np.empty(3)
    _mat_mat(R[tcp], reals[m_base + n + 3:m_base + n + 12], R_WT)
    _mat_vec(R[tcp], reals[m_base + n + 12:m_base + n + 15], p_WT)
    p_T, w_T, a_T, al_T = kin[tcp, 0], kin[tcp, 1], kin[tcp, 4], kin[tcp, 3]
    _add(p_WT, p_WT, p_T)
    J_WT = np.zeros((3, n))
    J_WS = np.zeros((6, n))
    v_WT = np.zeros(3)
    for jj in range(n):
        if outboard[tcp, jj]:
            _sub(r, p_WT, o[jj])
            _cross(u[jj], r, t1)
            for i in range(3):
                J_WT[i, jj] = t1[i]
                v_WT[i] += v[jj] * t1[i]
        if outboard[sensor, jj]:
            _sub(r, kin[sensor, 0], o[jj])
            _cross(u[jj], r, t1)
            for i in range(3):
                J_WS[i, jj] = u[jj, i]
                J_WS[3 + i, jj] = t1[i]
    _sub(r, p_WT, p_T)
    _cross(w_T, r, t1)
    _cross(w_T, t1, t2)
    _cross(al_T, r, t3)
    _write(out, H, Cv, tau_g, R_WT, p_WT, v_WT, J_WT, J_WS, R[sensor], R[pointing], x)
    Jdot = arm_terms.Jdot_v_WT(out)
    for i in range(3):
        Jdot[i] = a_T[i] + t3[i] + t2[i]




@kernel
def _write(out, H, Cv, tau_g, R_WT, p_WT, v_WT, J_WT, J_WS, R_WS, R_WP, x):
    """The terms into ``out`` at their places (``arm_terms``); rotations row by row (9)."""
    arm_terms.H(out)[:, :] = H
    arm_terms.Cv(out)[:] = Cv
    arm_terms.tau_g(out)[:] = tau_g
    arm_terms.R_WT(out)[:, :] = R_WT.reshape((3, 3))
    arm_terms.p_WT(out)[:] = p_WT
    arm_terms.v_WT(out)[:] = v_WT
    arm_terms.J_WT(out)[:, :] = J_WT
    arm_terms.R_WS(out)[:, :] = R_WS.reshape((3, 3))
    arm_terms.J_WS(out)[:, :] = J_WS
    arm_terms.R_WP(out)[:, :] = R_WP.reshape((3, 3))
    arm_terms.q(out)[:] = x[:6]
    arm_terms.v(out)[:] = x[6:12]
