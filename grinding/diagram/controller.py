"""The controller of the paper's Fig. 2 and Fig. 3 as one Diagram, from its operating point.

``build_controller`` adds the blocks of ``grinding.systems`` in steps (the arm's model and
the estimators, the motion, the force axis, the wrist, the safety layer, the supervisor),
wires them by name (``SENSING``, ``LOOPS``, the supervisor's ``COMMAND``) into a Diagram
named ``controller`` that reads only the sensors (``measured_state``, ``wrench``, ``ranges``)
and writes ``actuation`` (and ``drive_stop``: the supervisor asking the drives for their own
safe stop); its signals for logging leave it as the ``telemetry`` ports
(``grinding.diagram.telemetry``). Every gain comes from the operating point
(``grinding.model.operating_point``); the design notes (docs/design-notes.md) derive
each.
Any block can be replaced by the user's own, by its name
(``replace={"force_control_loop": MyForceLaw(...)}``), if its ports are the block's
(``grinding.diagram.replacement``).
"""

import math

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (ConstantVectorSource, Demultiplexer, MatrixGain,
                                        Multiplexer)

from grinding.diagram.replacement import adder
from grinding.diagram.telemetry import add_telemetry
from grinding.diagram.wiring import open_wiring
from grinding.model.gains import gains_from_bandwidth
from grinding.model.operating_point import OperatingPoint, as_operating_point
from grinding.planning import raster, scan
from grinding.planning.height_map import Grid
from grinding.planning.surface_raster import edge_overhang
from grinding.plant.removal_map import preston_coefficient
from grinding.systems.estimation.centre_of_pressure import CentreOfPressure
from grinding.systems.estimation.joint_state_observer import JointStateObserver
from grinding.systems.estimation.normal_force_estimator import NormalForceEstimator
from grinding.systems.estimation.surface_map import SurfaceMap
from grinding.systems.estimation.wall_estimator import MIN_RANGE, WallEstimator
from grinding.systems.estimation.wrench_filter import WrenchFilter
from grinding.systems.paper.arm_model import ArmModel
from grinding.systems.paper.force_loop import ForceLoop
from grinding.systems.paper.hybrid_force_position_law import HybridForcePositionLaw
from grinding.systems.paper.orientation_command import OrientationCommand
from grinding.systems.paper.position_loop import PositionLoop
from grinding.systems.paper.selection_blender import SelectionBlender
from grinding.systems.paper.tool_kinematics import ToolKinematics
from grinding.systems.paper.trajectory_source import TrajectorySource
from grinding.systems.paper.wrist_admittance import WristAdmittance
from grinding.systems.planning.edge_stop import EdgeStop
from grinding.systems.planning.force_schedule import ForceSchedule
from grinding.systems.planning.plan_clock import PlanClock
from grinding.systems.planning.removal_estimate import RemovalEstimate
from grinding.systems.planning.surface_planner import SurfacePlanner
from grinding.systems.safety.force_limiter import ForceLimiter
from grinding.systems.safety.ft_tare import FtTare
from grinding.systems.safety.joint_limit_guard import JointLimitGuard
from grinding.systems.safety.sensor_gate import SensorGate
from grinding.systems.safety.supervisor import COMMAND, COMMAND_SIZES, Supervisor, safe_switch

ARM_STATE_READERS = ("direct_kinematics", "edge_stop", "hybrid_force_position_law",
                     "orientation_command", "wrist_admittance", "joint_limit_guard", "ft_tare",
                     "supervisor", "joint_state_observer", "radar_orientation",
                     "normal_force_estimator")
