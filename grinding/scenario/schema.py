"""The typed scenario: everything a run is built from, with the paper's scenario as defaults.

Plain data: these dataclasses (the controller's in ``grinding.scenario.control``), read from
YAML by ``grinding.scenario.loader.load_scenario`` and checked as data by
``grinding.scenario.ranges``; what the arm's model decides is checked and filled in above
(``grinding.model.operating_point``). Units are SI (m, s, kg, N, rad) unless a name says
otherwise. Frames: world W (z up, the arm's base at the origin, the wall
in front of it along +x), tool T (origin at the disc face centre, +x along the disc axis
towards the wall).
"""

import dataclasses as dc
import math
import typing

from grinding.scenario.control import Bridge, Controller, Safety


@dc.dataclass
class PlantConfig:
    """The discrete MultibodyPlant."""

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
    """Compliant hydroelastic contact between the rigid disc and the wall.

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
    """m. Mesh size of the rigid disc (coarser is cheaper)."""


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
    range: list[float] = dc.field(default_factory=lambda: [20.0, 20.0, 20.0, 900.0, 500.0, 500.0])
    """The calibrated range per component, N m and N ([torque; force] in S, x_S the disc
    axle): a reading at or beyond it is saturated and the controller takes it for no
    reading (``grinding.systems.safety.sensor_gate``). The default: an ATI Axia80-M20 at its
    SI-500-20 calibration (F_z 900 N along the axle, F_x, F_y 500 N, each torque 20 N m)."""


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
    position_range: float = 2 * math.pi * 2048
    """rad: the encoder's measuring range each way from zero; a reading beyond it is no
    reading (``grinding.systems.safety.sensor_gate``). The default: a multi-turn absolute
    encoder's 12-bit turn counter, +-2048 turns. A velocity reading is bounded by the encoder
    itself: more than half a turn per control period cannot be told from less, so
    |v| <= pi / ``controller.control_period``."""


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
"""The project's arm (urdf/grinding_arm.urdf), the default of ``arm.urdf``."""
PROJECT_ARM_Q0 = (0.0, 0.420849, -0.1475772, 0.0, -0.2732677, 0.0)
"""rad: the project arm's start, the default of ``arm.q0``: the disc face level at
(1.43, 0, 1.2) m, 0.07 m in front of the default wall (the trajectory meets the wall at
~1.0 s, the smooth transition touches it at ~1.25 s)."""


@dc.dataclass
class Arm:
    """The robot: any 6-R arm with a spherical wrist, from its model file, with
    the project's tool (urdf/grinding_tool.urdf: the F/T sensor, the grinder, the
    disc and the radars) welded to its flange. ``grinding.model.checks`` checks the model when
    a scenario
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
    (``grinding.model.checks.start_configuration``). The default is the project arm's start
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
    first waypoint is the approach: 2 cm behind where the planner believes the wall is, so the
    tool meets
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
    """An area to grind: its passes (``planner``) replace ``waypoints`` and the run writes
    the removal map."""
    pass_spacing: float = 0.09
    """m: at most this between the passes' centre lines (evenly spread from one edge of
    the area to the other)."""
    overlap: float = 0.0
    """m: each pass runs this far past both ends of the area, so that the turns (where
    the disc stops and grinds deeper) fall outside it."""
    force_beside: typing.Optional[float] = None
    """N: the force past the area's ends, where the landing and the turns lie (at most
    ``force``): ``force`` over the area, falling linearly to this over ``overlap`` past its
    ends (``grinding.systems.planning.force_schedule``); null: ``force`` everywhere. The
    disc standing to step over cuts deepest there; lighter, it bears less evenly in the
    turns, most beside a feature (the walls and areas guide has the figures)."""
    approach_depth: float = 0.02
    """m: the raster's targets lie this far behind the planned plane (into the wall), so
    the tool meets the wall however far it really is; in contact the force loop holds it."""
    target_depth: float = 1e-3
    """m: the layer to remove; coverage counts the cells ground at least this deep. The
    default is eq. (24)'s depth of cut, the mean depth one pass removes across its swath."""
    coverage_target: float = 0.98
    """The share of the area's cells to grind at least ``target_depth`` deep: the planner
    on the map spaces its passes for it (a line under each pass's centre, where the disc
    barely moves against the wall, may stay a little short)."""
    repass_budget_s: typing.Optional[float] = None
    """s (``planner: map``): how long the re-passes may take after the raster: rounds of
    passes over the cells the controller's removal estimate finds short of
    ``target_depth``, until none is or this runs out; 0: none; null: half the raster's
    planned time."""
    repass_force_min: float = 20.0
    """N: the least force a round of re-passes runs at (``force`` if that is less). A round
    asks the force at which its passes, as predicted on the map, give the short cells what
    they lack (and a tenth of the target more), at most ``force``: cells one pass short by
    little get a light pass, not a whole pass's depth over the cells round them. Lighter,
    the disc bears less evenly: tilted theta on the pad, its centre of pressure lies
    theta R^2 K / (4 F) off centre (the results page: the depth beside the area)."""
    planner: str = "map"
    """With an area: ``map``, scan the area with the radars at stand-off, then plan the
    passes on the surface seen (``grinding.planning.scan``, ``grinding.planning.
    surface_raster``): spacing, heights and the disc's normal from it, the approach where
    the radars see the wall; ``plane``, the raster on the area's nominal plane
    (``grinding.planning.raster``), ``pass_spacing`` apart, ``dwell_s[0]`` at the approach."""
    scan_speed: float = 0.2
    """m/s: the scan's feed at stand-off (``planner: map``): the radars sample every 2 mm at
    their 100 Hz, a fifth of the map's 10 mm cells."""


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
    """Faults injected during a run, for robustness trials; the defaults inject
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
    ft_frozen_components: list[int] = dc.field(default_factory=list)
    """In the window these components of the F/T reading (numbers 1-6: the torques about
    x, y, z of S, then the forces along them) repeat, bit for bit, their value of the first
    sample in the window; the others stay live (one stuck channel of the transducer)."""
    encoders_frozen_joints: list[int] = dc.field(default_factory=list)
    """In the window these joints' readings (numbers 1-6: q_j and v_j) repeat, bit for bit,
    their values of the first sample in the window; the other joints stay live."""
    impact_factor: float = 1.0
    """The grinding impacts' amplitude (``disturbance.impact``) times this, whole run."""

    def in_window(self, t: float) -> bool:
        """Whether a sample taken at time ``t`` (s) is inside the fault window."""
        return self.start_s <= t < self.start_s + self.duration_s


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

