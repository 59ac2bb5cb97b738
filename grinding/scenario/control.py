"""The controller's part of the scenario: its gains (``Controller``, ``Wrist``,
``Estimation``), the safety layer (``Safety``, ``Supervisor``) and the LCM bridge
(``Bridge``). Plain data, as ``grinding.scenario.schema``; units SI unless a name says
otherwise."""

import dataclasses as dc
import typing


@dc.dataclass
class Wrist:
    """Wrist admittance (eqs. 15-20) and the radar orientation command (Section II-E)."""

    omega_i: typing.Optional[float] = None
    """rad/s, eq. (18): the admittance's natural frequency. None (the default): from the
    arm's model when the scenario is run (``grinding.model.gains.admittance_frequency``), so
    that the
    admittance's inertia M_i = K_i / omega_i^2 stands to the wrist's own inertia at the
    start as ``feedthrough_gain`` says (7.0 rad/s on the project arm)."""
    zeta_i: float = 1.0
    """eq. (18): critically damped, no overshoot after an impact."""
    K_i: float = 20.0
    """N m/rad: admittance stiffness; M_i = K_i / omega_i^2, D_i = 2 zeta_i sqrt(M_i K_i)."""
    feedthrough_gain: float = 0.78
    """How much of a stiff wall's torque the wrist admittance may feed straight back within
    a period (``grinding.model.gains.feedthrough_gain``, largest over joints
    4-6 at the start), in (0, 1): at 1 or more the wrist oscillates at half the control
    rate on a stiff wall. Sets M_i when ``omega_i`` is None; with ``omega_i`` given, the
    gain it gives must stay below 1."""
    K_reac: float = 1.0
    """eq. (15)."""
    omega_pd: typing.Optional[float] = None
    """rad/s: the wrist's inner PD (eq. 19), K_p = omega^2, K_d = 2 omega (critical). None
    (the default): from the control period h when the scenario is run
    (``grinding.model.gains.inner_pd_bandwidth``): 100 rad/s at 1 ms, 100 sqrt(1 ms / h)
    at a slower period."""
    orientation_gain: float = 5.0
    """1/s: how fast the radar estimate turns the tool to the wall."""
    orientation_max_rate: float = 0.2
    """rad/s per joint."""