"""The blocks that read the arm's model at the estimated joint state (``ArmModel``)."""
SENSING = (
    ("joint_state_observer.state_estimate", "arm_model.measured_state"),
    *(("arm_model.arm_state", f"{reader}.arm_state") for reader in ARM_STATE_READERS),
    ("ft_tare.wrench_tared", "wrench_switch.healthy"),
    *(("wrench_switch.value", reader) for reader in (
        "wrench_filter.wrench", "normal_force_from_ft.u0", "joint_state_observer.wrench",
        "normal_force_estimator.wrench")),
)
"""(source, destination) "system.port": the encoders through the observer to the arm's
model and its readers; the tared wrench through the supervisor's switch (zeros on an F/T
trip) to every block that reads it. Not to be opened (``open_wiring``)."""
LOOPS = (
    ("wrench_filter.wrench_filtered", "wrist_admittance.wrench"),
    ("radar_orientation.d_wall", "ft_tare.d_wall"),
    ("force_control_loop.t_impact", "supervisor.t_impact"),
    ("direct_kinematics.p_tcp", "position_control_loop.p_measured"),
    ("direct_kinematics.v_tcp", "position_control_loop.v_measured"),
    ("radar_orientation.d_wall", "selection_blender.d_wall"),
    ("radar_orientation.valid", "selection_blender.radars_valid"),
    ("selection_blender.pause", "plan_clock.blind"),
    ("trajectory_generator.stage", "plan_clock.stage"),
    ("trajectory_generator.dr_d", "plan_clock.dr_d"),
    ("direct_kinematics.x_tool", "plan_clock.x_tool"),
    ("normal_force_estimator.f_normal", "plan_clock.normal_force"),
    ("force_control_loop.f_d", "plan_clock.f_d"),
    ("force_schedule.f_task", "plan_clock.f_task"),
    ("force_schedule.f_task", "force_control_loop.f_task"),
    ("trajectory_generator.r_d", "force_schedule.r_d"),
    ("force_control_loop.t_impact", "plan_clock.t_impact"),
    ("plan_clock.pause", "trajectory_generator.pause"),
    ("plan_clock.hold", "trajectory_generator.hold"),
    ("plan_clock.blind_hold", "supervisor.blind_hold"),
    ("plan_clock.blind_hold", "selection_blender.blind_hold"),
    ("trajectory_generator.r_d", "edge_stop.r_d"),
    ("trajectory_generator.dr_d", "edge_stop.dr_d"),
    ("trajectory_generator.ddr_d", "edge_stop.ddr_d"),
    ("force_control_loop.t_impact", "edge_stop.t_impact"),
    ("normal_force_estimator.f_normal", "selection_blender.normal_force_measured"),
    ("normal_force_estimator.f_normal", "force_control_loop.normal_force_measured"),
    ("normal_force_from_ft.y0", "force_limiter.normal_force_measured"),
    ("normal_force_from_ft.y0", "force_control_loop.normal_force_reading"),
    ("selection_blender.s_f", "force_control_loop.s_f"),
    ("selection_blender.wall_seen", "force_control_loop.wall_seen"),
    ("wrench_filter.wrench_filtered", "centre_of_pressure.wrench"),
    ("centre_of_pressure.cop_offset", "force_control_loop.cop_offset"),
    ("position_control_loop.alpha_v", "hybrid_force_position_law.alpha_v"),
    ("force_control_loop.f_cmd", "force_limiter.f_cmd"),
    ("radar_orientation.theta", "orientation_command.theta"),
    ("trajectory_generator.normal_ref", "orientation_command.normal_ref"),
    ("radar_orientation.feature", "orientation_command.feature"),
    ("radar_orientation.normal", "normal_force_estimator.normal"),
    ("radar_orientation.valid", "orientation_command.valid"),
    ("orientation_command.q_cmd", "wrist_admittance.q_cmd"),
    ("hybrid_force_position_law.tau", "joint_torques.u0"),
    ("wrist_admittance.tau", "joint_torques.u1"),
    ("joint_torques.y0", "joint_limit_guard.tau"),
    ("joint_limit_guard.tau", "joint_state_observer.tau"),
)
"""(source, destination) "system.port": the loops of Fig. 2 and Fig. 3 and the plan's clock
(any may be left open, ``open_signals``)."""
MAP_LOOPS = (
    ("arm_model.arm_state", "surface_map.arm_state"),
    ("normal_force_estimator.f_normal", "surface_map.normal_force"),
    ("normal_force_estimator.stiffness", "surface_map.stiffness"),
    ("radar_orientation.misfit", "surface_map.misfit"),
    ("surface_map.height_map", "surface_planner.height_map"),
    ("trajectory_generator.stage", "surface_planner.stage"),
    ("surface_planner.plan", "trajectory_generator.plan"),
    ("surface_planner.plan", "force_schedule.plan"),
    ("normal_force_estimator.f_normal", "removal_estimate.normal_force"),
    ("arm_model.arm_state", "removal_estimate.arm_state"),
    ("surface_map.height_map", "removal_estimate.height_map"),
    ("removal_estimate.depth", "surface_planner.depth"),
)
"""With an area planned on the map (``task.planner``: map): the surface map from the radars
and the contact, the planner on it once the scan is over, its plan to the trajectory; the
removal estimate from the force, the encoders and the map, the re-passes planned on it."""
MAP_CELL = 0.01
"""m: the height map's cells: the disc's footprint (r 90 mm) spans 18 of them, a 0.3 m
wave 30."""
COMMAND_SOURCES = ("edge_stop",) * 3 + ("force_limiter", "selection_blender",
                                                   "selection_blender")
