"""The typed scenario: everything a run is built from, with the paper's scenario as defaults.

A scenario is YAML read into these dataclasses (``load_scenario``). Every key is checked
against the schema before Drake's ``yaml_load_typed`` builds the objects, so a misspelled key
or a value of the wrong type fails with one message that names the field (``wall.distance``),
the value and what is allowed. Units are SI (m, s, kg, N, rad) unless a name says otherwise.
Frames: world W (z up, the arm's base at the origin, the wall in front of it along +x),
tool T (origin at the disc face centre, +x along the disc axis towards the wall).
"""


import dataclasses as dc
import difflib
import math
import re
import reprlib
import typing
from pathlib import Path

import numpy as np
import yaml
from pydrake.common.yaml import yaml_load_typed



class ScenarioError(ValueError):
    """A scenario that cannot be run; the message names the field and what is allowed."""


@dc.dataclass
class PlantConfig:
    """The discrete MultibodyPlant (DESIGN.md section 4)."""

    time_step: float = 1e-3
    """Plant step, s. Drake's SAP solver with the "similar" approximation (world.py)."""


@dc.dataclass
class Wall:
    """The wall the controller does not know. Its surface passes through ``surface_point``."""

    shape: str = "flat"
    """``flat`` (a box), ``cylinder`` (a vertical cylinder section, convex towards the arm)
    or ``mesh`` (any surface, from ``mesh_file``)."""
    surface_point: list[float] = dc.field(default_factory=lambda: [1.5, 0.0, 1.2])
    """A point of the surface in W, m, where the path starts; a mesh's origin."""
    yaw_deg: float = 0.0
    """Rotation of the surface normal about W's z, degrees (a tilted wall)."""
    pitch_deg: float = 0.0
    """Rotation of the surface normal about W's y, degrees."""
    radius: float = 1.0
    """Cylinder radius, m (``cylinder`` only)."""
    width: float = 3.0
    """Extent along the surface, horizontally, m."""
    height: float = 3.0
    """Extent along the surface, vertically, m."""
    thickness: float = 0.2
    """Depth of the flat wall's box, m: the compliant layer's pressure field scales with it."""
    feature: str = "none"
    """On a flat wall: ``none``, ``hole`` (a square hole), ``step`` (the surface steps back),
    ``edge`` (the wall ends) or ``stiffness_change`` (the material changes), at
    ``feature_y`` along the surface (its horizontal axis, from ``surface_point``)."""
    feature_y: float = 0.1
    """m."""
    hole_size: float = 0.1
    """m, the side of the square hole, centred at feature_y at the height of surface_point."""
    step_depth: float = 0.005
    """m, how far the surface steps back (away from the arm) past feature_y."""
    stiffness_factor: float = 10.0
    """The pressure stiffness past feature_y, times contact.pressure_stiffness."""
    mesh_file: str = ""
    """``mesh`` only: a Wavefront OBJ surface mesh, relative to the scenario file's folder.
    Its frame is the surface frame: origin at ``surface_point`` (on the surface), +x into
    the wall, z up before ``pitch_deg`` and ``yaw_deg``; its triangles wind counter-clockwise
    seen from the arm (their normals point out of the wall)."""
    mesh_units: str = "m"
    """The OBJ's length unit: ``m``, ``cm``, ``mm``, ``in`` or ``ft``."""
    mesh_scale: float = 1.0
    """A uniform scale applied to the mesh after its units."""


MESH_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254, "ft": 0.3048}
"""Metres per unit of a mesh file (``wall.mesh_units``)."""


@dc.dataclass
class Contact:
    """Compliant hydroelastic contact between the rigid disc and the wall (DESIGN.md 4, 4b).

    The wall carries the compliance of the disc's backing pad and the plaster layer lumped
    together: ``pressure_stiffness`` is the pressure per metre of penetration, so the whole
    180 mm disc face pressed flat has a stiffness of ``pressure_stiffness * pi * 0.09**2``
    (2.0e5 N/m by default: 90 N sinks it 0.44 mm).
    """

    pressure_stiffness: float = 8.0e6
    """Pa/m. Drake's hydroelastic modulus is this times the shape's depth scale. Against a
    ``mesh`` wall (rigid) the disc's backing pad carries it (grinding.plant.world)."""
    hunt_crossley_dissipation: float = 10.0
    """s/m. Hunt-Crossley dissipation d of the wall, f = k x (1 + d xdot) (Drake's "similar"
    approximation): pressed at 90 N the wall damps like a 900 N s/m dashpot, with ~10 kg of
    effective arm mass and the default stiffness a damping ratio of ~0.3, a rubber pad's;
    at the first touch (x = 0) it does not damp at all."""
    static_friction: float = 0.03
    dynamic_friction: float = 0.02
    """Coulomb coefficients of the disc's face against the tool's translation. The disc spins
    at ~6300 rpm (rim speed ~60 m/s against a feed of 0.1 m/s), so the face's friction acts
    almost wholly about the axle (the grinding torque, eqs. 22-24, applied on its own) and
    resists the feed only slightly: 0.02 x 90 N = 1.8 N, the order of the paper's 0.4 N."""
    disc_resolution_hint: float = 0.02
    """m. Mesh size of the rigid disc (DESIGN.md 4: coarser is cheaper)."""


@dc.dataclass
class ForceTorqueSensor:
    """The wrist force/torque sensor between flange and tool, in its frame S (= tool frame
    origin at the flange). Readings are [torque (N m); force (N)], Drake's order."""

    bias: list[float] = dc.field(default_factory=lambda: [0.0] * 6)
    noise_std: list[float] = dc.field(default_factory=lambda: [0.0] * 6)
    """Gaussian noise per component, N m and N, drawn each ``sample_period``."""
    resolution: list[float] = dc.field(default_factory=lambda: [0.0] * 6)
    """The reading's step per component, N m and N (rounded to the nearest multiple after
    bias and noise); 0 = not rounded."""
    sample_period: float = 1e-3
    """s."""


@dc.dataclass
class Radars:
    """Four 1D radars around the disc, beams along +x_T (frames radar_1..4 of the URDF)."""

    sample_period: float = 0.01
    """s (100 Hz, a typical 1D radar's rate)."""
    max_range: float = 1.0
    """m. Beyond it, or when a beam misses the wall, the reading is +inf (no return)."""
    noise_std: float = 0.0
    """m, Gaussian."""


@dc.dataclass
class Encoders:
    """Joint encoders: measured joint positions and velocities."""

    position_resolution: float = 0.0
    """rad per count; 0 = ideal. (A 20-bit encoder is 6e-6 rad.)"""
    velocity_noise_std: float = 0.0
    """rad/s."""


@dc.dataclass
class Sensors:
    force_torque: ForceTorqueSensor = dc.field(default_factory=ForceTorqueSensor)
    radars: Radars = dc.field(default_factory=Radars)
    encoders: Encoders = dc.field(default_factory=Encoders)


@dc.dataclass
class Pose:
    """A rigid transform: the translation ``xyz`` (m) and the roll, pitch, yaw ``rpy`` (rad,
    URDF's convention: R = Rz(yaw) Ry(pitch) Rx(roll))."""

    xyz: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.0])
    rpy: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.0])


PROJECT_ARM = "package://grinding/grinding_arm.urdf"
"""The project's arm (grinding/models/grinding_arm.urdf), the default of ``arm.urdf``."""
PROJECT_ARM_Q0 = (0.0, 0.420849, -0.1475772, 0.0, -0.2732677, 0.0)
"""rad: the project arm's start, the default of ``arm.q0``: the disc face level at
(1.43, 0, 1.2) m, 0.07 m in front of the default wall (the trajectory meets the wall at
~1.0 s, the smooth transition touches it at ~1.25 s)."""


