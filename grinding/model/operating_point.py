"""The operating point: a scenario checked against its arm's model, and everything derived
from the two, computed once.

``operating_point(scenario)`` parses the arm's model once, checks the scenario against it
(``grinding.model.checks``), fills in what the model decides where the scenario leaves it
out (the start ``arm.q0`` from ``task.start``, ``controller.K_Dn``,
``controller.seek_force``, ``controller.wrist.omega_i``) and derives what the controller's blocks, the metrics, the
faults and the margins read: the wrist's roles and admittance gains, the force limit and the
reflex's trip force, the radars' geometry and their allowed blind spell, the selection
blender's distances, the estimators' noise figures, the disc's radius and the tool's mass,
the seed of every random stream. Nothing re-derives them: a run carries its operating point
(``grinding.simulate.Run.op``).
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from grinding.model.arm_state import ArmState, ArmStateEvaluator, WristRoles, wrist_roles
from grinding.model.checks import (arm_model, check_force_estimation, check_path_start,
                                   check_reflex, check_safety, check_start,
                                   effective_limits, start_configuration)
from grinding.model.estimation import EstimatorNoise, estimator_noise
from grinding.model.gains import (admittance_frequency, inner_pd_bandwidth, normal_damping,
                                  seek_force, stiffness_shares, wrist_admittance_gains)
from grinding.model.robot import (TOOL_BODY, disc_radius, joint_limits, make_arm_model,
                                  radar_geometry)
from grinding.scenario import Scenario

SEED_OFFSETS = {"encoders": 1, "force_torque": 2, "radars": 3, "disturbance": 4}
"""Each random stream's seed, ``Scenario.seed`` plus its offset: the joint encoders, the
F/T sensor, the radars and the grinding disturbance draw apart, and one seed repeats all."""


def seeds(seed: int) -> dict:
    """{stream: seed} of every random stream of a run seeded with ``seed``."""
    return {name: seed + offset for name, offset in SEED_OFFSETS.items()}


@dc.dataclass(frozen=True, eq=False)
class OperatingPoint:
    """A scenario checked against its arm's model, complete, and what follows from both.
    Frames: W (world), T (tcp: the disc face centre, +x_T along the disc axis)."""

    scenario: Scenario
    """The scenario checked and complete: ``arm.q0`` (then no ``task.start``),
    ``controller.K_Dn``, ``controller.seek_force`` and ``controller.wrist.omega_i`` filled
    in; written out it loads and runs as it ran."""
    model: MultibodyPlant
    """The controller's model of the arm and tool (``make_arm_model``), parsed once: every
    block that needs it shares it."""
    q0: np.ndarray
    """rad (6,), joint order: the start."""
    roles: WristRoles
    """The wrist joints' roles at the start."""
    start: ArmState
    """The model at rest at the start."""
    p_start: np.ndarray
    """m (3,), in W: the tcp at the start, where the path starts."""
    K_Dn: float
    """1/s: the normal damping (``grinding.model.gains.normal_damping``)."""
    omega_i: float
    """rad/s: the wrist admittance's natural frequency (``admittance_frequency``)."""
    stiffness_shares: np.ndarray
    """(3,): each wrist joint's share of ``controller.wrist.K_i`` (``stiffness_shares``)."""
    wrist_gains: tuple
    """(M_i (kg m^2), D_i (N m s/rad), K_i (N m/rad)), (3,) each: eq. (18) per wrist joint
    (``wrist_admittance_gains``)."""
    joint_limits: dict
    """The arm's joint limits (``grinding.model.robot.joint_limits``): lower, upper (rad),
    velocity (rad/s), effort (N m)."""
    position_limits: np.ndarray
    """rad (6 x 2): the position limits the joint guard keeps (``effective_limits``)."""
    force_limit: float
    """N: the normal force limit, ``safety.force_limit_factor`` x ``task.force``."""
    force_margin: float
    """N: ``safety.force_margin_factor`` x ``task.force``."""
    trip_force: float
    """N: where the ForceLimiter's reflex acts and the highest command it passes,
    ``force_limit`` - ``force_margin``."""
    radars_dark_s: float
    """s: how long the radars may be dark in contact before the supervisor trips:
    ``safety.supervisor.radars_dark_diameters`` disc diameters at ``task.v_max``."""
    radar_setback: float
    """m: the radars' plane behind the disc face (``radar_geometry``)."""
    radar_yz: np.ndarray
    """m (4 x 2): the radars' (y, z) in T."""
    d_final: float
    """m: eq. (12)'s D_final, the radar range where the smooth transition starts: the
    radars' set-back, on a convex wall the c^2 kappa / 2 further the radars, c off the axis,
    see it (``controller.wall_curvature_max``), and ``controller.d_final_gap``; farther,
    the tool is in free space (the F/T tare's far distance)."""
    d_initial: float
    """m: eq. (12)'s D_initial = D_final - ``controller.d_final_gap``, the radar range at
    contact."""
    nominal_stiffness: float
    """N/m: the contact stiffness the gains are designed for
    (``controller.design_contact_stiffness``), where the stiffness estimate starts."""
    noise: EstimatorNoise
    """The estimators' noise figures at the start."""
    disc_radius: float
    """m: from the tool's model."""
    tool_mass: float
    """kg: the tool body's mass, from the model."""
    seeds: dict
    """{stream: seed} (``seeds``)."""

    def variant(self, scenario: Scenario) -> OperatingPoint:
        """The operating point of ``scenario``, a variant of this one's on the same arm
        (other gains, filter, wall or disturbance, the same start), derived anew with this
        model and not checked: what the margins explore past the checks."""
        if scenario.arm != self.scenario.arm:
            raise ValueError("variant: the scenario's arm differs from the operating point's")
        return operating_point(scenario, check=False, model=self.model)