COMMAND_READERS = ("position_control_loop",) * 3 + ("hybrid_force_position_law",) * 3
"""Who writes and who reads each part of ``COMMAND``, through the supervisor's switch."""
INPUTS = {"measured_state": "joint_state_observer", "wrench": "ft_tare",
          "ranges": "radar_orientation"}
"""The controller's inputs (the sensors) and the block that reads each; the supervisor
reads them too. Each comes in through the SensorGate (``add_safety``): every reader sees
the gated reading."""
RANGE_READERS = ("edge_stop",)
"""Blocks besides ``INPUTS``' own that read the radars' ``ranges``."""
OUTPUTS = {"actuation": "joint_limit_guard.tau", "joint_guard_active": "joint_limit_guard.active",
           "drive_stop": "supervisor.drive_stop"}

RIM_COP = 3 * math.pi / 16
"""The centre of pressure, in disc radii, beyond which the disc bears on its rim (the force
ramp then waits, ForceLoop): a flat disc pressed tilted on a flat wall, its pressure growing
linearly from a chord to the rim, has its centre of pressure at 3 pi R / 16 when the chord
is the diameter; further out, less than half the face bears."""


def mapped(op: OperatingPoint) -> bool:
    """Whether the task's area is planned on the surface map (scan, then plan)."""
    return op.scenario.task.area is not None and op.scenario.task.planner == "map"


def radar_uv(op: OperatingPoint) -> np.ndarray:
    """m (4 x 2): the radars' origins from the tcp along and across the task's area, with the
    tool as it starts."""
    o_T = np.c_[np.full(4, -op.radar_setback), op.radar_yz]
    return o_T @ op.start.R_WT.T @ np.column_stack(raster.axes(op.scenario.task.area))


def make_trajectory(op_or_scenario) -> TrajectorySource:
    """The task's path from the tcp's start: its waypoints, the raster of its area on the
    nominal plane, or the scan of its area that the plan made on the map continues."""
    op = as_operating_point(op_or_scenario)
    s = op.scenario
    task, period = s.task, s.controller.control_period
    if mapped(op):
        waypoints = scan.scan_path(task, op.p_start, radar_uv(op), op.disc_radius)
        speeds = [task.v_max] + [task.scan_speed] * (len(waypoints) - 2)
        return TrajectorySource(waypoints, speeds, task.a_max, task.j_max,
                                control_period_s=period, accepts_plan=True,
                                normal_lead_s=1.0 / s.controller.wrist.orientation_gain)
    waypoints, dwell_s = raster.path(task, op.p_start)
    return TrajectorySource(waypoints, task.v_max, task.a_max, task.j_max, dwell_s=dwell_s,
                            control_period_s=period)


def map_grid(op: OperatingPoint) -> Grid:
    """The height map's grid: the task's area and, all round, the passes' overlap and a
    disc's radius (every point under the disc on a pass), in ``MAP_CELL`` cells."""
    task = op.scenario.task
    return Grid.around(task.area, raster.normal(task.area, op.p_start), MAP_CELL,
                       margin=task.overlap + op.disc_radius + 2 * MAP_CELL)