@dc.dataclass
class Arm:
    """The robot (issue 12): any 6-R arm with a spherical wrist, from its model file, with
    the project's tool (grinding/models/grinding_tool.urdf: the F/T sensor, the grinder, the
    disc and the radars) welded to its flange. ``grinding.checks`` checks the model when a scenario
    is run: six actuated revolute joints in a chain from the base to the flange, with effort
    and velocity limits; the axes of joints 4-6 meeting in one point; the start within the
    limits and away from singularities."""

    urdf: str = PROJECT_ARM
    """The arm's URDF (or SDFormat) file: a path relative to the scenario file (a scenario
    given as text: to the working directory), or a ``package://`` URL (``grinding`` is this
    project's urdf/, others come from ROS_PACKAGE_PATH)."""
    flange: str = "link_6"
    """The body (or frame) of the arm the tool mounts on."""
    tool_mount: Pose = dc.field(default_factory=lambda: Pose(xyz=[0.1, 0.0, 0.0]))
    """The F/T sensor frame S (the tool's body frame, +x along the disc axle) in the
    flange's frame; the default is the project arm's flange face, 0.1 m along link_6's x."""
    base: Pose = dc.field(default_factory=Pose)
    """The arm's root body (its base link) in W."""
    q0: list[float] = dc.field(default_factory=lambda: list(PROJECT_ARM_Q0))
    """Initial joint positions, rad, joint order (the joints from the base to the flange).
    Empty: solved by inverse kinematics from ``task.start`` and ``task.wall_normal``
    (``grinding.checks.start_configuration``). The default is the project arm's start
    (``PROJECT_ARM_Q0``); a scenario file that names another ``urdf`` and no ``q0`` has
    none (empty)."""


@dc.dataclass
class Area:
    """A rectangle on the wall as the planner believes it to be (on its nominal plane):
    a corner and two perpendicular edges, m in W. The passes run along ``along`` and step
    over along ``across``; their plane's normal points away from the arm's start."""

    origin: list[float] = dc.field(default_factory=lambda: [1.5, -0.15, 1.32])
    along: list[float] = dc.field(default_factory=lambda: [0.0, 0.3, 0.0])
    across: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, -0.18])


@dc.dataclass
class Task:
    """The grinding task as planned: the tcp's path and the force to hold (Section III).

    The path starts at the tcp's initial position (from ``arm.q0``, or ``start``), goes to
    each waypoint in turn (jerk-limited, stopping at each) and waits ``dwell_s`` there. The
    first waypoint is the approach: 2 cm behind where the planner believes the wall is, so the tool meets
    the wall however far it really is; the force loop then holds the tool on it.
    """

    start: list[float] = dc.field(default_factory=list)
    """m, in W: where the tcp starts when ``arm.q0`` is empty (required then; empty
    otherwise: the path starts at the tcp at ``arm.q0``)."""
    wall_normal: list[float] = dc.field(default_factory=lambda: [1.0, 0.0, 0.0])
    """The planner's guess of the wall normal in W (into the wall; normalized): the disc axis
    at the start when the start is solved from ``start``."""
    waypoints: list[list[float]] = dc.field(default_factory=lambda: [
        [1.52, 0.0, 1.2], [1.52, 0.15, 1.2], [1.52, 0.15, 1.05], [1.52, -0.15, 1.05]])
    """m, in W."""
    dwell_s: list[float] = dc.field(default_factory=lambda: [1.0, 0.0, 0.0, 0.0])
    """s, at each waypoint: the first lets the force ramp up before the tool slides."""
    v_max: float = 0.1
    """m/s: the approach and the feed along the wall."""
    a_max: float = 0.5
    """m/s^2."""
    j_max: float = 2.5
    """m/s^3."""
    force: float = 90.0
    """N, F_final of eq. (14)."""
    force_ramp_s: float = 0.5
    """s, w of eq. (14)."""
    settle_s: float = 0.5
    """s simulated after the path ends."""
    area: typing.Optional[Area] = None
    """An area to grind (``grinding.raster``): its raster of passes replaces ``waypoints``,
    ``dwell_s[0]`` is the dwell at the approach, and the run writes the removal map."""
    pass_spacing: float = 0.09
    """m: at most this between the passes' centre lines (evenly spread from one edge of
    the area to the other)."""
    overlap: float = 0.0
    """m: each pass runs this far past both ends of the area, so that the turns (where
    the disc stops and grinds deeper) fall outside it."""
    approach_depth: float = 0.02
    """m: the raster's targets lie this far behind the planned plane (into the wall), so
    the tool meets the wall however far it really is; in contact the force loop holds it."""
    target_depth: float = 1e-3
    """m: the layer to remove; coverage counts the cells ground at least this deep. The
    default is eq. (24)'s depth of cut, the mean depth one pass removes across its swath."""


@dc.dataclass
class Wrist:
    """Wrist admittance (eqs. 15-20) and the radar orientation command (Section II-E)."""

    omega_i: typing.Optional[float] = None
    """rad/s, eq. (18): the admittance's natural frequency. None (the default): from the
    arm's model when the scenario is run (``grinding.checks.derived_gains``), so that the
    admittance's inertia M_i = K_i / omega_i^2 stands to the wrist's own inertia at the
    start as ``feedthrough_gain`` says (7.0 rad/s on the project arm)."""
    zeta_i: float = 1.0
    """eq. (18): critically damped, no overshoot after an impact."""
    K_i: float = 20.0
    """N m/rad: admittance stiffness; M_i = K_i / omega_i^2, D_i = 2 zeta_i sqrt(M_i K_i)."""
    feedthrough_gain: float = 0.78
    """How much of a stiff wall's torque the wrist admittance may feed straight back within
    a period (``grinding.systems.wrist_admittance.feedthrough_gain``, largest over joints
    4-6 at the start), in (0, 1): at 1 or more the wrist oscillates at half the control
    rate on a stiff wall. Sets M_i when ``omega_i`` is None; with ``omega_i`` given, the
    gain it gives must stay below 1."""
    K_reac: float = 1.0
    """eq. (15)."""
    omega_pd: float = 100.0
    """rad/s: the wrist's inner PD (eq. 19), K_p = omega^2, K_d = 2 omega (critical)."""
    orientation_gain: float = 5.0
    """1/s: how fast the radar estimate turns the tool to the wall."""
    orientation_max_rate: float = 0.2
    """rad/s per joint."""


@dc.dataclass
class Estimation:
    """The estimators between the sensors and the control law (issue 17): the joint state
    (JointStateObserver), the wall's surface (WallEstimator) and the normal contact force
    (NormalForceEstimator). Each is configured from the sensors' data sheet figures in
    ``sensors`` (as an integrator enters them) and these model errors."""

    joint_acceleration_std: float = 0.3
    """rad/s^2: the error of the arm model's joint accelerations (the F/T reading a period
    old, the contact force changing within a period): the observer's process noise."""
    wall_memory_s: float = 0.5
    """s: the wall estimate's forgetting time: the radars' noise averages over it."""
    outlier_sigmas: float = 4.0
    """A radar return further than this many standard deviations from the estimated wall is
    left out (a spike, a hole)."""


