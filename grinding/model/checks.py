"""A scenario checked against its arm's model: what the model rules out.

``load_scenario`` checks a scenario as data; the operating point
(``grinding.model.operating_point``) checks it against the model of its arm with these
functions, and fills in what the model decides:

- the arm (``check_arm``): six actuated revolute joints in a chain from the base to the
  flange, each with effort and velocity limits, nothing else movable; a spherical wrist
  (the axes of joints 4-6 meet in one point within ``WRIST_TOLERANCE_M`` over the joint
  range); the flange there, no name the tool's model uses (``grinding.model.robot``);
- the start ``arm.q0``, or when it is empty the start solved by inverse kinematics from
  ``task.start`` along ``task.wall_normal`` (``start_configuration``): within the joint
  limits by the safety layer's margin and away from singularities (``start_problems``,
  ``check_start``);
- the force loop's gain below 1 with the normal force estimator in it
  (``check_force_estimation``);
- the path's first waypoint away from the tcp at the start (``check_path_start``);
- ``safety.joint_position_limits`` within the arm's (``check_safety``); the reflex's loop
  gain below 1 (``check_reflex``); the wrist's feedthrough below 1
  (``grinding.model.gains.admittance_frequency``).

Every problem raises ScenarioError with one line naming the field (the CLI exits 2).
"""

import math

import numpy as np
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import Solve

from grinding.model.arm_state import ArmStateEvaluator, wrist_roles
from grinding.model.estimation import (EstimatorNoise, estimator_gain, force_loop_gain,
                                       secant_error)
from grinding.model.robot import TCP_FRAME, arm_joints, joint_limits, make_arm_model
from grinding.scenario import Safety, Scenario, ScenarioError, Task, require

WRIST_TOLERANCE_M = 1e-3
"""m: how far apart the axes of joints 4-6 may pass and still count as meeting in one
point: the wrist's decoupling is then exact to the tcp's position error budget (the paper's
5 mm after contact) and the orientation command's closed form holds."""
WRIST_SAMPLES = 64
"""Configurations, drawn over the joint range (seed 0), at which the wrist axes are met."""
IK_STARTS = 8
"""Initial guesses of the start's inverse kinematics: mid-range, then seeded draws."""


def arm_model(scenario: Scenario):
    """The controller's model of ``scenario``'s arm and tool, checked (``check_arm``)."""
    arm = scenario.arm
    try:
        model = make_arm_model(arm)
    except ValueError as error:
        raise ScenarioError(str(error)) from None
    except RuntimeError as error:
        first = (str(error).strip().splitlines() or ["cannot be parsed"])[0]
        raise ScenarioError(f"arm.urdf = {arm.urdf!r}: {first}") from None
    check_arm(model, arm.urdf)
    return model


def check_arm(model, urdf: str) -> None:
    """The arm in ``model`` (with the tool) is a 6-R chain from its base to the flange with
    actuators, effort and velocity limits on each joint and a spherical wrist; ScenarioError
    naming ``arm.urdf`` otherwise."""
    where = f"arm.urdf = {urdf!r}"
    joints = arm_joints(model)
    names = [j.name() for j in joints]
    if len(joints) != 6 or any(j.type_name() != "revolute" for j in joints):
        raise ScenarioError(
            f"{where}: the chain from the base to the flange must be six revolute joints, "
            f"is {[f'{j.name()} ({j.type_name()})' for j in joints]}")
    if model.num_velocities() != 6:
        others = [model.get_joint(i).name() for i in model.GetJointIndices()
                  if model.get_joint(i).num_velocities() and model.get_joint(i).name()
                  not in names]
        raise ScenarioError(f"{where}: joints {others} move off the chain from the base to "
                            "the flange (weld them: the controller drives a 6-R arm)")
    actuated = {model.get_joint_actuator(a).joint().name(): model.get_joint_actuator(a)
                for a in model.GetJointActuatorIndices()}
    for joint in joints:
        actuator = actuated.get(joint.name())
        if actuator is None or not 0 < actuator.effort_limit() < math.inf:
            raise ScenarioError(f"{where}: joint {joint.name()!r} needs an actuator with an "
                                "effort limit (a <transmission> and <limit effort> > 0)")
        velocity = joint.velocity_upper_limits()[0]
        if not 0 < velocity < math.inf:
            raise ScenarioError(f"{where}: joint {joint.name()!r} needs a velocity limit "
                                "(<limit velocity> > 0)")
    offset, q = wrist_axes_offset(model)
    if offset > WRIST_TOLERANCE_M:
        raise ScenarioError(
            f"{where}: not a spherical wrist: the axes of {names[3:]} pass up to "
            f"{1e3 * offset:.1f} mm from the point nearest all three at q = {_short(q)} "
            f"(they must meet within {1e3 * WRIST_TOLERANCE_M:g} mm over the joint range)")