def build_controller(op_or_scenario, *, open_signals=(),
                     replace: dict | None = None) -> Diagram:
    """The hybrid controller (Fig. 2) and the wrist admittance (Fig. 3), as one Diagram, for
    an operating point (or a scenario's, checked: ``operating_point``): its model, its
    wrist's roles and the gains derived at the start. ``replace`` maps block names (the
    subsystems' names: ``force_control_loop``, ``wrist_admittance``, ...) to the user's own
    systems, wired in their place; each must have the block's input ports and output ports,
    by name and size (``check_replacement``). ValueError names an unknown block or a port
    that differs. The connections from the outputs named in ``open_signals`` are left open
    (``open_wiring``)."""
    op = as_operating_point(op_or_scenario)
    builder = DiagramBuilder()
    add = adder(builder, replace)
    for step in (add_estimators, add_motion, add_force_axis, add_wrist, add_safety,
                 add_supervisor):
        step(builder, op, add)
    connect, check = open_wiring(builder, open_signals)
    wire(builder, builder.Connect, SENSING)
    wire(builder, connect, LOOPS + (MAP_LOOPS if mapped(op) else ()))
    wire_command(builder, connect)
    for name, reader in INPUTS.items():
        builder.ExportInput(port(builder, f"sensor_gate.{name}", "input"), name)
        gated = port(builder, f"sensor_gate.{name}", "output")
        for destination in (reader, "supervisor"):
            builder.Connect(gated, port(builder, f"{destination}.{name}", "input"))
    for reader in RANGE_READERS + (("surface_map",) if mapped(op) else ()):
        builder.Connect(port(builder, "sensor_gate.ranges", "output"),
                        port(builder, f"{reader}.ranges", "input"))
    for name, source in OUTPUTS.items():
        builder.ExportOutput(port(builder, source, "output"), name)
    add.check_used()
    add_telemetry(builder)
    check()
    controller = builder.Build()
    controller.set_name("controller")
    return controller


def port(builder: DiagramBuilder, name: str, kind: str):
    """The ``kind`` ("input" or "output") port ``"system.port"`` of a system in ``builder``."""
    system, port_name = name.split(".")
    sub = builder.GetSubsystemByName(system)
    return sub.GetInputPort(port_name) if kind == "input" else sub.GetOutputPort(port_name)


def wire(builder: DiagramBuilder, connect, pairs) -> None:
    """``connect(source, destination)`` for each ("system.port", "system.port") of
    ``pairs``."""
    for source, destination in pairs:
        connect(port(builder, source, "output"), port(builder, destination, "input"))


def wire_command(builder: DiagramBuilder, connect) -> None:
    """The command (``COMMAND``: r_d, dr_d, ddr_d, F_cmd, S_f, S_v) from its sources into
    the supervisor's switch (``connect``: each may be left open) and out of it to its
    readers."""
    stack, parts = (builder.GetSubsystemByName(n) for n in ("command_stack", "command_parts"))
    for i, (name, source, reader) in enumerate(zip(COMMAND, COMMAND_SOURCES, COMMAND_READERS)):
        connect(port(builder, f"{source}.{name}", "output"), stack.get_input_port(i))
        builder.Connect(parts.get_output_port(i), port(builder, f"{reader}.{name}", "input"))


def add_estimators(builder: DiagramBuilder, op: OperatingPoint, add) -> None:
    """The arm's model and the estimators between the sensors and the law: the joint state
    observer, the normal force estimator (configured from the sensors' data sheets,
    ``op.noise``), the wall's surface from the radars (the paper's radar-based orientation,
    eqs. 9, 21, named ``radar_orientation``) and the F/T low-pass. ``add(name, system)``
    adds each (``adder``)."""
    s = op.scenario
    c, sensors, period = s.controller, s.sensors, s.controller.control_period
    add("arm_model", ArmModel(op.model, op.roles))
    add("joint_state_observer", JointStateObserver(
        op.model, position_resolution=sensors.encoders.position_resolution,
        velocity_noise_std=sensors.encoders.velocity_noise_std,
        acceleration_std=c.estimation.joint_acceleration_std, control_period_s=period))
    add("normal_force_estimator", NormalForceEstimator(
        force_std=op.noise.force_std, speed_std=op.noise.speed_std,
        min_gain=op.noise.filter_step, contact_force=c.contact_force_threshold,
        nominal_stiffness=op.nominal_stiffness, control_period_s=period))
    add("radar_orientation", WallEstimator(
        op.radar_setback, op.radar_yz, range_noise_std=sensors.radars.noise_std,
        curvature_max=c.wall_curvature_max, memory_s=c.estimation.wall_memory_s,
        outlier_sigmas=c.estimation.outlier_sigmas, sample_delay_s=period,
        lead_s=1.0 / c.wrist.orientation_gain, control_period_s=period,
        max_range=sensors.radars.max_range))
    add("wrench_filter", WrenchFilter(c.wrench_filter_hz, period))
    if mapped(op):
        add("surface_map", SurfaceMap(
            op.radar_setback, op.radar_yz, map_grid(op), range_noise_std=sensors.radars.noise_std,
            sample_delay_s=period, control_period_s=period,
            max_range=sensors.radars.max_range, contact_force=c.contact_force_threshold))