@dc.dataclass
class Controller:
    """The hybrid controller of Fig. 2. Gains are derived in the README's design notes."""

    transition: str = "smooth"
    """``smooth`` (eqs. 10-13) or ``direct`` (S jumps at contact: Figs. 11a, 12a)."""
    control_period: float = 1e-3
    """s (1 kHz, a typical torque-controlled arm's servo rate)."""
    position_bandwidth: float = 30.0
    """rad/s: eq. (8) with K_Pr = omega^2, K_Dr = 2 omega (critically damped)."""
    K_PF: float = 0.8
    """eq. (7) proportional force gain, in [0, 1): on a wall stiff enough that the force
    follows the command within the loop's delay, K_PF is the loop gain."""
    K_IF: float = 20.0
    """1/s: integral force gain, our addition (0 is the paper's law)."""
    K_Dn: typing.Optional[float] = None
    """1/s: damping on the force-controlled axis, our addition (DESIGN.md 4b). None (the
    default): from the arm's model when the scenario is run (``grinding.checks``):
    K_Dn = 2 zeta_f omega_f - d / Lambda_nn, omega_f = sqrt((1 + K_PF) k / Lambda_nn), with
    Lambda_nn the operational inertia along the disc axis at the start, zeta_f
    ``force_damping_ratio`` and k, d ``design_contact_stiffness``, ``_damping`` (149.5 /s
    on the project arm)."""
    force_damping_ratio: float = 0.78
    """zeta_f: the damping ratio of the force axis pressed on the design wall."""
    design_contact_stiffness: float = 2.0e5
    """N/m: the wall the force axis is designed for (the whole disc face pressed on the
    nominal wall, ``contact``'s default), not the wall of the run, which the controller
    does not know."""
    design_contact_damping: float = 900.0
    """N s/m: the design wall's damping at the task's force (Hunt-Crossley 10 s/m x 90 N)."""
    wrench_filter_hz: float = 50.0
    """Hz: first-order low-pass on the F/T wrench before every block that reads it
    (WrenchFilter); at 50 Hz a 5 N sensor noise leaves 2 N."""
    d_final_gap: float = 0.04
    """m: gap between disc and wall where S_f = s_f_final (eq. 12's D_final, minus the
    radars' set-back, which gives D_initial)."""
    s_f_final: float = 0.01
    wall_curvature_max: float = 0.0
    """1/m: the most convex wall the task expects (1/radius; 0 = flat). The radars sit
    85 mm off the disc axis, so on a convex wall they see it c^2 kappa / 2 further than the
    disc centre; D_initial grows by that much so S_f reaches 1 before the disc touches."""
    seek_force: float = 1.5
    """N: F_0 of eq. (14), the push that closes the last gap once S_f = 1; the ramp
    starts when the F/T sensor shows contact (ForceLoop)."""
    contact_force_threshold: float = 1.0
    """N: measured normal force that establishes contact (t_impact of eq. 14)."""
    ft_tare_s: float = 0.1
    """s: the F/T tare (``grinding.systems.ft_tare``) averages this long from the first
    step, while the radars see the wall farther than d_final (free space): 100 samples at 1 kHz
    leave sigma / 10 of the sensor's noise in the offset (6 mN for the ATI Mini45), and the
    approach from 70 mm reaches 40 mm after ~0.45 s."""
    wrist: Wrist = dc.field(default_factory=Wrist)
    estimation: Estimation = dc.field(default_factory=Estimation)


@dc.dataclass
class Disturbance:
    """The grinding torque of eqs. (22)-(24) on the disc, with noise and random impacts."""

    enabled: bool = True
    U: float = 1e8
    """J/m^3, specific grinding energy of plaster."""
    omega_0: float = 660.0
    """rad/s, free speed of the disc (6300 rpm)."""
    depth_of_cut: float = 1e-3
    """m."""
    noise: float = 0.1
    """N m, bounded noise amplitude n."""
    impact: float = 2.0
    """N m, impact amplitude delta."""
    impact_rate: float = 2.0
    """1/s, Poisson rate of impacts."""


@dc.dataclass
class Removal:
    """The ground-truth removal map (``grinding.plant.removal_map``), made when the task
    has an area."""

    cell_size: float = 0.005
    """m, the side of the map's square cells on the area's plane."""
    sample_period: float = 0.01
    """s: the map integrates Preston's law over each period exactly in time, sampling the
    contact once per period (at 0.1 m/s the disc moves 1 mm, a fifth of a cell)."""


@dc.dataclass
class Faults:
    """Faults injected during a run, for robustness trials (issue 6); the defaults inject
    nothing. The sensor faults act only inside the window ``[start_s, start_s + duration_s)``
    (a sample taken at time t is faulty when t is in it); ``impact_factor`` acts over the
    whole run. Random draws (spikes, noise, dropouts) come from the sensors' seeded streams
    (``Scenario.seed``), so a scenario and seed repeat exactly."""

    start_s: float = 2.5
    """s: the window's start. The default is after the first contact (~1.3 s) and the
    force ramp (0.5 s), while the tool slides along the wall (~2.4-4.2 s)."""
    duration_s: float = 1.0
    """s: the window's length."""
    radars_dead: list[int] = dc.field(default_factory=list)
    """Radar numbers (1-4) that give no return (+inf) in the window."""
    radar_spike_m: float = 0.0
    """m: in the window each radar reading jumps by this much (negative: reads short) with
    probability ``radar_spike_probability`` per sample, independently per radar."""
    radar_spike_probability: float = 0.0
    """Per radar sample, in [0, 1]."""
    radar_noise_std: float = 0.0
    """m: extra Gaussian noise on every radar reading in the window."""
    ft_bias: list[float] = dc.field(default_factory=lambda: [0.0] * 6)
    """[torque (N m); force (N)] added to the F/T reading in the window, sensor frame S."""
    ft_noise_std: list[float] = dc.field(default_factory=lambda: [0.0] * 6)
    """[N m; N]: extra Gaussian noise per component of the F/T reading in the window."""
    ft_dropout_probability: float = 0.0
    """Per F/T sample, in [0, 1]: the sample is dropped, all six components read NaN."""
    ft_saturation_N: float = 0.0
    """N: in the window the F/T force components clip to +-this and the torques to
    +-this x 0.1 m (N m); 0 = no saturation."""
    ft_frozen: bool = False
    """In the window the F/T sensor repeats, bit for bit, the reading of its first sample in
    the window (a driver or bus that keeps sending its last packet)."""
    encoders_frozen: bool = False
    """In the window the encoders repeat, bit for bit, the joint state of their first sample
    in the window."""
    impact_factor: float = 1.0
    """The grinding impacts' amplitude (``disturbance.impact``) times this, whole run."""

    def in_window(self, t: float) -> bool:
        """Whether a sample taken at time ``t`` (s) is inside the fault window."""
        return self.start_s <= t < self.start_s + self.duration_s


