"""The arm's state as the controller's model gives it: the terms every model-based block and
check reads, and what the model says once about the arm's joints.

``ArmState`` holds the model at one joint state (H, C v, tau_g, the tool frames' poses,
velocities and Jacobians); ``ArmStateEvaluator`` computes it (the ``ArmModel`` block once per
reading, the checks at the start). ``WristRoles`` says what each wrist joint does;
``joint_state_indices`` and ``check_wrist_model`` map and check the model's joints.
"""

import dataclasses as dc
import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from grinding.model import arm_terms
from grinding.model.arm_dynamics import ArmDynamics, supports
from grinding.model.robot import TCP_FRAME, TOOL_BODY, arm_joints, set_arm_positions


def joint_state_indices(plant, joint_names=None):
    """Returns (q_index, v_index): where each named joint (default: the arm's joints, base
    to flange, ``grinding.model.robot.arm_joints``) sits in ``plant``'s q and v.

    ``measured_state`` is in joint order, the plant's state in its tree's; this maps one
    onto the other. Raises ValueError unless ``plant`` is a finalized MultibodyPlant
    holding each joint with one position and one velocity (the arm's revolute joints).
    """
    if not isinstance(plant, MultibodyPlant):
        raise ValueError(f"plant must be a pydrake MultibodyPlant, got {type(plant).__name__}")
    if not plant.is_finalized():
        raise ValueError("plant must be finalized (call plant.Finalize() first)")
    if joint_names is None:
        if not plant.HasBodyNamed(TOOL_BODY):
            raise ValueError(f"plant must hold the arm and its tool (body {TOOL_BODY!r}; "
                             "grinding.model.robot.make_arm_model)")
        joint_names = [joint.name() for joint in arm_joints(plant)]
    q_index, v_index = [], []
    for name in joint_names:
        if not plant.HasJointNamed(name):
            raise ValueError(f"plant must hold the arm joint {name!r} (grinding.model.robot)")
        joint = plant.GetJointByName(name)
        if joint.num_positions() != 1 or joint.num_velocities() != 1:
            raise ValueError(f"plant joint {name!r} must have one position and one velocity")
        q_index.append(joint.position_start())
        v_index.append(joint.velocity_start())
    return np.array(q_index), np.array(v_index)


@dc.dataclass(frozen=True)
class WristRoles:
    """What each wrist joint (joints 4-6, indices 0-2 of the wrist) does, found from the
    kinematics at the working pose (``wrist_roles``): the ``axle`` joint is the one whose
    axis lies along the disc axle (it takes the grinding torque: the paper's shock
    absorber); the two ``pointing`` joints (in chain order) turn the disc axis onto the wall
    normal. Roll-pitch-yaw (the project's arm: axle joint 4) and roll-bend-roll (KUKA
    A4-A5-A6, ABB 4-5-6, PUMA: axle joint 6) wrists alike."""

    axle: int
    pointing: tuple
    names: tuple
    """The wrist joints' names, joints 4-6."""

    @property
    def pointing_mask(self) -> np.ndarray:
        """(3,) bool: True on the pointing joints."""
        return np.array([i in self.pointing for i in range(3)])


def wrist_roles(plant, q=None) -> WristRoles:
    """The ``WristRoles`` of the arm in ``plant`` (finalized, with the tool) at joint
    positions ``q`` (rad, joint order; default: all zero): the axle joint is the wrist
    joint whose axis makes the smallest angle with the disc axis x_T."""
    joints = arm_joints(plant)[3:6]
    context = plant.CreateDefaultContext()
    if q is not None:
        set_arm_positions(plant, context, q)
    u = plant.GetFrameByName(TCP_FRAME).CalcPoseInWorld(context).rotation().matrix()[:, 0]
    along = [abs(float(u @ (joint.frame_on_parent().CalcPoseInWorld(context).rotation()
                            .matrix() @ joint.revolute_axis()))) for joint in joints]
    axle = int(np.argmax(along))
    return WristRoles(axle, tuple(i for i in range(3) if i != axle),
                      tuple(joint.name() for joint in joints))