def add_motion(builder: DiagramBuilder, op: OperatingPoint, add) -> None:
    """The path (the trajectory generator; with an area planned on the map, the planner,
    its side passes kept on the wall seen), the plan's clock, the edge stop (the reference
    kept on the wall the radars have seen, pulled back at the task's a_max / v_max), each
    letting the disc hang over an edge as far as a pass along it needs to grind the edge's
    line to the task's target depth, the tcp's direct
    kinematics and the position loop (eq. 8, critically damped at
    ``controller.position_bandwidth``)."""
    s = op.scenario
    c, task, period = s.controller, s.task, s.controller.control_period
    add("trajectory_generator", make_trajectory(op))
    add("plan_clock", PlanClock(c.plan_clock.band, c.plan_clock.settle_s,
                                c.plan_clock.max_wait_s, control_period_s=period))
    add("force_schedule", ForceSchedule(task, planned=mapped(op), control_period_s=period))
    R, d = op.disc_radius, s.disturbance
    preston_k = preston_coefficient(task.force, task.v_max, d.omega_0, R, d.depth_of_cut)
    overhang = edge_overhang(task.target_depth, force=task.force, radius=R, omega=d.omega_0,
                             feed=task.v_max, preston_k=preston_k)
    if mapped(op):
        process = dict(radius=R, stiffness=op.nominal_stiffness / (np.pi * R**2),
                       omega=d.omega_0, preston_k=preston_k)
        add("surface_planner", SurfacePlanner(
            task, map_grid(op), **process, radar_uv=radar_uv(op),
            stand_off=float(raster.normal(task.area, op.p_start)
                            @ (np.asarray(task.area.origin) - op.p_start)),
            overhang=overhang, control_period_s=period))
        add("removal_estimate", RemovalEstimate(
            map_grid(op), **process, contact_force=c.contact_force_threshold))
    add("edge_stop", EdgeStop(
        op.radar_setback, op.radar_yz, R,
        dark_s=c.edge_stop.dark_samples * s.sensors.radars.sample_period,
        bandwidth=task.a_max / task.v_max, control_period_s=period,
        max_range=s.sensors.radars.max_range, overhang=overhang))
    add("direct_kinematics", ToolKinematics())
    K_Pr, K_Dr = gains_from_bandwidth(op.scenario.controller.position_bandwidth)
    add("position_control_loop", PositionLoop(K_Pr, K_Dr))


def add_force_axis(builder: DiagramBuilder, op: OperatingPoint, add) -> None:
    """The force axis: the smooth transition (eqs. 10-13) between the blender's distances,
    the force loop (eqs. 7, 14), the hybrid law (eqs. 1-6) with the normal damping K_Dn,
    and the reading's normal force for the safety layer (the wall pushes along -x_S, the
    disc axis: the sensor itself, no model between it and the reflex); the centre of
    pressure from the filtered wrench tells the force loop whether the disc is seated."""
    s = op.scenario
    c, task, period = s.controller, s.task, s.controller.control_period
    add("normal_force_from_ft", MatrixGain(np.array([[0, 0, 0, -1.0, 0, 0]])))
    add("centre_of_pressure", CentreOfPressure(op.model))
    add("selection_blender", SelectionBlender(
        d_initial=op.d_initial, d_final=op.d_final, s_f_final=c.s_f_final, mode=c.transition,
        force_threshold=c.contact_force_threshold, control_period_s=period))
    add("force_control_loop", ForceLoop(
        f_final=task.force, ramp_duration_s=task.force_ramp_s, K_PF=c.K_PF, f_0=c.seek_force,
        K_IF=c.K_IF, integral_limit=0.5 * task.force / max(c.K_IF, 1e-9),
        force_threshold=c.contact_force_threshold, control_period_s=period,
        ramp_lead=c.ramp_lead or np.inf, integral_cop_max=c.integral_cop_max or np.inf,
        rim_cop=RIM_COP * op.disc_radius))
    add("hybrid_force_position_law", HybridForcePositionLaw(
        op.model, K_Dn=op.K_Dn, control_period_s=period))