@dc.dataclass
class Supervisor:
    """The supervisor (``grinding.systems.supervisor``, issue 15): the sustained sensor
    faults it trips on, from what the controller reads, and the safe state it then holds
    (latched: it never returns to grinding by itself). Each default's source is given."""

    ft_timeout_s: float = 0.02
    """s: an F/T spell of non-finite readings longer than this trips (a dropped sample or a
    few are ridden through, as the force loop does). 20 samples of the 1 kHz sensor: blind,
    with F_final pushing into nothing (a hole, a lost wall), the tool moves
    F T^2 / (2 Lambda) = 90 N x (0.02 s)^2 / (2 x 26 kg) = 0.7 mm, within the 1 mm a held
    tool may coast (``bridge.hold_time_constant_s``)."""
    ft_frozen_samples: int = 40
    """This many F/T readings in a row, each bit for bit the one before, while the encoders
    show the arm moving, trip; 0 turns the check off. A healthy sensor's noise makes a
    repeat improbable: the loader requires the count at which a healthy sensor of the
    scenario's ``sensors.force_torque`` (noise and resolution, the true value at the centre
    of a step) repeats with probability below 1e-9 per sample (one false trip in ~280 h at
    1 kHz): 38 for the realistic ATI Mini45 (``realistic_sensors.yaml``: each component
    repeats with probability 0.912, all six with 0.576), 2 for the noiseless one (a moving
    arm's reading, continuous, never repeats); times the control periods a sample lasts."""
    encoder_frozen_samples: int = 10
    """This many encoder readings in a row, each bit for bit the one before (or non-finite),
    while the reading's own velocity or the plan says the joints move, trip. A healthy
    encoder never repeats its whole [q; v] then (velocity noise, or a continuous v), so any
    count above 1 shows a freeze; 10 samples (10 ms) bound the stale-state spell: at the
    task's 0.1 m/s feed the arm moves 1 mm unobserved, which the dead reckoning then
    replays from the last valid reading."""
    radars_dark_diameters: float = 1.0
    """How far the tool may travel in contact with all four radars dark, in disc diameters
    (read from the model: 0.18 m): past one diameter the disc covers no wall any radar has
    seen (the hole, edge or obstacle ahead the radars are there to see). At the path's top
    speed ``task.v_max`` (0.1 m/s) that is 1.8 s of darkness in contact; the fault matrix's
    1 s blind spells while sliding are ridden through on the F/T alone."""
    release_rate: float = 180.0
    """N/s: F_cmd ramps to 0 at this rate on a trip: the paper's force ramp, F_final / w of
    eq. (14) (90 N / 0.5 s), which the contact follows without overshoot."""
    backoff: float = 0.05
    """m: the tool backs off the wall this far along the estimated normal (the disc axis at
    the trip) and holds there: beyond ``controller.d_final_gap`` (40 mm), where the smooth
    transition gives the normal axis back to position control, and short of the 70 mm the
    approach started at (``arm.q0``). The back-off is a quintic (rest to rest, jerk-limited)
    within the task's ``v_max``, ``a_max`` and ``j_max``."""


@dc.dataclass
class Safety:
    """The safety layer (issue 6): the ForceLimiter on the force axis and the
    JointLimitGuard before the actuators. It computes only from the F/T sensor and the
    encoders; metrics.json says when each of its actions acted."""

    force_limit_factor: float = 1.5
    """The normal force limit, times task.force (F_final)."""
    force_margin_factor: float = 0.1
    """The margin, times task.force (9 N by default): the reflex acts above the limit minus
    the margin, and F_cmd never exceeds it."""
    reflex_gain: float = 0.5
    """K_r: the reflex's proportional gain on the measured excess force."""
    reflex_integral_gain: float = 50.0
    """1/s: the reflex's integral gain. K_r + this x control_period / 2 is the reflex's
    loop gain against a stiff wall at high frequency and must stay below 1 (ForceLimiter)."""
    position_margin: float = 0.1
    """rad: inside this distance from a joint's position limit the guard pushes back."""
    velocity_fraction: float = 0.8
    """Above this fraction of a joint's velocity limit the guard damps its motion."""
    joint_position_limits: list[list[float]] = dc.field(default_factory=list)
    """[lower, upper] per joint (6 pairs, rad), a software range within the arm's (as a
    work cell restricts a robot); empty = the arm's own limits (from its model)."""
    supervisor: Supervisor = dc.field(default_factory=Supervisor)


@dc.dataclass
class Bridge:
    """The controller and the robot talking LCM (issue 13: ``grinding robot``,
    ``grinding control``, ``build_diagram(..., lcm=URL)``). Each watchdog counts on its own
    side's clock (simulated time, real time when the side keeps it) and latches: once
    tripped it holds until the process is restarted."""

    command_timeout_s: float = 0.01
    """s: the robot's watchdog. When the newest valid command answers a status sampled this
    long ago or more, the driver's safe stop takes over: gravity compensation and joint
    damping (``hold_time_constant_s``), no position stiffness, so a tool pressed on the wall
    goes limp instead of holding its push."""
    status_timeout_s: float = 0.005
    """s: the controller's watchdog. A sensor channel whose newest sample is older than
    this beyond the age its rate gives it (the arm status older than 5 ms, the 100 Hz
    ranges older than 15 ms), a gap in a channel's sequence numbers or a non-finite value
    (a range may be +inf, no return) and the controller's torques give way to the damped
    hold: no force command."""
    hold_time_constant_s: float = 0.01
    """s: the damped hold of both watchdogs, tau = g(q) - H(q) v / T: every joint's speed
    decays with time constant T whatever the pose; from the task's 0.1 m/s feed the tool
    coasts 0.1 m/s x T = 1 mm."""
    rejected_in_a_row: int = 10
    """messages: a run of this many messages in a row on one channel that are not its
    messages (not decodable, bytes after one, a command's torques not finite) trips that
    side's watchdog, even when valid messages still come in between shorter runs (extra
    messages, not replacements, keep a channel fresh). 10 is the command timeout (0.01 s)
    in robot cycles (1 ms): as many commands as the robot's watchdog waits for."""


@dc.dataclass
class Scenario:
    """One run. ``load_scenario`` reads it from YAML; the defaults are the paper's scenario."""

    plant: PlantConfig = dc.field(default_factory=PlantConfig)
    wall: Wall = dc.field(default_factory=Wall)
    contact: Contact = dc.field(default_factory=Contact)
    sensors: Sensors = dc.field(default_factory=Sensors)
    arm: Arm = dc.field(default_factory=Arm)
    task: Task = dc.field(default_factory=Task)
    controller: Controller = dc.field(default_factory=Controller)
    disturbance: Disturbance = dc.field(default_factory=Disturbance)
    faults: Faults = dc.field(default_factory=Faults)
    safety: Safety = dc.field(default_factory=Safety)
    bridge: Bridge = dc.field(default_factory=Bridge)
    removal: Removal = dc.field(default_factory=Removal)
    seed: int = 0
    """Seeds every random draw of a run (sensor noise, disturbance): same seed, same run."""


def load_scenario(path=None, *, text=None, schema: type = Scenario):
    """Reads a scenario from a YAML file (or ``text``); no file and no text give the defaults.

    Raises ScenarioError, one line, for anything that is not a valid scenario: a file that
    is missing, a directory, unreadable, not UTF-8 or empty; YAML that does not parse (with
    its line and column), a tag, a key given twice; an unknown key, a wrong type or a
    non-finite number (naming the field); a value out of its range (``check_ranges``).
    """
    if path is not None:
        source = f"scenario file {str(path)!r}"
        text = _read_text(Path(path), source)
    elif text is None:
        scenario = schema()
        check_ranges(scenario)
        return scenario
    else:
        source = "scenario text"
    data = _parse_yaml(text, source)
    _check(data, schema, "")
    scenario = yaml_load_typed(schema=schema, data=text)
    if schema is Scenario:
        folder = Path(path).resolve().parent if path is not None else Path.cwd()
        scenario = _with_arm_file(scenario, data, folder)
        if scenario.wall.mesh_file:
            mesh = (folder / scenario.wall.mesh_file).resolve()
            scenario = dc.replace(scenario, wall=dc.replace(scenario.wall, mesh_file=str(mesh)))
    check_ranges(scenario)
    return scenario