def wrist_axes_offset(model, samples: int = WRIST_SAMPLES) -> tuple:
    """(m, q): the largest distance from the axes of joints 4-6 to the point nearest all
    three, over ``samples`` configurations drawn in the joint range (seed 0), and where."""
    joints = arm_joints(model)
    lower = np.maximum([j.position_lower_limits()[0] for j in joints], -math.pi)
    upper = np.minimum([j.position_upper_limits()[0] for j in joints], math.pi)
    rng = np.random.default_rng(0)
    context = model.CreateDefaultContext()
    worst = (0.0, np.zeros(6))
    for q in [np.zeros(6)] + list(rng.uniform(lower, upper, (samples, 6))):
        for joint, value in zip(joints, q):
            joint.set_angle(context, value)
        lines = []
        for joint in joints[3:]:
            X = joint.frame_on_parent().CalcPoseInWorld(context)
            a = X.rotation().matrix() @ joint.revolute_axis()
            lines.append((X.translation(), np.eye(3) - np.outer(a, a)))
        A = sum(P for _, P in lines)
        c = np.linalg.lstsq(A, sum(P @ p for p, P in lines), rcond=None)[0]
        offset = max(np.linalg.norm(P @ (c - p)) for p, P in lines)
        if offset > worst[0]:
            worst = (offset, q)
    return worst


def start_configuration(scenario: Scenario, model=None) -> np.ndarray:
    """The start ``arm.q0`` (rad, joint order), or when it is empty the one Drake's
    InverseKinematics finds: the tcp at ``task.start`` with the disc axis along
    ``task.wall_normal`` (two points of the axis held: the roll about it is free), inside
    the joint limits by ``safety.position_margin``, nearest the middle of the joint
    ranges, from ``IK_STARTS`` initial guesses; of the solutions clear of singularities
    (``start_problems``' measures) the one nearest mid-range, or failing that the one
    farthest from a singularity. ScenarioError if none."""
    if scenario.arm.q0:
        return np.array(scenario.arm.q0, dtype=float)
    model = model or arm_model(scenario)
    joints = arm_joints(model)
    limits = effective_limits(scenario.safety, joint_limits(model))
    margin = scenario.safety.position_margin
    lower, upper = limits[:, 0] + margin, limits[:, 1] - margin
    start = np.asarray(scenario.task.start, dtype=float)
    n = np.asarray(scenario.task.wall_normal, dtype=float)
    n = n / np.linalg.norm(n)
    tcp, world = model.GetFrameByName(TCP_FRAME), model.world_frame()
    index = [j.position_start() for j in joints]
    rng = np.random.default_rng(0)
    middle, span = (lower + upper) / 2, np.maximum(upper - lower, 1e-6)
    solutions = []  # (fit for the task (>= 1: no problem), distance from mid-range, q0)
    for k in range(IK_STARTS):
        ik = InverseKinematics(model, with_joint_limits=False)
        q = ik.q()
        arm_q = q[index]
        ik.prog().AddBoundingBoxConstraint(lower, upper, arm_q)
        for along in (0.0, 0.1):  # the tcp and a point 0.1 m along the disc axis
            target = start + along * n
            ik.AddPositionConstraint(tcp, [along, 0.0, 0.0], world, target, target)
        ik.prog().AddQuadraticErrorCost(np.diag(1.0 / span**2), middle, arm_q)
        guess = np.zeros(model.num_positions())
        guess[index] = middle if k == 0 else rng.uniform(lower, upper)
        result = Solve(ik.prog(), guess)
        if result.is_success():
            q0 = result.GetSolution(q)[index]
            solutions.append((min(_start_score(scenario, model, q0), 1.0),
                              -float(np.sum(((q0 - middle) / span)**2)), k, q0))
    best = max(solutions)[-1] if solutions else None
    if best is None:
        raise ScenarioError(
            f"task.start = {_short(scenario.task.start)}: the arm cannot put the disc "
            f"centre there with its axis along task.wall_normal = {_short(n)} within its "
            f"joint limits (less safety.position_margin = {margin:g} rad)")
    return best