def add_wrist(builder: DiagramBuilder, op: OperatingPoint, add) -> None:
    """The wrist: the radar orientation command (Section II-E) and the admittance (eqs.
    15-20) with the gains of eq. (18) per joint (``op.wrist_gains``); the joint torques of
    the law (joints 1-3) and the wrist (4-6) stacked."""
    c = op.scenario.controller
    w, period = c.wrist, c.control_period
    add("orientation_command", OrientationCommand(
        op.model, gain=w.orientation_gain, max_rate=w.orientation_max_rate,
        control_period_s=period, roles=op.roles))
    M_i, D_i, K_i = op.wrist_gains
    add("wrist_admittance", WristAdmittance(
        op.model, M_i=M_i, D_i=D_i, K_i=K_i, K_p=w.omega_pd**2, K_d=2 * w.omega_pd,
        K_reac=w.K_reac, control_period_s=period, roles=op.roles))
    add("joint_torques", Multiplexer([3, 3]))


def add_safety(builder: DiagramBuilder, op: OperatingPoint, add) -> None:
    """The safety layer: the ForceLimiter between the force loop and the hybrid law (the
    reflex recovers at the force ramp's rate, eq. 14), the JointLimitGuard between the
    joint torques and ``actuation``, the F/T tare (the offset averaged in free space,
    the radars farther than D_final) and the SensorGate in front of every sensor's reader
    (the encoders' velocity bounded by half a turn per period, pi / h)."""
    s = op.scenario
    safety, task, period = s.safety, s.task, s.controller.control_period
    add("force_limiter", ForceLimiter(
        f_limit=op.force_limit, margin=op.force_margin, K_r=safety.reflex_gain,
        K_ri=safety.reflex_integral_gain, recovery_rate=task.force / task.force_ramp_s,
        max_pull=task.force, control_period_s=period))
    add("joint_limit_guard", JointLimitGuard(
        op.model, position_margin=safety.position_margin,
        velocity_fraction=safety.velocity_fraction, control_period_s=period,
        position_limits=safety.joint_position_limits or None))
    add("sensor_gate", SensorGate(
        op.model.num_positions(), position_range=s.sensors.encoders.position_range,
        velocity_range=math.pi / period, wrench_range=s.sensors.force_torque.range,
        min_range=MIN_RANGE, max_range=s.sensors.radars.max_range))
    add("ft_tare", FtTare(op.model, d_far=op.d_final, tare_s=s.controller.ft_tare_s,
                          control_period_s=period,
                          contact_force_N=s.controller.contact_force_threshold))


def add_supervisor(builder: DiagramBuilder, op: OperatingPoint, add) -> None:
    """The Supervisor and the switches it selects with: ``wrench_switch`` (6, zeros on an
    F/T trip), ``command_switch`` between ``command_stack`` (a Multiplexer of COMMAND) and
    ``command_parts`` (a Demultiplexer of it); ``build_controller`` wires their healthy
    sides and the supervisor's inputs but ``command``. Radars dark in contact trip after
    ``op.radars_dark_s``."""
    s = op.scenario
    v, task = s.safety.supervisor, s.task
    supervisor = add("supervisor", Supervisor(
        control_period_s=s.controller.control_period, ft_timeout_s=v.ft_timeout_s,
        ft_frozen_samples=v.ft_frozen_samples, encoder_frozen_samples=v.encoder_frozen_samples,
        radars_dark_s=op.radars_dark_s, release_rate=v.release_rate, backoff=v.backoff,
        v_max=task.v_max, a_max=task.a_max, j_max=task.j_max,
        ft_channel_frozen_samples=v.ft_channel_frozen_samples,
        ft_channels=np.asarray(s.sensors.force_torque.noise_std) > 0))
    S = {name: builder.AddNamedSystem(f"{name}_switch", safe_switch(size))
         for name, size in (("wrench", 6), ("command", sum(COMMAND_SIZES)))}
    stack = builder.AddNamedSystem("command_stack", Multiplexer(list(COMMAND_SIZES)))
    parts = builder.AddNamedSystem("command_parts", Demultiplexer(list(COMMAND_SIZES)))
    zeros = builder.AddNamedSystem("no_wrench", ConstantVectorSource(np.zeros(6)))
    connect = builder.Connect
    connect(zeros.get_output_port(), S["wrench"].GetInputPort("safe"))
    connect(stack.get_output_port(), S["command"].GetInputPort("healthy"))
    connect(stack.get_output_port(), supervisor.GetInputPort("command"))
    connect(supervisor.GetOutputPort("command"), S["command"].GetInputPort("safe"))
    connect(S["command"].get_output_port(), parts.get_input_port())
    for name in ("wrench", "command"):
        connect(supervisor.GetOutputPort(f"{name}_select"),
                S[name].get_port_selector_input_port())
