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
import typing
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_load, yaml_load_typed

from grinding.plant.arm import joint_limits, make_arm_model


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
    """``flat`` (a box) or ``cylinder`` (a vertical cylinder section, convex towards the arm)."""
    surface_point: list[float] = dc.field(default_factory=lambda: [1.5, 0.0, 1.2])
    """A point of the surface in W, m, where the path starts."""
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


@dc.dataclass
class Contact:
    """Compliant hydroelastic contact between the rigid disc and the wall (DESIGN.md 4, 4b).

    The wall carries the compliance of the disc's backing pad and the plaster layer lumped
    together: ``pressure_stiffness`` is the pressure per metre of penetration, so the whole
    180 mm disc face pressed flat has a stiffness of ``pressure_stiffness * pi * 0.09**2``
    (2.0e5 N/m by default: 90 N sinks it 0.44 mm).
    """

    pressure_stiffness: float = 8.0e6
    """Pa/m. Drake's hydroelastic modulus is this times the shape's depth scale."""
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
class Arm:
    q0: list[float] = dc.field(
        default_factory=lambda: [0.0, 0.420849, -0.1475772, 0.0, -0.2732677, 0.0])
    """Initial joint positions, rad: the disc face level at (1.43, 0, 1.2) m, 0.07 m in front
    of the default wall (the trajectory meets the wall at ~1.0 s, the smooth transition
    touches it at ~1.4 s)."""


@dc.dataclass
class Task:
    """The grinding task as planned: the tcp's path and the force to hold (Section III).

    The path starts at the tcp's initial position (from ``arm.q0``), goes to each waypoint
    in turn (jerk-limited, stopping at each) and waits ``dwell_s`` there. The first waypoint
    is the approach: 2 cm behind where the planner believes the wall is, so the tool meets
    the wall however far it really is; the force loop then holds the tool on it.
    """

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


@dc.dataclass
class Wrist:
    """Wrist admittance (eqs. 15-20) and the radar orientation command (Section II-E)."""

    omega_i: float = 7.0
    """rad/s, eq. (18): the admittance's natural frequency."""
    zeta_i: float = 1.0
    """eq. (18): critically damped, no overshoot after an impact."""
    K_i: float = 20.0
    """N m/rad: admittance stiffness; M_i = K_i / omega_i^2, D_i = 2 zeta_i sqrt(M_i K_i).
    M_i (0.41 kg m^2) must exceed the wrist's own inertia (0.27 kg m^2 on joints 5-6) by
    the PD's feedthrough, or the wrist oscillates on a stiff wall (checked: see
    WristAdmittance)."""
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
    K_Dn: float = 150.0
    """1/s: damping on the force-controlled axis, our addition (DESIGN.md 4b)."""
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
    impact_factor: float = 1.0
    """The grinding impacts' amplitude (``disturbance.impact``) times this, whole run."""

    def in_window(self, t: float) -> bool:
        """Whether a sample taken at time ``t`` (s) is inside the fault window."""
        return self.start_s <= t < self.start_s + self.duration_s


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
    work cell restricts a robot); empty = the arm's own limits (urdf/grinding_arm.urdf)."""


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
    seed: int = 0
    """Seeds every random draw of a run (sensor noise, disturbance): same seed, same run."""


def load_scenario(path=None, *, text=None,
                  schema: type = Scenario):
    """Reads a scenario from a YAML file (or ``text``); no file and no text give the defaults.

    Raises ScenarioError naming the field for an unknown key, a wrong type or a bad value.
    """
    if path is not None:
        path = Path(path)
        if not path.is_file():
            raise ScenarioError(f"scenario file {str(path)!r} does not exist")
        text = path.read_text()
    if text is None or not text.strip():
        scenario = schema()
    else:
        try:
            data = yaml_load(data=text)
        except RuntimeError as e:
            raise ScenarioError(f"scenario is not valid YAML: {e}") from None
        if data is None:
            data = {}
        _check(data, schema, "")
        scenario = yaml_load_typed(schema=schema, data=text)
    check_ranges(scenario)
    return scenario