def _start_measures(scenario: Scenario, model, q0) -> dict:
    """At ``q0``: the smallest singular value of the tcp's translational Jacobian in joints
    1-3 (m/rad) and of the pointing joints' turn of the disc axis (rad/rad), with the least
    each must be (the task's feed v_max, and the orientation command's max_rate, at the
    joints' velocity limits), and the closest joint's distance to its limit (rad)."""
    state = ArmStateEvaluator(model).evaluate(q0, np.zeros(6))
    limits = joint_limits(model)
    roles = wrist_roles(model, q0)
    u = state.R_WT[:, 0]
    axes = state.J_WS[:3, 3:]  # the wrist joints' axes in W
    pointing = np.column_stack([np.cross(axes[:, i], u) for i in roles.pointing])
    velocity = limits["velocity"]
    bounds = effective_limits(scenario.safety, limits)
    return dict(
        arm=np.linalg.svd(state.J_WT[:, :3], compute_uv=False)[-1],
        arm_least=scenario.task.v_max / velocity[:3].min(),
        # the wrist turns the tool about any axis, and its pointing joints the disc axis
        wrist=min(np.linalg.svd(axes, compute_uv=False)[-1],
                  np.linalg.svd(pointing, compute_uv=False)[-1]),
        wrist_least=scenario.controller.wrist.orientation_max_rate / velocity[3:].min(),
        margin=float(np.min(np.minimum(q0 - bounds[:, 0], bounds[:, 1] - q0))),
        roles=roles, state=state, limits=limits)


def _start_score(scenario, model, q0) -> float:
    m = _start_measures(scenario, model, q0)
    return min(m["arm"] / m["arm_least"], m["wrist"] / m["wrist_least"],
               m["margin"] / scenario.safety.position_margin)


def start_problems(scenario: Scenario, model, q0, force_limit: float) -> list:
    """What is wrong with the start ``q0`` (rad, joint order), as phrases (empty: nothing):
    outside the joint limits (the arm's or ``safety.joint_position_limits``) by the safety
    layer's margin, where the joint guard would act at once; near a singularity of joints
    1-3, where moving the tcp at the task's feed ``task.v_max`` would need more than the
    joints' velocity limits (the smallest singular value of the tcp's translational
    Jacobian below v_max / v_limit); near a singularity of the wrist, where the wrist could
    not turn the tool about every axis, or its pointing joints the disc axis, at the
    orientation command's ``max_rate`` within their velocity limits (the smallest singular
    value of the wrist's axes, and of the pointing joints' turns of the disc axis); or
    unable to push ``force_limit`` (N) along the disc axis and hold the arm within the
    joints' effort limits."""
    if len(q0) != 6 or not np.all(np.isfinite(q0)):
        return [f"has {len(q0)} entries, the arm has 6 joints"]
    m = _start_measures(scenario, model, q0)
    names = m["roles"].names
    joint_names = [j.name() for j in arm_joints(model)]
    margin = scenario.safety.position_margin
    bounds = effective_limits(scenario.safety, m["limits"])
    problems = []
    for name, q, (lo, hi) in zip(joint_names, q0, bounds):
        if not lo + margin <= q <= hi - margin:
            problems.append(f"puts {name} at {q:.4g} rad, not inside its limits "
                            f"[{lo:.4g}, {hi:.4g}] (the arm's, or safety.joint_position_limits) "
                            f"by safety.position_margin = {margin:g} rad")
    if m["arm"] < m["arm_least"]:
        problems.append(f"is near a singularity of {joint_names[:3]}: the tcp moves at most "
                        f"{m['arm']:.3g} m per rad there, below task.v_max / the joints' "
                        f"velocity limit = {m['arm_least']:.3g}")
    if m["wrist"] < m["wrist_least"]:
        problems.append(f"is near a singularity of the wrist {list(names)}: it turns the "
                        f"tool (or its pointing joints the disc axis) at most "
                        f"{m['wrist']:.3g} rad per rad there, below orientation_max_rate / "
                        f"the joints' velocity limit = {m['wrist_least']:.3g}")
    state, limits = m["state"], m["limits"]
    force = force_limit
    tau = -state.tau_g + state.J_WT.T @ (force * state.R_WT[:, 0])
    over = np.flatnonzero(np.abs(tau) > limits["effort"])
    if over.size:
        j = int(over[0])
        problems.append(f"cannot push {force:g} N along the disc axis (the force limit): "
                        f"{joint_names[j]} would need {abs(tau[j]):.0f} N m, its effort "
                        f"limit is {limits['effort'][j]:g} N m")
    return problems


def check_start(scenario: Scenario, model, q0, force_limit: float) -> None:
    """ScenarioError naming ``arm.q0`` (or ``task.start``, which it was solved from) with
    the first of ``start_problems``, if any."""
    problems = start_problems(scenario, model, q0, force_limit)
    if problems:
        field = "arm.q0" if scenario.arm.q0 else "task.start"
        raise ScenarioError(f"{field} = {_short(scenario.arm.q0 or scenario.task.start)}: "
                            f"the start {problems[0]}")