def operating_point(scenario: Scenario, *, check: bool = True,
                    model: MultibodyPlant | None = None) -> OperatingPoint:
    """The ``OperatingPoint`` of ``scenario``, checked against its arm's model (every check
    of ``grinding.model.checks`` and the wrist's feedthrough, in that order; ScenarioError,
    one line, for the first that fails). ``check=False`` derives without checking (a given
    ``model``, of the scenario's arm, is used as it is; the margins' variants)."""
    if check:
        check_reflex(scenario)
    if model is None:
        model = arm_model(scenario) if check else make_arm_model(scenario.arm)
    limits = joint_limits(model)
    if check:
        check_safety(scenario.safety, limits)
    q0 = start_configuration(scenario, model)
    roles = wrist_roles(model, q0)
    start = ArmStateEvaluator(model, roles).evaluate(q0, np.zeros(len(q0)))
    task, safety, c = scenario.task, scenario.safety, scenario.controller
    c = dc.replace(c, wrist=dc.replace(c.wrist, omega_pd=inner_pd_bandwidth(c)))
    force_limit = safety.force_limit_factor * task.force
    noise = estimator_noise(scenario, start)
    if check:
        check_start(scenario, model, q0, force_limit)
        check_path_start(task, start.p_WT)
        check_force_estimation(scenario, noise)
    K_Dn = normal_damping(c, start)
    f_0 = seek_force(c, task, start, K_Dn)
    shares = stiffness_shares(start, roles)
    omega_i = admittance_frequency(c, start, shares, check=check)
    # The solved start replaces task.start: the scenario runs again as it ran.
    complete = dc.replace(
        scenario, arm=dc.replace(scenario.arm, q0=[float(x) for x in q0]),
        task=dc.replace(task, start=[]),
        controller=dc.replace(c, K_Dn=K_Dn, seek_force=f_0,
                              wrist=dc.replace(c.wrist, omega_i=omega_i)))
    setback, radar_yz = radar_geometry(model)
    d_final = setback + np.max(np.abs(radar_yz))**2 * c.wall_curvature_max / 2 + c.d_final_gap
    force_margin = safety.force_margin_factor * task.force
    return OperatingPoint(
        scenario=complete, model=model, q0=q0, roles=roles, start=start, p_start=start.p_WT,
        K_Dn=K_Dn, omega_i=omega_i, stiffness_shares=shares,
        wrist_gains=wrist_admittance_gains(c.wrist, omega_i, shares),
        joint_limits=limits, position_limits=effective_limits(safety, limits),
        force_limit=force_limit, force_margin=force_margin,
        trip_force=force_limit - force_margin,
        radars_dark_s=(safety.supervisor.radars_dark_diameters * 2 * disc_radius()
                       / task.v_max),
        radar_setback=setback, radar_yz=radar_yz, d_final=float(d_final),
        d_initial=float(d_final - c.d_final_gap),
        nominal_stiffness=c.design_contact_stiffness, noise=noise, disc_radius=disc_radius(),
        tool_mass=model.GetBodyByName(TOOL_BODY).default_mass(), seeds=seeds(scenario.seed))


def checked(scenario: Scenario) -> Scenario:
    """``scenario`` checked against its arm's model and complete: the operating point's
    ``scenario``. Raises ScenarioError (one line) for anything the model rules out."""
    return operating_point(scenario).scenario


def as_operating_point(scenario_or_op) -> OperatingPoint:
    """An ``OperatingPoint`` as it is; a ``Scenario``'s, checked (``operating_point``)."""
    if isinstance(scenario_or_op, OperatingPoint):
        return scenario_or_op
    return operating_point(scenario_or_op)