def _read_text(path: Path, source: str) -> str:
    """The file's text; ScenarioError saying why a file cannot be a scenario."""
    try:
        exists, is_dir, is_file = path.exists(), path.is_dir(), path.is_file()
    except (OSError, ValueError) as error:  # a name too long, a NUL byte
        reason = getattr(error, "strerror", None) or str(error)
        raise ScenarioError(f"{source} cannot be read ({reason})") from None
    if not exists:
        raise ScenarioError(f"{source} does not exist")
    if is_dir:
        raise ScenarioError(f"{source} is a directory, not a YAML file")
    if not is_file:
        raise ScenarioError(f"{source} is not a regular file")
    try:
        data = path.read_bytes()
    except OSError as error:
        raise ScenarioError(f"{source} cannot be read ({error.strerror})") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        line = data.count(b"\n", 0, error.start) + 1
        column = error.start - (data.rfind(b"\n", 0, error.start) + 1) + 1
        raise ScenarioError(f"{source} is not UTF-8 text (byte 0x{data[error.start]:02x} at "
                            f"line {line}, column {column})") from None


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, stricter: no key twice in a mapping, and YAML 1.2's floats
    (``2e6``, which YAML 1.1 reads as a string)."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                if not isinstance(key_node, yaml.ScalarNode):
                    raise yaml.constructor.ConstructorError(
                        None, None, "a key must be a field name, not a list or a mapping",
                        key_node.start_mark)
                if key_node.value in seen:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"key {key_node.value!r} given twice", key_node.start_mark)
                seen.add(key_node.value)
        return super().construct_mapping(node, deep)


# YAML 1.2's floats that YAML 1.1 misses (2e6, +.5); tried after 1.1's int and float.
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:\.[0-9]+|[0-9][0-9_]*(?:\.[0-9_]*)?)(?:[eE][-+]?[0-9]+)?$"),
    list("-+.0123456789"))


def _parse_yaml(text: str, source: str, kind: str = "scenario"):
    """The YAML document of ``text`` as plain data; ScenarioError with the line and column
    of what does not parse, or saying the document is empty. ``kind``: what the document
    is, in messages."""
    try:
        data = yaml.load(text, Loader=_Loader)
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        what = " ".join(str(error.problem or error.context).split())
        tag = re.match(r"could not determine a constructor for the tag '(.*)'$", what)
        if tag:
            what = f"a tag ({tag[1]}) has no meaning in a {kind}"
        raise ScenarioError(f"{source} is not valid YAML{where}: {what}") from None
    except yaml.reader.ReaderError as error:  # a character YAML does not allow
        line = text.count("\n", 0, error.position) + 1
        column = error.position - (text.rfind("\n", 0, error.position) + 1) + 1
        raise ScenarioError(f"{source} is not valid YAML at line {line}, column {column}: "
                            f"character #x{error.character:04x} is not allowed") from None
    except RecursionError:
        raise ScenarioError(f"{source} is nested too deeply to be a {kind}") from None
    if data is None:
        raise ScenarioError(f"{source} is empty (no YAML document; {{}} gives the defaults)")
    return data


def _show(value, limit=80) -> str:
    """``repr(value)``, cut short (YAML aliases can make a value huge)."""
    text = _REPR.repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 60
_REPR.maxlist = _REPR.maxdict = 6
_REPR.maxlevel = 2


def _with_arm_file(scenario: Scenario, data: dict, base: Path) -> Scenario:
    """``scenario`` with ``arm.urdf`` a path relative to ``base`` made absolute (the
    scenario can then be written anywhere and still name its arm), and without the project
    arm's ``q0`` if the file names another arm and no ``q0``."""
    arm = scenario.arm
    given = data.get("arm") if isinstance(data.get("arm"), dict) else {}
    urdf = arm.urdf if "://" in arm.urdf else str((base / arm.urdf).resolve())
    q0 = arm.q0 if "q0" in given or urdf == PROJECT_ARM else []
    return dc.replace(scenario, arm=dc.replace(arm, urdf=urdf, q0=q0))