def check_force_estimation(scenario: Scenario, noise: EstimatorNoise) -> None:
    """The force loop with the normal force estimator in it (``NormalForceEstimator``): on a
    stiff wall its gain is K_PF times the estimate's largest answer to the true force, which
    is 1 while the stiffness estimate does not exceed the wall's, and (L + 2 (1 - L) rho) /
    (2 - L) when it does by rho (``force_loop_gain``). rho: a secant's three-sigma error from
    the encoders' count at the tcp (at the start: ``noise``, ``EstimatorNoise``); L: the
    estimator's gain there (at least the F/T low-pass's step); over walls from 1/100 to 100
    times the nominal stiffness (``controller.design_contact_stiffness``). ScenarioError
    naming ``controller.K_PF`` if it reaches 1."""
    c = scenario.controller
    force_std, speed_std, position_std, min_gain = (
        noise.force_std, noise.speed_std, noise.position_std, noise.filter_step)
    gain, k = max((force_loop_gain(c.K_PF, estimator_gain(
        force_std, speed_std, k, c.control_period, min_gain),
        1.0 + secant_error(position_std, k)), k)
        for k in c.design_contact_stiffness * np.logspace(-2, 2, 41))
    if gain >= 1.0:
        raise ScenarioError(
            f"controller.K_PF = {c.K_PF}: must be lower: with the force estimator the force "
            f"loop's gain on a {k:.3g} N/m wall is {gain:.3f} (it must be < 1; the encoders' count at "
            "the tcp makes the stiffness estimate's three-sigma error too large for it)")


def check_path_start(task: Task, p_start) -> None:
    """The path starts at the tcp's position at the start, ``p_start`` (m, in W): its first
    waypoint must be somewhere else (an area task's raster starts from there)."""
    if task.area is not None:
        return
    if math.dist(p_start, task.waypoints[0]) < 1e-3:
        raise ScenarioError(f"task.waypoints = {_short(task.waypoints[0])}...: must have a "
                            f"first point at least 1 mm from the tcp's start {_short(p_start)}")


def check_reflex(scenario: Scenario) -> None:
    """The ForceLimiter's reflex against a stiff wall: there the measured force follows the
    command within a sample, and at the Nyquist rate the reflex's loop gain is
    K_r + K_ri h / 2, which must stay below 1."""
    f = scenario.safety
    gain = f.reflex_gain + f.reflex_integral_gain * scenario.controller.control_period / 2
    require(gain < 1, "safety.reflex_gain", f.reflex_gain,
            "below 1 - safety.reflex_integral_gain x controller.control_period / 2 = "
            f"{1 - gain + f.reflex_gain:g} (the reflex's loop gain on a stiff wall < 1)")


def check_safety(safety: Safety, limits: dict) -> None:
    """``safety.joint_position_limits`` within the arm's, and the position margin below half
    the narrowest range."""
    f = safety
    arm = [[float(a), float(b)] for a, b in zip(limits["lower"], limits["upper"])]
    if f.joint_position_limits and not all(
            lo <= a < b <= hi for (a, b), (lo, hi) in zip(f.joint_position_limits, arm)):
        raise ScenarioError(f"safety.joint_position_limits = {f.joint_position_limits!r}: "
                            f"must be within the arm's {arm}")
    ranges = effective_limits(safety, limits)
    half_range = float(np.min(ranges[:, 1] - ranges[:, 0])) / 2
    if not f.position_margin < half_range:
        raise ScenarioError(f"safety.position_margin = {f.position_margin!r}: must be in "
                            f"(0, {half_range:g}) rad (half the narrowest joint range)")


def effective_limits(safety: Safety, limits: dict) -> np.ndarray:
    """(6 x 2, rad): the position limits the joint guard keeps: ``safety``'s
    ``joint_position_limits``, or the arm's (``limits``, ``joint_limits``)."""
    given = safety.joint_position_limits
    return np.array(given, float) if given else np.c_[limits["lower"], limits["upper"]]


def _short(values) -> str:
    return "[" + ", ".join(f"{float(x):.4g}" for x in values) + "]"


__all__ = ["WRIST_TOLERANCE_M", "arm_model", "check_arm", "check_force_estimation",
           "check_path_start", "check_reflex", "check_safety", "check_start",
           "effective_limits", "start_configuration", "start_problems", "wrist_axes_offset"]
