"""What a run logs: the controller's signals (``MONITORED``), leaving it as its telemetry
ports, and one logger of them beside the world's ground truth (``add_logger``, ``read_log``)."""

from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, Multiplexer, VectorLogSink, ZeroOrderHold

MONITORED = {
    # name: (subsystem, output port)
    "r_d": ("edge_stop", "r_d"),
    "dr_d": ("edge_stop", "dr_d"),
    "p_tcp": ("direct_kinematics", "p_tcp"),
    "v_tcp": ("direct_kinematics", "v_tcp"),
    "x_tool": ("direct_kinematics", "x_tool"),
    "s_f": ("selection_blender", "s_f"),
    "pause": ("selection_blender", "pause"),
    "hold": ("plan_clock", "hold"),
    "path_end": ("trajectory_generator", "path_end"),
    "stage": ("trajectory_generator", "stage"),
    "normal_ref": ("trajectory_generator", "normal_ref"),
    "f_d": ("force_control_loop", "f_d"),
    "f_cmd": ("force_control_loop", "f_cmd"),
    "t_impact": ("force_control_loop", "t_impact"),
    "f_measured": ("normal_force_from_ft", None),
    "f_estimate": ("normal_force_estimator", "f_normal"),
    "contact_stiffness": ("normal_force_estimator", "stiffness"),
    "d_wall": ("radar_orientation", "d_wall"),
    "theta": ("radar_orientation", "theta"),
    "q_cmd": ("orientation_command", "q_cmd"),
    "q_ref": ("wrist_admittance", "q_ref"),
    "tau_reac": ("wrist_admittance", "tau_reac"),
    "force_limiter_active": ("force_limiter", "active"),
    "loop_command": ("command_switch", None),
    "safe_stop": ("supervisor", "status"),
    "ft_tare": ("ft_tare", "tare"),
}
"""Controller signals logged, by name."""
AT_UPDATE = ("f_measured", "f_estimate", "contact_stiffness", "s_f", "pause", "f_cmd",
             "force_limiter_active", "loop_command")
"""Of MONITORED, the outputs fed through by a block whose state changes at the update:
logged as the blocks read them at the update (``build_diagram`` samples them there), since
evaluated afterwards they would mix the new state with the old reading and cost a second
evaluation. The others are state or follow the plant's state, logged when published."""


def telemetry_groups() -> dict:
    """The controller's telemetry ports and the MONITORED signals each stacks, in order."""
    return {"telemetry": [n for n in MONITORED if n not in AT_UPDATE],
            "telemetry_at_update": list(AT_UPDATE)}


def layout(sizes: dict) -> dict:
    """name -> slice of a vector that stacks signals of ``sizes`` (name -> size) in order."""
    slices, start = {}, 0
    for name, size in sizes.items():
        slices[name] = slice(start, start + size)
        start += size
    return slices


def add_telemetry(builder: DiagramBuilder) -> None:
    """Stacks the MONITORED signals of the controller's blocks in ``builder`` into its
    ``telemetry`` and ``telemetry_at_update`` outputs (``telemetry_groups``)."""
    for group, names in telemetry_groups().items():
        ports = [monitored_port(builder.GetSubsystemByName, name) for name in names]
        stack = builder.AddNamedSystem(group, Multiplexer([port.size() for port in ports]))
        for i, port in enumerate(ports):
            builder.Connect(port, stack.get_input_port(i))
        builder.ExportOutput(stack.get_output_port(), group)


WORLD_LOGGED = ("arm_state", "contact_truth", "f_norm")
"""The world's ground truth logged beside the controller's telemetry."""


def add_logger(builder: DiagramBuilder, ports: dict, period: float, controller=None):
    """One logger, every ``period`` s, of the output ports ``ports`` (name -> port), stacked
    by a (C++) Multiplexer; with ``controller``, its telemetry first: the MONITORED signals,
    those of AT_UPDATE through a ZeroOrderHold sampling them at the controller's update,
    where its blocks read them (logged at t_k+1 beside the world that update saw: the plant
    steps first). Returns (the logger, name -> slice of its vector); ``read_log`` reads it."""
    groups = telemetry_groups() if controller is not None else {}
    logged, sizes = {}, {}
    for group, names in groups.items():
        port = controller.GetOutputPort(group)
        if group == "telemetry_at_update":
            sample = builder.AddNamedSystem(f"{group}_sample",
                                            ZeroOrderHold(period, port.size()))
            builder.Connect(port, sample.get_input_port())
            port = sample.get_output_port()
        logged[group] = port
        sizes.update((name, monitored_port(controller.GetSubsystemByName, name).size())
                     for name in names)
    twice = sorted(set(sizes) & set(ports))
    if twice:
        raise ValueError(f"add_logger: {twice} logged twice (the layout would shift)")
    logged.update(ports)
    sizes.update((name, port.size()) for name, port in ports.items())
    stack = builder.AddNamedSystem("logged_signals", Multiplexer(
        [port.size() for port in logged.values()]))
    for i, port in enumerate(logged.values()):
        builder.Connect(port, stack.get_input_port(i))
    logger = LogVectorOutput(stack.get_output_port(), builder, period)
    logger.set_name("logger")
    return logger, layout(sizes)


def read_log(logger: VectorLogSink, signals: dict, context) -> tuple:
    """(t (s), {name: (samples x size) array}) of ``add_logger``'s logger in ``context``
    (the diagram's), without the first sample, t = 0, which precedes the first control
    update (no telemetry yet)."""
    log = logger.FindLog(context)
    data = log.data()[:, 1:]
    return (log.sample_times()[1:].copy(),
            {name: data[part].T.copy() for name, part in signals.items()})


def monitored_port(subsystem_by_name, name: str):
    """The output port MONITORED names ``name``, of the subsystem ``subsystem_by_name``
    (a builder's or a diagram's ``GetSubsystemByName``) gives."""
    system, port = MONITORED[name]
    sub = subsystem_by_name(system)
    return sub.get_output_port() if port is None else sub.GetOutputPort(port)