def _term(name):
    start, stop, shape = arm_terms.PARTS[name]
    always = name in ("q", "v")

    def view(self):
        return self.terms[start:stop].reshape(shape) if always or self.finite else None
    return property(view)


class ArmState:
    """The model of the arm at one measured state; every array read-only, in joint order
    (the arm's joints base to flange), frames W (world), T (``tcp``: disc face centre, +x_T
    along the disc axis), S (the F/T sensor frame, the tool body frame at the flange), P
    (the body frame of the body the first pointing wrist joint is mounted on: link_4 of
    the project's arm, the forearm link_3 of a roll-bend-roll wrist; ``WristRoles``).

    - ``finite``: False when the reading has a non-finite entry; then only ``q`` and ``v``
      are set (the rest None) and every reader holds its last output.
    - ``q`` (6, rad), ``v`` (6, rad/s): the measured joint state.
    - ``H`` (6x6, kg m^2): the mass matrix H(q).
    - ``Cv`` (6, N m): C(q, v) v, the velocity-product (bias) term (``CalcBiasTerm``).
    - ``tau_g`` (6, N m): the gravity generalized forces, = -g(q) (Drake's sign).
    - ``R_WT`` (3x3), ``p_WT`` (3, m), ``v_WT`` (3, m/s): the pose and translational
      velocity of T in W.
    - ``J_WT`` (3x6, m/rad): dp_WT/dq, T's translational Jacobian in W (w.r.t. v).
    - ``Jdot_v_WT`` (3, m/s^2): T's bias translational acceleration, Jdot v.
    - ``R_WS`` (3x3), ``J_WS`` (6x6): S's orientation, and its spatial velocity Jacobian at
      So in W, rows [angular; translational].
    - ``R_WP`` (3x3): P's orientation.
    - ``terms``: all of them in one read-only buffer (``grinding.model.arm_terms``; NaN but
      q and v when not finite), what compiled kernels take; each term above is a view of it.
    """

    __slots__ = ("finite", "terms")

    def __init__(self, q, v, H=None, Cv=None, tau_g=None, R_WT=None, p_WT=None, v_WT=None,
                 J_WT=None, Jdot_v_WT=None, R_WS=None, J_WS=None, R_WP=None):
        terms = np.full(arm_terms.SIZE, np.nan)
        self.finite = H is not None
        values = dict(H=H, Cv=Cv, tau_g=tau_g, R_WT=R_WT, p_WT=p_WT, v_WT=v_WT, J_WT=J_WT,
                      Jdot_v_WT=Jdot_v_WT, R_WS=R_WS, J_WS=J_WS, R_WP=R_WP) \
            if self.finite else {}
        for name, value in dict(values, q=q, v=v).items():
            start, stop, _ = arm_terms.PARTS[name]
            terms[start:stop] = np.ravel(value)
        terms.setflags(write=False)
        self.terms = terms

    @classmethod
    def of(cls, terms):
        """The (finite) state whose buffer is ``terms`` (read-only, ``arm_terms``' layout),
        kept as it is."""
        state = cls.__new__(cls)
        state.terms, state.finite = terms, True
        return state

    q, v, H, Cv, tau_g = (_term(name) for name in ("q", "v", "H", "Cv", "tau_g"))
    R_WT, p_WT, v_WT, J_WT, Jdot_v_WT = (
        _term(name) for name in ("R_WT", "p_WT", "v_WT", "J_WT", "Jdot_v_WT"))
    R_WS, J_WS, R_WP = (_term(name) for name in ("R_WS", "J_WS", "R_WP"))