def _check(data, schema, where: str) -> None:
    """Walks ``data`` against the dataclass ``schema``, naming the first bad field."""
    name = where or "the scenario"
    if not isinstance(data, dict):
        raise ScenarioError(f"{name}: expected a mapping of fields, got {_show(data)}")
    hints = typing.get_type_hints(schema)
    fields = {f.name for f in dc.fields(schema)}
    for key, value in data.items():
        if not isinstance(key, str):
            raise ScenarioError(f"{name}: key {_show(key)} is not a field name (fields of "
                                f"{name}: {', '.join(sorted(fields))})")
        path = (f"{where}.{key}" if where else key) if key.isidentifier() \
            else f"{where}[{key!r}]" if where else f"[{key!r}]"
        if key not in fields:
            close = difflib.get_close_matches(key, sorted(fields), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ScenarioError(
                f"{path}: unknown field{hint} (fields of {name}: {', '.join(sorted(fields))})")
        _check_value(value, hints[key], path)


def _check_value(value, hint, path: str) -> None:
    if dc.is_dataclass(hint):
        _check(value, hint, path)
        return
    origin = typing.get_origin(hint)
    if origin is typing.Union:  # Optional[X]: None or an X
        if value is not None:
            (item,) = [a for a in typing.get_args(hint) if a is not type(None)]
            _check_value(value, item, path)
        return
    if origin is list:
        (item,) = typing.get_args(hint)
        if not isinstance(value, list):
            raise ScenarioError(f"{path}: expected {_type_name(hint)}, got {_show(value)}")
        for i, v in enumerate(value):
            _check_value(v, item, f"{path}[{i}]")
        return
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    ok = {
        float: number,
        int: number and isinstance(value, int),
        str: isinstance(value, str),
        bool: isinstance(value, bool),
    }[hint]
    if not ok:
        raise ScenarioError(f"{path}: expected {_type_name(hint)}, got {_show(value)}")
    if hint is float:
        try:
            finite = math.isfinite(float(value))
        except OverflowError:
            finite = False
        if not finite:
            raise ScenarioError(f"{path} = {_show(value)}: must be a finite number")


def _type_name(hint, plural=False) -> str:
    if typing.get_origin(hint) is list:
        inner = _type_name(typing.get_args(hint)[0], plural=True)
        return f"lists of {inner}" if plural else f"a list of {inner}"
    singular, many = {float: ("a number", "numbers"), int: ("a whole number", "whole numbers"),
                      str: ("a string", "strings"), bool: ("true or false", "true/false")}[hint]
    return many if plural else singular


def writable_dir(path) -> Path:
    """The out folder ``path``, made if needed; ScenarioError naming it if it cannot be
    written (the CLI exits 2)."""
    out = Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write_test"
        probe.write_text("")
        probe.unlink()
    except OSError as error:
        raise ScenarioError(f"--out {str(path)!r}: cannot write there ({error.strerror})") \
            from None
    return out


def _require(ok: bool, field: str, value, allowed: str) -> None:
    if not ok:
        raise ScenarioError(f"{field} = {_show(value, 120)}: must be {allowed}")


def check_ranges(s: Scenario) -> None:
    """Physical range checks, each naming the field, the value and what is allowed."""
    finite = math.isfinite
    _require(1e-5 <= s.plant.time_step <= 0.01, "plant.time_step", s.plant.time_step,
             "in [1e-5, 0.01] s (below 10 us a second of contact is 10^5 SAP steps)")
    _require(s.wall.shape in ("flat", "cylinder", "mesh"), "wall.shape", s.wall.shape,
             "'flat', 'cylinder' or 'mesh'")
    _check_mesh(s.wall)
    _require(len(s.wall.surface_point) == 3 and all(map(finite, s.wall.surface_point)),
             "wall.surface_point", s.wall.surface_point, "3 finite coordinates, m")
    for f in ("yaw_deg", "pitch_deg"):
        v = getattr(s.wall, f)
        _require(finite(v) and abs(v) <= 45, f"wall.{f}", v, "within [-45, 45] degrees")
    _require(s.wall.feature in ("none", "hole", "step", "edge", "stiffness_change"),
             "wall.feature", s.wall.feature,
             "'none', 'hole', 'step', 'edge' or 'stiffness_change'")
    _require(s.wall.feature == "none" or s.wall.shape == "flat", "wall.feature",
             s.wall.feature, "'none' unless wall.shape is 'flat'")
    _require(abs(s.wall.feature_y) + s.wall.hole_size / 2 < s.wall.width / 2,
             "wall.feature_y", s.wall.feature_y, "inside the wall's width (with the hole)")
    _require(finite(s.wall.step_depth) and abs(s.wall.step_depth) <= 0.05,
             "wall.step_depth", s.wall.step_depth, "within [-0.05, 0.05] m")
    _require(finite(s.wall.stiffness_factor) and 0.01 <= s.wall.stiffness_factor <= 100,
             "wall.stiffness_factor", s.wall.stiffness_factor, "in [0.01, 100]")
    _require(math.hypot(*s.wall.surface_point) <= 10.0, "wall.surface_point",
             s.wall.surface_point, "within 10 m of the arm's base (the work cell)")
    for f, low, high in (("radius", 0.1, 100.0), ("width", 0.05, 20.0),
                         ("height", 0.05, 20.0), ("thickness", 0.01, 2.0),
                         ("hole_size", 1e-3, 1.0)):
        v = getattr(s.wall, f)
        _require(low <= v <= high, f"wall.{f}", v, f"in [{low:g}, {high:g}] m "
                 "(the wall's compliant mesh is made at about 5 cm)")
    _require(s.wall.hole_size < s.wall.height, "wall.hole_size", s.wall.hole_size,
             f"below wall.height = {s.wall.height:g} m")
    c = s.contact
    _require(1e4 <= c.pressure_stiffness <= 1e10, "contact.pressure_stiffness",
             c.pressure_stiffness, "in [1e4, 1e10] Pa/m (a soft pad to steel)")
    _require(0 < c.hunt_crossley_dissipation <= 100, "contact.hunt_crossley_dissipation",
             c.hunt_crossley_dissipation, "in (0, 100] s/m")
    _require(0 <= c.static_friction <= 2, "contact.static_friction", c.static_friction,
             "in [0, 2]")
    _require(0 <= c.dynamic_friction <= c.static_friction, "contact.dynamic_friction",
             c.dynamic_friction, f"in [0, static_friction = {c.static_friction}]")
    _require(1e-3 <= c.disc_resolution_hint <= 0.2, "contact.disc_resolution_hint",
             c.disc_resolution_hint, "in [1e-3, 0.2] m (finer: a mesh of 10^5 elements)")
    ft = s.sensors.force_torque
    for f in ("bias", "noise_std", "resolution"):
        v = getattr(ft, f)
        _require(len(v) == 6 and all(map(finite, v)), f"sensors.force_torque.{f}", v,
                 "6 finite numbers [torque N m; force N]")
    for f in ("noise_std", "resolution"):
        _require(all(x >= 0 for x in getattr(ft, f)), f"sensors.force_torque.{f}",
                 getattr(ft, f), "non-negative")
    _require(1e-4 <= ft.sample_period <= 1, "sensors.force_torque.sample_period",
             ft.sample_period, "in [1e-4, 1] s (10 kHz to 1 Hz)")
    r = s.sensors.radars
    _require(1e-4 <= r.sample_period <= 1, "sensors.radars.sample_period", r.sample_period,
             "in [1e-4, 1] s (10 kHz to 1 Hz)")
    _require(0 < r.max_range <= 10, "sensors.radars.max_range", r.max_range, "in (0, 10] m")
    _require(r.noise_std >= 0, "sensors.radars.noise_std", r.noise_std, "non-negative, m")
    e = s.sensors.encoders
    _require(e.position_resolution >= 0, "sensors.encoders.position_resolution",
             e.position_resolution, "non-negative, rad")
    _require(e.velocity_noise_std >= 0, "sensors.encoders.velocity_noise_std",
             e.velocity_noise_std, "non-negative, rad/s")
    t = s.task
    _require(len(t.waypoints) >= 1 and all(len(w) == 3 and all(map(finite, w))
                                           for w in t.waypoints),
             "task.waypoints", t.waypoints, "a list of [x, y, z] points, m")
    _require(all(math.hypot(*w) <= 10.0 for w in t.waypoints), "task.waypoints",
             t.waypoints, "within 10 m of the arm's base (the work cell)")
    apart = [math.dist(a, b) for a, b in zip(t.waypoints, t.waypoints[1:])]
    _require(all(d >= 1e-3 for d in apart), "task.waypoints", t.waypoints,
             "at least 1 mm from the one before (dwell_s waits at a point)")
    _require(len(t.dwell_s) == len(t.waypoints) and all(d >= 0 for d in t.dwell_s),
             "task.dwell_s", t.dwell_s, f"{len(t.waypoints)} non-negative times, s")
    # The trajectory generator (ruckig) fails below or above these; the paper's task
    # moves at 0.1 m/s, 0.5 m/s^2 and 2.5 m/s^3.
    for f, low, high, unit in (("v_max", 1e-3, 2.0, "m/s"), ("a_max", 1e-2, 20.0, "m/s^2"),
                               ("j_max", 0.1, 1000.0, "m/s^3")):
        _require(low <= getattr(t, f) <= high, f"task.{f}", getattr(t, f),
                 f"in [{low:g}, {high:g}] {unit}")
    _require(t.force_ramp_s > 0, "task.force_ramp_s", t.force_ramp_s, "positive, s")
    _require(finite(t.force) and 0 < t.force <= 300, "task.force", t.force,
             "in (0, 300] N (what the arm can push at its working pose)")
    _require(t.settle_s >= 0, "task.settle_s", t.settle_s, "non-negative, s")
    _check_area(t)
    r = s.removal
    _require(finite(r.cell_size) and 0.001 <= r.cell_size <= 0.05, "removal.cell_size",
             r.cell_size, "in [0.001, 0.05] m")
    _require(finite(r.sample_period) and s.plant.time_step <= r.sample_period <= 0.1,
             "removal.sample_period", r.sample_period,
             f"in [plant.time_step = {s.plant.time_step:g}, 0.1] s")
    c = s.controller
    _require(c.transition in ("smooth", "direct"), "controller.transition", c.transition,
             "'smooth' or 'direct'")
    _require(1e-4 <= c.control_period <= 0.01, "controller.control_period",
             c.control_period, "in [1e-4, 0.01] s (a servo rate of 10 kHz to 100 Hz)")
    # A discrete loop at rate 1/h: bandwidths up to 0.5 / h (the zero-order hold then
    # costs h omega / 2 = 14 degrees of phase); the paper-like 30 rad/s is 0.03 / h.
    fastest = 0.5 / c.control_period
    _require(0.1 <= c.position_bandwidth <= fastest, "controller.position_bandwidth",
             c.position_bandwidth, f"in [0.1, {fastest:g}] rad/s (0.5 / control_period)")
    _require(1e-3 <= c.d_final_gap <= 1.0, "controller.d_final_gap", c.d_final_gap,
             "in [0.001, 1] m")
    _require(c.contact_force_threshold > 0, "controller.contact_force_threshold",
             c.contact_force_threshold, "positive, N")
    _require(finite(c.ft_tare_s) and c.control_period <= c.ft_tare_s <= 10,
             "controller.ft_tare_s", c.ft_tare_s,
             f"in [controller.control_period = {c.control_period:g}, 10] s")
    _require(finite(c.K_PF) and 0 <= c.K_PF < 1, "controller.K_PF", c.K_PF,
             "in [0, 1): on a stiff wall the measured force follows the command within the "
             "loop's delay and K_PF is the loop gain")
    _require(finite(c.wrench_filter_hz) and 0 < c.wrench_filter_hz < 0.5 / c.control_period,
             "controller.wrench_filter_hz", c.wrench_filter_hz,
             f"in (0, {0.5 / c.control_period:g}) Hz, below the control rate's Nyquist rate")
    _require(0 <= c.K_IF <= fastest, "controller.K_IF", c.K_IF,
             f"in [0, {fastest:g}] 1/s (0.5 / control_period)")
    _require(c.K_Dn is None or 0 <= c.K_Dn < 1 / c.control_period, "controller.K_Dn", c.K_Dn,
             f"in [0, {1 / c.control_period:g}) 1/s (K_Dn h < 1: the damped axis decays "
             "from one period to the next without changing sign), or left out: from the "
             "arm's model")
    for f in ("force_damping_ratio", "design_contact_stiffness", "design_contact_damping"):
        _require(finite(getattr(c, f)) and getattr(c, f) > 0, f"controller.{f}",
                 getattr(c, f), "positive")
    _require(0 < c.s_f_final < 1, "controller.s_f_final", c.s_f_final, "in (0, 1)")
    _require(finite(c.wall_curvature_max) and 0 <= c.wall_curvature_max <= 10,
             "controller.wall_curvature_max", c.wall_curvature_max, "in [0, 10] 1/m")
    _require(finite(c.seek_force) and 0 <= c.seek_force < s.task.force,
             "controller.seek_force", c.seek_force, f"in [0, task.force = {s.task.force}) N")
    _require(c.seek_force == 0 or c.seek_force > c.contact_force_threshold,
             "controller.seek_force", c.seek_force,
             f"0 or above controller.contact_force_threshold = {c.contact_force_threshold} N "
             "(the ramp starts when the seek push is measured)")
    _require(c.wrist.omega_i is None or 0.1 <= c.wrist.omega_i <= fastest,
             "controller.wrist.omega_i", c.wrist.omega_i,
             f"in [0.1, {fastest:g}] rad/s, or left out: from the arm's model")
    _require(finite(c.wrist.feedthrough_gain) and 0 < c.wrist.feedthrough_gain < 1,
             "controller.wrist.feedthrough_gain", c.wrist.feedthrough_gain,
             "in (0, 1): at 1 the wrist feeds a stiff wall's torque back at full gain")
    for f, low, high in (("zeta_i", 0.05, 10.0), ("K_i", 1e-3, 1e4), ("K_reac", 1e-3, 10.0),
                         ("omega_pd", 1.0, fastest), ("orientation_gain", 1e-3, fastest),
                         ("orientation_max_rate", 1e-3, 10.0)):
        v = getattr(c.wrist, f)
        _require(low <= v <= high, f"controller.wrist.{f}", v, f"in [{low:g}, {high:g}]")
    for f in ("joint_acceleration_std", "wall_memory_s", "outlier_sigmas"):
        v = getattr(c.estimation, f)
        _require(finite(v) and v > 0, f"controller.estimation.{f}", v, "positive")
    d = s.disturbance
    for f in ("U", "omega_0", "depth_of_cut"):
        _require(finite(getattr(d, f)) and getattr(d, f) > 0, f"disturbance.{f}",
                 getattr(d, f), "positive")
    for f in ("noise", "impact"):
        _require(0 <= getattr(d, f) <= 100, f"disturbance.{f}", getattr(d, f),
                 "in [0, 100] N m (the motor stalls at 8 N m)")
    _require(0 <= d.impact_rate <= 100, "disturbance.impact_rate", d.impact_rate,
             "in [0, 100] 1/s (each impact lasts 10 ms)")
    _require(0 <= s.seed < 2**32, "seed", s.seed, "a whole number in [0, 2**32)")
    _check_arm(s)
    _check_faults(s.faults)
    _check_safety(s)
    _check_bridge(s)


def _check_mesh(w: Wall) -> None:
    if w.shape != "mesh":
        _require(not w.mesh_file, "wall.mesh_file", w.mesh_file, "empty unless wall.shape is "
                 "'mesh'")
        return
    _require(bool(w.mesh_file), "wall.mesh_file", w.mesh_file,
             "an OBJ file when wall.shape is 'mesh'")
    path = Path(w.mesh_file)
    _require(path.suffix.lower() == ".obj", "wall.mesh_file", w.mesh_file,
             "a Wavefront .obj surface mesh")
    _require(path.is_file(), "wall.mesh_file", w.mesh_file,
             "an existing file (a relative path is read from the scenario file's folder)")
    _require(w.mesh_units in MESH_UNITS, "wall.mesh_units", w.mesh_units,
             "one of " + ", ".join(repr(u) for u in MESH_UNITS))
    _require(math.isfinite(w.mesh_scale) and w.mesh_scale > 0, "wall.mesh_scale",
             w.mesh_scale, "a positive factor")


def _check_area(t: Task) -> None:
    finite = math.isfinite
    for f in ("pass_spacing", "approach_depth", "target_depth"):
        v = getattr(t, f)
        _require(finite(v) and v > 0, f"task.{f}", v, "a positive length, m")
    _require(finite(t.overlap) and t.overlap >= 0, "task.overlap", t.overlap,
             "a non-negative length, m")
    if t.area is None:
        return
    for f in ("origin", "along", "across"):
        v = getattr(t.area, f)
        _require(len(v) == 3 and all(map(finite, v)), f"task.area.{f}", v,
                 "3 finite coordinates, m")
    along, across = np.asarray(t.area.along), np.asarray(t.area.across)
    for f, v in (("along", along), ("across", across)):
        _require(np.linalg.norm(v) >= 1e-3, f"task.area.{f}", v.tolist(),
                 "an edge at least 1 mm long")
    cosine = abs(along @ across) / (np.linalg.norm(along) * np.linalg.norm(across))
    _require(cosine < 1e-6, "task.area.across", t.area.across,
             "perpendicular to task.area.along (the area is a rectangle)")


def _check_arm(s: Scenario) -> None:
    """The arm section and the start, as data; ``grinding.checks`` checks the model."""
    finite = math.isfinite
    a, t = s.arm, s.task
    _require("://" in a.urdf or Path(a.urdf).is_file(), "arm.urdf", a.urdf,
             "an existing file (relative to the scenario file) or a package:// URL")
    _require(bool(a.flange), "arm.flange", a.flange, "the name of the arm's flange body or frame")
    for name, value in (("arm.tool_mount.xyz", a.tool_mount.xyz),
                        ("arm.tool_mount.rpy", a.tool_mount.rpy),
                        ("arm.base.xyz", a.base.xyz), ("arm.base.rpy", a.base.rpy)):
        _require(len(value) == 3 and all(map(finite, value)), name, value,
                 "3 finite numbers (m, or rad)")
    _require(len(a.q0) in (0, 6) and all(map(finite, a.q0)), "arm.q0", a.q0,
             "6 finite joint positions, rad, or empty (solved from task.start)")
    _require(len(t.start) in (0, 3) and all(map(finite, t.start)), "task.start", t.start,
             "[x, y, z], m in W, or empty")
    _require(bool(a.q0) or bool(t.start), "task.start", t.start,
             "a point [x, y, z] (m, in W) where the tcp starts: arm.q0 is empty")
    _require(not (a.q0 and t.start), "task.start", t.start,
             "empty while arm.q0 is given (the path starts at the tcp at arm.q0); set "
             "arm.q0: [] to solve the start from task.start")
    n = t.wall_normal
    _require(len(n) == 3 and all(map(finite, n)) and math.hypot(*n) > 1e-9,
             "task.wall_normal", n, "a non-zero direction [x, y, z] in W")


def _check_faults(f: Faults) -> None:
    finite = math.isfinite
    _require(finite(f.start_s) and f.start_s >= 0, "faults.start_s", f.start_s,
             "a finite time >= 0, s")
    _require(finite(f.duration_s) and f.duration_s >= 0, "faults.duration_s", f.duration_s,
             "a finite duration >= 0, s")
    _require(all(r in (1, 2, 3, 4) for r in f.radars_dead)
             and len(set(f.radars_dead)) == len(f.radars_dead),
             "faults.radars_dead", f.radars_dead, "distinct radar numbers among 1, 2, 3, 4")
    _require(finite(f.radar_spike_m) and abs(f.radar_spike_m) <= 1.0, "faults.radar_spike_m",
             f.radar_spike_m, "within [-1, 1] m")
    for name in ("radar_spike_probability", "ft_dropout_probability"):
        v = getattr(f, name)
        _require(finite(v) and 0 <= v <= 1, f"faults.{name}", v, "a probability in [0, 1]")
    _require(finite(f.radar_noise_std) and f.radar_noise_std >= 0, "faults.radar_noise_std",
             f.radar_noise_std, "non-negative, m")
    for name in ("ft_bias", "ft_noise_std"):
        v = getattr(f, name)
        _require(len(v) == 6 and all(map(finite, v)), f"faults.{name}", v,
                 "6 finite numbers [torque N m; force N]")
    _require(all(x >= 0 for x in f.ft_noise_std), "faults.ft_noise_std", f.ft_noise_std,
             "non-negative")
    _require(finite(f.ft_saturation_N) and f.ft_saturation_N >= 0, "faults.ft_saturation_N",
             f.ft_saturation_N, "non-negative, N (0 = no saturation)")
    _require(finite(f.impact_factor) and 0 <= f.impact_factor <= 100, "faults.impact_factor",
             f.impact_factor, "in [0, 100]")


def _check_safety(s: Scenario) -> None:
    finite = math.isfinite
    f = s.safety
    _require(finite(f.force_limit_factor) and 1 <= f.force_limit_factor <= 10,
             "safety.force_limit_factor", f.force_limit_factor, "in [1, 10] (x task.force)")
    _require(finite(f.force_margin_factor)
             and 0 <= f.force_margin_factor < f.force_limit_factor,
             "safety.force_margin_factor", f.force_margin_factor,
             f"in [0, safety.force_limit_factor = {f.force_limit_factor:g})")
    for name in ("reflex_gain", "reflex_integral_gain"):
        _require(finite(getattr(f, name)) and getattr(f, name) >= 0, f"safety.{name}",
                 getattr(f, name), "non-negative")
    gain = f.reflex_gain + f.reflex_integral_gain * s.controller.control_period / 2
    _require(gain < 1, "safety.reflex_gain", f.reflex_gain,
             "below 1 - safety.reflex_integral_gain x controller.control_period / 2 = "
             f"{1 - gain + f.reflex_gain:g} (the reflex's loop gain on a stiff wall < 1)")
    _require(finite(f.velocity_fraction) and 0 < f.velocity_fraction < 1,
             "safety.velocity_fraction", f.velocity_fraction, "in (0, 1)")
    limits = f.joint_position_limits
    _require(not limits or (len(limits) == 6 and all(
        len(pair) == 2 and all(map(finite, pair)) and pair[0] < pair[1] for pair in limits)),
             "safety.joint_position_limits", limits,
             "empty or 6 pairs [lower, upper], rad, lower < upper")
    _require(finite(f.position_margin) and f.position_margin > 0, "safety.position_margin",
             f.position_margin, "positive, rad")
    _check_supervisor(s)


def _check_supervisor(s: Scenario) -> None:
    from grinding.systems.supervisor import frozen_samples_needed

    finite, v = math.isfinite, s.safety.supervisor
    ft = s.sensors.force_torque
    low = max(2 * ft.sample_period, s.controller.control_period)
    _require(finite(v.ft_timeout_s) and low <= v.ft_timeout_s <= 1.0,
             "safety.supervisor.ft_timeout_s", v.ft_timeout_s,
             f"in [{low:g}, 1] s (two F/T samples at least: one missing sample is a dropout)")
    # Between its samples a sensor's reading holds (the plant's state between its steps,
    # the F/T's noise between its samples): those repeats are no freeze.
    h = s.controller.control_period
    held = math.ceil(s.plant.time_step / h - 1e-9)
    needed = max(frozen_samples_needed(ft.noise_std, ft.resolution)
                 * math.ceil(ft.sample_period / h - 1e-9), held + 1)
    _require(v.ft_frozen_samples == 0 or needed <= v.ft_frozen_samples <= 10000,
             "safety.supervisor.ft_frozen_samples", v.ft_frozen_samples,
             f"0 (off) or in [{needed}, 10000]: with sensors.force_torque's noise, "
             "resolution and sample period a healthy sensor repeats fewer times in a row than "
             "that with probability 1 - 1e-9" if needed < math.inf else
             "0 (off): every component of sensors.force_torque is rounded without noise, so "
             "it repeats its reading whenever the tool rests (nothing shows a freeze)")
    _require(held + 1 <= v.encoder_frozen_samples <= 10000,
             "safety.supervisor.encoder_frozen_samples", v.encoder_frozen_samples,
             f"in [{held + 1}, 10000] (the plant's state holds for plant.time_step / "
             "controller.control_period samples)")
    _require(finite(v.radars_dark_diameters) and 0 < v.radars_dark_diameters <= 100,
             "safety.supervisor.radars_dark_diameters", v.radars_dark_diameters,
             "in (0, 100] disc diameters")
    _require(finite(v.release_rate) and 0 < v.release_rate <= 1e5,
             "safety.supervisor.release_rate", v.release_rate, "in (0, 1e5] N/s")
    _require(finite(v.backoff) and 1e-3 <= v.backoff <= 0.5, "safety.supervisor.backoff",
             v.backoff, "in [0.001, 0.5] m")


def _check_bridge(s: Scenario) -> None:
    finite = math.isfinite
    b, step, period = s.bridge, s.plant.time_step, s.controller.control_period
    _require(finite(b.command_timeout_s) and 2 * step <= b.command_timeout_s <= 0.1,
             "bridge.command_timeout_s", b.command_timeout_s,
             f"in [2 x plant.time_step = {2 * step:g}, 0.1] s (a command normally answers the "
             "status of the cycle before; 0.1 s is 100 cycles of running on a stale command)")
    _require(finite(b.status_timeout_s) and period <= b.status_timeout_s <= 0.1,
             "bridge.status_timeout_s", b.status_timeout_s,
             f"in [controller.control_period = {period:g}, 0.1] s")
    _require(b.rejected_in_a_row >= 1, "bridge.rejected_in_a_row", b.rejected_in_a_row,
             ">= 1 message")
    _require(finite(b.hold_time_constant_s) and step <= b.hold_time_constant_s <= 1.0,
             "bridge.hold_time_constant_s", b.hold_time_constant_s,
             f"in [plant.time_step = {step:g}, 1] s (per step the hold scales the joint speeds "
             "by 1 - time_step / T, which must stay in [0, 1))")