@dc.dataclass
class Estimation:
    """The estimators between the sensors and the control law: the joint state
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
class PlanClock:
    """When the plan moves on (``grinding.systems.planning.plan_clock``): after each contact
    it holds the next departure, or pauses a pass under way, until the force is in its
    band."""

    band: float = 2.0
    """N: the force error the task allows (the paper's Fig. 12b: "an error less than
    2 N"): the slide starts only within it."""
    settle_s: float = 0.05
    """s: how long the force must stay in the band: four of the force loop's 12 ms time
    constants on the design wall (the ramp's 2.1 N lag over its 180 N/s)."""
    max_wait_s: float = 2.0
    """s: the longest a contact holds the plan (four times the paper's 0.5 s ramp): then it
    moves on in band or not, and the force error shows in the metrics."""


@dc.dataclass
class EdgeStop:
    """How the slide stops at the wall's edge (``grinding.systems.planning.edge_stop``): a
    leading radar dark in contact, two others seeing the wall, is the edge; the reference is
    pulled back so the disc stays on the wall the radars have seen, hanging over its edge as
    far as a pass along it needs to grind the edge's line to ``task.target_depth`` at the
    task's force and feed (``grinding.planning.surface_raster.edge_overhang``: 15.8 mm for
    the default task's 1 mm)."""

    dark_samples: int = 3
    """Radar samples (``sensors.radars.sample_period``) a leading radar must stay dark: a
    lone dropout is no edge; at the task's 0.1 m/s the disc runs 3 mm on meanwhile."""


@dc.dataclass
class Controller:
    """The hybrid controller of Fig. 2; its gains are derived in the documentation's design
    notes (docs/design-notes.md)."""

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
    """1/s: damping on the force-controlled axis, our addition. None (the
    default): from the arm's model when the scenario is run (``grinding.model.checks``):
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
    seek_force: typing.Optional[float] = None
    """N: F_0 of eq. (14), the push that closes the last gap once S_f = 1; the ramp
    starts when the F/T sensor shows contact (ForceLoop). None (the default): from the
    arm's model when the scenario is run (``grinding.model.gains.seek_force``): the push
    (1 + K_PF) F_0 against the normal damping Lambda_nn K_Dn closes the gap at the speed
    the force ramp asks of the design wall, F_final / (w k): the ramp then starts with the
    tool already moving as it must (1.93 N, 0.9 mm/s on the project arm)."""
    contact_force_threshold: float = 1.0
    """N: measured normal force that establishes contact (t_impact of eq. 14)."""
    ramp_lead: float = 0.0
    """N: how far the force ramp of eq. (14) may run ahead of the F/T's reading of the normal
    force (ForceLoop): its clock waits while the force lags more (a disc landing on its rim),
    and a force that falls takes the ramp down with it (to F_0 at least). 0 (the default):
    off, the ramp by the clock alone, as eq. (14) prints it. The area scenarios ship 1.5 N,
    three quarters of the paper's force error (Fig. 12b: "an error less than 2 N"), the rest
    for the force's change within a period and the reading's noise. While it waits, the tool closes on the wall at (1 + K_PF) ramp_lead / (Lambda
    K_Dn), ~0.7 mm/s on the project arm: on a contact softer than ~1.3e5 N/m (a line on a
    column, a rim) the ramp takes longer than ``task.force_ramp_s``."""
    integral_cop_max: float = 0.010
    """m: the force loop's integral (``K_IF``) holds while the contact's centre of pressure,
    from the F/T wrench, is further than this from the disc centre (ForceLoop): the disc
    bearing on part of its face (riding over a step, over a hole) rocks as the wrist lays it
    flat, and the integral would store that transient as a bias. 10 mm, the project's
    target for the centre of pressure ("near the disc centre", the paper's Fig. 15): a disc
    pressed beyond it is not seated as the task asks. 0: off, the integral runs wherever
    the disc bears."""
    ft_tare_s: float = 0.1
    """s: the F/T tare (``grinding.systems.safety.ft_tare``) averages this long from the first
    step, while the radars see the wall farther than d_final (free space): 100 samples at 1 kHz
    leave sigma / 10 of the sensor's noise in the offset (6 mN for the ATI Mini45), and the
    approach from 70 mm reaches 40 mm after ~0.45 s."""
    wrist: Wrist = dc.field(default_factory=Wrist)
    estimation: Estimation = dc.field(default_factory=Estimation)
    plan_clock: PlanClock = dc.field(default_factory=PlanClock)
    edge_stop: EdgeStop = dc.field(default_factory=EdgeStop)


@dc.dataclass
class Supervisor:
    """The supervisor (``grinding.systems.safety.supervisor``): the sustained sensor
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
    ft_channel_frozen_samples: int = 250
    """This many F/T readings in a row in which one component repeats, bit for bit, while
    the encoders show the arm moving, trip (one stuck channel, the others live); 0 turns the
    check off. Only components with noise are watched: a noiseless one may hold a value
    exactly (the torque about the disc's axis of a tool balanced on it). The loader
    requires the count at which one healthy component of the scenario's
    ``sensors.force_torque`` repeats with probability below 1e-9 per sample: 226 for the
    realistic ATI Mini45 (each component repeats with probability 0.912)."""
    encoder_frozen_samples: int = 10
    """This many encoder readings in a row, each bit for bit the one before (or non-finite)
    while the reading's own velocity or the plan says the joints move, or in which one
    joint's [q_j; v_j] repeats while its own velocity is not zero, trip. A healthy encoder
    never repeats then (velocity noise, or a continuous v), so any count above 1 shows a
    freeze; 10 samples (10 ms) bound the stale-state spell: at the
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
    """The safety layer: the ForceLimiter on the force axis and the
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
    """The controller and the robot talking LCM (``grinding robot``,
    ``grinding control``, ``build_diagram(..., lcm=URL)``). Each watchdog counts on its own
    side's clock (simulated time: the robot's, which both keep in real time at
    ``real_time_rate``) and latches: once tripped it holds until the process is
    restarted."""

    real_time_rate: float = 1.0
    """Simulated seconds per wall-clock second that ``grinding robot`` and ``grinding
    control`` keep (without ``--lockstep``): 1 is real time; below 1 a slower clock that
    both obey, for a machine on which the simulated robot (its plant, sensors and driver)
    cannot step in real time. Give both sides the same scenario."""

    command_timeout_s: float = 0.01
    """s: the robot's watchdog. When the newest valid command answers a status sampled this
    long ago or more, the driver's safe stop takes over: gravity compensation and joint
    damping (``hold_time_constant_s``), no position stiffness, so a tool pressed on the wall
    goes limp instead of holding its push."""
    status_timeout_s: float = 0.005
    """s: the controller's watchdog. A sensor channel whose newest sample is older than
    this beyond the age its rate gives it (the arm status older than 5 ms, the 100 Hz
    ranges older than 15 ms), a gap in a channel's sequence numbers, a value not usable (not
    finite, or a range past ``sensors.radars.max_range``; +inf is a valid no return) or
    controller torques not finite, and the controller's torques give way to the damped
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