class ArmStateEvaluator:
    """Evaluates the arm's model at joint states: what every ``ArmState`` needs of the model,
    found once (the joints' indices in the model's q and v, the frames T, S and P).

    ``plant``: the controller's model (``grinding.model.robot.make_arm_model(arm)``), a
    finalized MultibodyPlant holding the arm (six one-dof joints from the base to the tool),
    the frame ``tcp`` and the body ``tool``; only read. ``roles``: the wrist's
    ``WristRoles`` at the working pose (default: ``wrist_roles(plant)``, at q = 0), whose
    first pointing joint's parent body is P.

    For a model of the arm alone (its six joints in joint order, the rest welded)
    ``compiled`` is True and ``at`` is one compiled call from the model's parameters
    (``grinding.model.arm_dynamics``, a few microseconds); otherwise the terms come from
    pydrake's calls on a context of the model (``set_state`` then ``terms``, about 100 us).
    """

    def __init__(self, plant, roles: WristRoles | None = None):
        q_index, v_index = joint_state_indices(plant)
        for name in (TCP_FRAME,):
            if not plant.HasFrameNamed(name):
                raise ValueError(f"plant must hold the frame {name!r} (grinding.model.robot)")
        if not plant.HasBodyNamed(TOOL_BODY):
            raise ValueError(f"plant must hold the body {TOOL_BODY!r} (grinding.model.robot)")
        self.plant = plant
        self.joint_names = tuple(joint.name() for joint in arm_joints(plant))
        """The arm's joints, base to flange: the order of every joint vector."""
        self.roles = wrist_roles(plant) if roles is None else roles
        """The wrist joints' roles (``WristRoles``)."""
        n = len(self.joint_names)
        self.n = n
        identity = (np.array_equal(q_index, np.arange(n)) and np.array_equal(v_index, np.arange(n))
                    and plant.num_positions() == n and plant.num_velocities() == n)
        self._q_index, self._v_index = (None, None) if identity else (q_index, v_index)
        self._vv = None if identity else np.ix_(v_index, v_index)
        self._tcp = plant.GetFrameByName(TCP_FRAME)
        self._sensor = plant.GetBodyByName(TOOL_BODY).body_frame()
        # R_WS = R_WT R_TS when the tcp frame is fixed on the tool body (one pose less a step)
        self._R_TS = (self._tcp.CalcPose(plant.CreateDefaultContext(), self._sensor)
                      .rotation().inverse().matrix()
                      if self._tcp.body().index() == self._sensor.body().index() else None)
        wrist = arm_joints(plant)[3:6]
        self._pointing_parent = wrist[self.roles.pointing[0]].parent_body().body_frame()
        self._world = plant.world_frame()
        self._zero3 = np.zeros(3)
        self._zero31 = np.zeros((3, 1))
        self._dynamics = (ArmDynamics(plant, self._tcp, self._sensor, self._pointing_parent)
                          if identity and supports(plant) else None)

    @property
    def compiled(self) -> bool:
        """Whether ``at`` computes the terms in one compiled call (no model context)."""
        return self._dynamics is not None

    def at(self, x) -> ArmState:
        """The ``ArmState`` at the reading ``x`` = [q; v] (joint order) by the compiled
        call; only when ``compiled``."""
        terms = np.empty(arm_terms.SIZE)
        if not self._dynamics.evaluate(x, terms):
            return ArmState(x[:self.n], x[self.n:])
        terms.setflags(write=False)
        return ArmState.of(terms)

    def evaluate(self, q, v) -> ArmState:
        """The ``ArmState`` at joint positions ``q`` (rad) and velocities ``v`` (rad/s), in
        joint order (on a fresh model context unless ``compiled``)."""
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        if not _finite(q, v):
            return ArmState(q, v)
        if self.compiled:
            return self.at(np.concatenate([q, v]))
        plant_context = self.plant.CreateDefaultContext()
        self.set(plant_context, q, v)
        return self.terms(q, v, plant_context)

    def set_state(self, plant_context, x) -> None:
        """Sets the reading ``x`` = [q; v] (joint order) in ``plant_context``."""
        if self._q_index is None:
            self.plant.SetPositionsAndVelocities(plant_context, x)
        else:
            self.set(plant_context, x[:self.n], x[self.n:])

    def set(self, plant_context, q, v) -> None:
        """Sets the joint positions ``q`` and velocities ``v`` (joint order)."""
        plant = self.plant
        if self._q_index is None:
            plant.SetPositionsAndVelocities(plant_context, np.concatenate([q, v]))
            return
        q_full = plant.GetPositions(plant_context).copy()
        v_full = plant.GetVelocities(plant_context).copy()
        q_full[self._q_index], v_full[self._v_index] = q, v
        plant.SetPositions(plant_context, q_full)
        plant.SetVelocities(plant_context, v_full)

    def terms(self, q, v, plant_context) -> ArmState:
        """The ``ArmState`` of the state set in ``plant_context`` (``q``, ``v`` as set)."""
        plant, W, kV = self.plant, self._world, JacobianWrtVariable.kV
        H = plant.CalcMassMatrix(plant_context)
        Cv = plant.CalcBiasTerm(plant_context)
        tau_g = plant.CalcGravityGeneralizedForces(plant_context)
        X_WT = self._tcp.CalcPoseInWorld(plant_context)
        J_WT = plant.CalcJacobianTranslationalVelocity(plant_context, kV, self._tcp,
                                                       self._zero3, W, W)
        Jdot_v_WT = plant.CalcBiasTranslationalAcceleration(plant_context, kV, self._tcp,
                                                            self._zero31, W, W)[:, 0]
        J_WS = plant.CalcJacobianSpatialVelocity(plant_context, kV, self._sensor,
                                                 self._zero3, W, W)
        if self._q_index is not None:
            v_index = self._v_index
            H, Cv, tau_g = H[self._vv], Cv[v_index], tau_g[v_index]
            J_WT, J_WS = J_WT[:, v_index], J_WS[:, v_index]
        R_WT = X_WT.rotation().matrix()
        return ArmState(
            q, v, H=H, Cv=Cv, tau_g=tau_g, R_WT=R_WT, p_WT=X_WT.translation().copy(),
            v_WT=J_WT @ v, J_WT=J_WT, Jdot_v_WT=Jdot_v_WT,
            R_WS=(self._sensor.CalcPoseInWorld(plant_context).rotation().matrix()
                  if self._R_TS is None else R_WT @ self._R_TS),
            J_WS=J_WS,
            R_WP=self._pointing_parent.CalcPoseInWorld(plant_context).rotation().matrix())