def _check(data, schema, where: str) -> None:
    """Walks ``data`` against the dataclass ``schema``, naming the first bad field."""
    name = where or "the scenario"
    if not isinstance(data, dict):
        raise ScenarioError(f"{name}: expected a mapping of fields, got {data!r}")
    hints = typing.get_type_hints(schema)
    fields = {f.name for f in dc.fields(schema)}
    for key, value in data.items():
        path = f"{where}.{key}" if where else str(key)
        if key not in fields:
            close = difflib.get_close_matches(str(key), sorted(fields), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ScenarioError(
                f"{path}: unknown field{hint} (fields of {name}: {', '.join(sorted(fields))})")
        _check_value(value, hints[key], path)


def _is_float(value) -> bool:
    """A YAML number; YAML 1.1 reads ``2e6`` (no ``+``, no dot) as a string, accept it."""
    if isinstance(value, bool):
        return False
    if isinstance(value, str):
        try:
            float(value)
        except ValueError:
            return False
        return True
    return isinstance(value, (int, float))


def _check_value(value, hint, path: str) -> None:
    if dc.is_dataclass(hint):
        _check(value, hint, path)
        return
    origin = typing.get_origin(hint)
    if origin is list:
        (item,) = typing.get_args(hint)
        if not isinstance(value, list):
            raise ScenarioError(f"{path}: expected a list of {item.__name__}, got {value!r}")
        for i, v in enumerate(value):
            _check_value(v, item, f"{path}[{i}]")
        return
    ok = {
        float: _is_float(value),
        int: isinstance(value, int) and not isinstance(value, bool),
        str: isinstance(value, str),
        bool: isinstance(value, bool),
    }[hint]
    if not ok:
        raise ScenarioError(f"{path}: expected a {hint.__name__}, got {value!r}")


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
        raise ScenarioError(f"{field} = {value!r}: must be {allowed}")


def check_ranges(s: Scenario) -> None:
    """Physical range checks, each naming the field, the value and what is allowed."""
    finite = math.isfinite
    _require(finite(s.plant.time_step) and 0 < s.plant.time_step <= 0.01,
             "plant.time_step", s.plant.time_step, "in (0, 0.01] s")
    _require(s.wall.shape in ("flat", "cylinder"), "wall.shape", s.wall.shape,
             "'flat' or 'cylinder'")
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
    for f in ("radius", "width", "height", "thickness", "hole_size"):
        v = getattr(s.wall, f)
        _require(finite(v) and v > 0, f"wall.{f}", v, "a positive length, m")
    c = s.contact
    _require(finite(c.pressure_stiffness) and c.pressure_stiffness > 0,
             "contact.pressure_stiffness", c.pressure_stiffness, "positive, Pa/m")
    _require(finite(c.hunt_crossley_dissipation) and c.hunt_crossley_dissipation > 0,
             "contact.hunt_crossley_dissipation", c.hunt_crossley_dissipation, "positive, s/m")
    _require(0 <= c.dynamic_friction <= c.static_friction, "contact.dynamic_friction",
             c.dynamic_friction, f"in [0, static_friction = {c.static_friction}]")
    _require(c.disc_resolution_hint > 0, "contact.disc_resolution_hint",
             c.disc_resolution_hint, "positive, m")
    ft = s.sensors.force_torque
    for f in ("bias", "noise_std", "resolution"):
        v = getattr(ft, f)
        _require(len(v) == 6 and all(map(finite, v)), f"sensors.force_torque.{f}", v,
                 "6 finite numbers [torque N m; force N]")
    for f in ("noise_std", "resolution"):
        _require(all(x >= 0 for x in getattr(ft, f)), f"sensors.force_torque.{f}",
                 getattr(ft, f), "non-negative")
    _require(ft.sample_period > 0, "sensors.force_torque.sample_period", ft.sample_period,
             "positive, s")
    r = s.sensors.radars
    _require(r.sample_period > 0, "sensors.radars.sample_period", r.sample_period,
             "positive, s")
    _require(r.max_range > 0, "sensors.radars.max_range", r.max_range, "positive, m")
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
    _require(len(t.dwell_s) == len(t.waypoints) and all(d >= 0 for d in t.dwell_s),
             "task.dwell_s", t.dwell_s, f"{len(t.waypoints)} non-negative times, s")
    for f in ("v_max", "a_max", "j_max", "force_ramp_s"):
        _require(finite(getattr(t, f)) and getattr(t, f) > 0, f"task.{f}", getattr(t, f),
                 "positive")
    _require(finite(t.force) and 0 < t.force <= 300, "task.force", t.force,
             "in (0, 300] N (what the arm can push at its working pose)")
    _require(t.settle_s >= 0, "task.settle_s", t.settle_s, "non-negative, s")
    c = s.controller
    _require(c.transition in ("smooth", "direct"), "controller.transition", c.transition,
             "'smooth' or 'direct'")
    _require(0 < c.control_period <= 0.01, "controller.control_period", c.control_period,
             "in (0, 0.01] s")
    for f in ("position_bandwidth", "d_final_gap", "contact_force_threshold"):
        _require(finite(getattr(c, f)) and getattr(c, f) > 0, f"controller.{f}",
                 getattr(c, f), "positive")
    _require(finite(c.K_PF) and 0 <= c.K_PF < 1, "controller.K_PF", c.K_PF,
             "in [0, 1): on a stiff wall the measured force follows the command within the "
             "loop's delay and K_PF is the loop gain")
    _require(finite(c.wrench_filter_hz) and 0 < c.wrench_filter_hz < 0.5 / c.control_period,
             "controller.wrench_filter_hz", c.wrench_filter_hz,
             f"in (0, {0.5 / c.control_period:g}) Hz, below the control rate's Nyquist rate")
    for f in ("K_IF", "K_Dn"):
        _require(finite(getattr(c, f)) and getattr(c, f) >= 0, f"controller.{f}",
                 getattr(c, f), "non-negative")
    _require(0 < c.s_f_final < 1, "controller.s_f_final", c.s_f_final, "in (0, 1)")
    _require(finite(c.wall_curvature_max) and 0 <= c.wall_curvature_max <= 10,
             "controller.wall_curvature_max", c.wall_curvature_max, "in [0, 10] 1/m")
    _require(finite(c.seek_force) and 0 <= c.seek_force < s.task.force,
             "controller.seek_force", c.seek_force, f"in [0, task.force = {s.task.force}) N")
    _require(c.seek_force == 0 or c.seek_force > c.contact_force_threshold,
             "controller.seek_force", c.seek_force,
             f"0 or above controller.contact_force_threshold = {c.contact_force_threshold} N "
             "(the ramp starts when the seek push is measured)")
    for f in ("omega_i", "zeta_i", "K_i", "K_reac", "omega_pd", "orientation_gain",
              "orientation_max_rate"):
        v = getattr(c.wrist, f)
        _require(finite(v) and v > 0, f"controller.wrist.{f}", v, "positive")
    for f in ("joint_acceleration_std", "wall_memory_s", "outlier_sigmas"):
        v = getattr(c.estimation, f)
        _require(finite(v) and v > 0, f"controller.estimation.{f}", v, "positive")
    d = s.disturbance
    for f in ("U", "omega_0", "depth_of_cut"):
        _require(finite(getattr(d, f)) and getattr(d, f) > 0, f"disturbance.{f}",
                 getattr(d, f), "positive")
    for f in ("noise", "impact", "impact_rate"):
        _require(finite(getattr(d, f)) and getattr(d, f) >= 0, f"disturbance.{f}",
                 getattr(d, f), "non-negative")
    _require(len(s.arm.q0) == 6 and all(map(finite, s.arm.q0)), "arm.q0", s.arm.q0,
             "6 finite joint positions, rad")
    _check_wrist_feedthrough(s)
    _check_force_estimation(s)

    _check_faults(s.faults)
    _check_safety(s)
    _check_bridge(s)


def _check_wrist_feedthrough(s: Scenario) -> None:
    """The wrist admittance's inertia M_i = K_i / omega_i^2 against the wrist's own at q0
    (``grinding.systems.wrist_admittance.feedthrough_gain``): a gain of 1 or more puts the
    wrist into a 500 Hz oscillation on a stiff wall."""
    from grinding.plant.arm import make_arm_model
    from grinding.systems.wrist_admittance import admittance_gains, feedthrough_gain

    w, h = s.controller.wrist, s.controller.control_period
    model = make_arm_model()
    context = model.CreateDefaultContext()
    model.SetPositions(context, s.arm.q0)
    inertia = model.CalcMassMatrix(context).diagonal()[3:6]
    M_i, D_i, K_i = admittance_gains(w.omega_i, w.zeta_i, w.K_i / w.omega_i**2)
    gain = feedthrough_gain(inertia, M_i, D_i, K_i, w.omega_pd**2, 2 * w.omega_pd, h)
    joint = int(np.argmax(gain))
    _require(gain[joint] < 1.0, "controller.wrist.K_i", w.K_i,
             f"above about {gain[joint] * w.K_i:.0f} N m/rad with omega_i = {w.omega_i} rad/s: "
             f"K_i / omega_i^2 = {M_i:.3g} kg m^2 is the admittance's inertia, and against "
             f"joint {joint + 4}'s own {inertia[joint]:.3g} kg m^2 it feeds the wall's torque "
             f"back with gain {gain[joint]:.2f} (it must be < 1; or lower omega_i)")


def _check_force_estimation(s: Scenario) -> None:
    """The force loop with the normal force estimator in it (``NormalForceEstimator``): on a
    stiff wall its gain is K_PF times the estimate's largest answer to the true force, which
    is 1 while the stiffness estimate does not exceed the wall's, and (L + 2 (1 - L) rho) /
    (2 - L) when it does by rho (``force_loop_gain``). rho: a secant's three-sigma error from
    the encoders' count at the tcp; L: the estimator's gain there (at least the F/T
    low-pass's step); over walls from 1/100 to 100 times the nominal stiffness."""
    from grinding.plant.arm import make_arm_model
    from grinding.systems.joint_state_observer import along_tool_axis, observer_gain
    from grinding.systems.normal_force_estimator import (NOMINAL_STIFFNESS, estimator_gain,
                                                         force_loop_gain, reading_std,
                                                         secant_error)

    c, encoders, ft = s.controller, s.sensors.encoders, s.sensors.force_torque
    _, P = observer_gain(encoders.position_resolution / math.sqrt(12),
                         encoders.velocity_noise_std, c.estimation.joint_acceleration_std,
                         c.control_period)
    model = make_arm_model()
    speed_std, position_std = (along_tool_axis(model, s.arm.q0, math.sqrt(P[i, i]))
                               for i in (1, 0))
    force_std = reading_std(ft.noise_std[3], ft.resolution[3])
    min_gain = -math.expm1(-2 * math.pi * c.wrench_filter_hz * c.control_period)
    gain, k = max((force_loop_gain(c.K_PF, estimator_gain(
        force_std, speed_std, k, c.control_period, min_gain),
        1.0 + secant_error(position_std, k)), k)
        for k in NOMINAL_STIFFNESS * np.logspace(-2, 2, 41))
    _require(gain < 1.0, "controller.K_PF", c.K_PF,
             f"lower: with the force estimator the force loop's gain on a {k:.3g} N/m wall is "
             f"{gain:.3f} (it must be < 1; the encoders' count at the tcp makes the stiffness "
             "estimate's three-sigma error too large for it)")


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
    arm = joint_limits(make_arm_model())
    arm_limits = [[float(a), float(b)] for a, b in zip(arm["lower"], arm["upper"])]
    limits = f.joint_position_limits or arm_limits
    _require(len(limits) == 6 and all(
        len(pair) == 2 and all(map(finite, pair)) and lo <= pair[0] < pair[1] <= hi
        for pair, (lo, hi) in zip(limits, arm_limits)),
             "safety.joint_position_limits", f.joint_position_limits,
             f"empty or 6 pairs [lower, upper], rad, lower < upper, within the arm's {arm_limits}")
    half_range = min(b - a for a, b in limits) / 2
    _require(finite(f.position_margin) and 0 < f.position_margin < half_range,
             "safety.position_margin", f.position_margin,
             f"in (0, {half_range:g}) rad (half the narrowest joint range)")
    _require(all(a <= q <= b for q, (a, b) in zip(s.arm.q0, limits)), "arm.q0", s.arm.q0,
             f"inside safety.joint_position_limits {limits}")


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
    _require(finite(b.hold_time_constant_s) and step <= b.hold_time_constant_s <= 1.0,
             "bridge.hold_time_constant_s", b.hold_time_constant_s,
             f"in [plant.time_step = {step:g}, 1] s (per step the hold scales the joint speeds "
             "by 1 - time_step / T, which must stay in [0, 1))")