def _finite(q, v) -> bool:
    return all(math.isfinite(x) for x in q) and all(math.isfinite(x) for x in v)


def check_wrist_model(plant, name="plant"):
    """The wrist's position and velocity indices, joints (joints 4-6 of the arm) and the
    tool body frame.

    Raises ValueError naming the argument if ``plant`` is not a finalized float
    MultibodyPlant holding the arm (six 1-dof joints from the base to the tool body).
    """
    if not isinstance(plant, MultibodyPlant):
        raise ValueError(f"{name} must be a MultibodyPlant (float), got {type(plant).__name__}")
    if not plant.is_finalized():
        raise ValueError(f"{name} must be finalized")
    if not plant.HasBodyNamed(TOOL_BODY):
        raise ValueError(f"{name} must hold the arm and its body {TOOL_BODY!r}")
    joints = arm_joints(plant)
    if len(joints) != 6 or any(j.num_velocities() != 1 or j.num_positions() != 1
                               for j in joints):
        raise ValueError(f"{name}: the arm must have six 1-dof (revolute) joints from the "
                         f"base to the tool, has {[j.name() for j in joints]}")
    joints = joints[3:]
    return (np.array([j.position_start() for j in joints]),
            np.array([j.velocity_start() for j in joints]), joints,
            plant.GetBodyByName(TOOL_BODY).body_frame())
