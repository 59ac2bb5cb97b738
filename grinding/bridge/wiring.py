"""The bridge's two sides, wired by port name around the world and the controller.

``add_robot_side`` puts the robot driver (StatusSender, CommandReceiver, RobotWatchdog) on
the world's ports; ``add_controller_side`` puts StatusReceiver, ControllerWatchdog and
CommandSender around the controller's ``measured_state``, ``wrench``, ``ranges`` and
``actuation``, which it uses unchanged. ``grinding robot`` and ``grinding control`` build one
side each; ``add_bridge`` both in one diagram over ``memq://`` (``build_diagram``).
"""

from grinding.bridge.command_receiver import CommandReceiver
from grinding.bridge.command_sender import CommandSender
from grinding.bridge.controller_watchdog import ControllerWatchdog
from grinding.bridge.robot_watchdog import RobotWatchdog
from grinding.bridge.status_receiver import CHANNELS, StatusReceiver
from grinding.bridge.status_sender import StatusSender, samples_per
from grinding.bridge.transport import open_bus
from grinding.model.operating_point import OperatingPoint
from grinding.scenario import Scenario, ScenarioError

SENSORS = tuple(name for _, name, _ in CHANNELS)
"""The world's sensor ports, the controller's inputs of the same names."""


def periods(scenario: Scenario) -> tuple:
    """(status, wrench, ranges) sample periods, s; the first is the robot's cycle, the
    controller's period (one command per status), which the driver holds for a whole number
    of plant steps. ScenarioError (one line) unless the cycle is a whole number of
    ``plant.time_step`` and the sensors' periods are whole numbers of the cycle."""
    cycle, step = scenario.controller.control_period, scenario.plant.time_step
    steps = round(cycle / step)
    if steps < 1 or abs(steps * step - cycle) > 1e-9 * cycle:
        raise ScenarioError(
            f"controller.control_period = {cycle!r}: over LCM it is the robot's cycle, which "
            f"must be a whole number of plant.time_step = {step!r} (the driver holds each "
            "command for its cycle)")
    result = (cycle, scenario.sensors.force_torque.sample_period,
              scenario.sensors.radars.sample_period)
    for field, period in zip(("sensors.force_torque.sample_period",
                              "sensors.radars.sample_period"), result[1:]):
        try:
            samples_per(period, cycle, field)
        except ValueError as error:
            raise ScenarioError(f"{field} = {period!r}: over LCM {error.args[0]}") from None
    return result


def normal_ages(scenario: Scenario) -> tuple:
    """s: the largest age of each channel's newest sample at the controller in normal
    (lockstep) operation: the arm status 0 (it closes each cycle), the wrench its period
    less one cycle, the ranges one radar period (they go out a cycle after the radars sample,
    StatusSender)."""
    cycle, wrench_period, ranges_period = periods(scenario)
    return (0.0, wrench_period - cycle, ranges_period)


def add_robot_side(builder, op: OperatingPoint, world, bus) -> dict:
    """The robot driver on ``world``'s ports: its sensors onto ``bus`` and the commands from
    ``bus`` (or the safe stop, on the arm's model ``op.model``) into ``world``'s
    ``actuation``. Returns {log name: port}."""
    cycle, wrench_period, ranges_period = periods(op.scenario)
    b = op.scenario.bridge
    sender = builder.AddNamedSystem("status_sender", StatusSender(
        bus, cycle, wrench_period, ranges_period))
    receiver = builder.AddNamedSystem("command_receiver", CommandReceiver(bus, cycle))
    watchdog = builder.AddNamedSystem("robot_watchdog", RobotWatchdog(
        op.model, b.command_timeout_s, b.hold_time_constant_s, cycle, b.rejected_in_a_row))
    for name in SENSORS:
        builder.Connect(world.GetOutputPort(name), sender.GetInputPort(name))
    builder.Connect(world.GetOutputPort("measured_state"), watchdog.GetInputPort("measured_state"))
    for name in ("command", "command_time", "rejected_run"):
        builder.Connect(receiver.GetOutputPort(name), watchdog.GetInputPort(name))
    builder.Connect(watchdog.GetOutputPort("actuation"), world.GetInputPort("actuation"))
    builder.Connect(watchdog.GetOutputPort("actuation"), sender.GetInputPort("torque"))
    return {"actuation": watchdog.GetOutputPort("actuation"),
            "command": receiver.GetOutputPort("command"),
            "command_time": receiver.GetOutputPort("command_time"),
            "commands_rejected": receiver.GetOutputPort("rejected"),
            "robot_tripped": watchdog.GetOutputPort("tripped")}


def add_controller_side(builder, op: OperatingPoint, controller, bus) -> dict:
    """StatusReceiver -> ``controller`` -> ControllerWatchdog (its hold on ``op.model``) ->
    CommandSender on ``bus``. Returns {log name: port}."""
    scenario = op.scenario
    b, h = scenario.bridge, scenario.controller.control_period
    receiver = builder.AddNamedSystem("status_receiver", StatusReceiver(bus, h))
    watchdog = builder.AddNamedSystem("controller_watchdog", ControllerWatchdog(
        op.model, normal_ages(scenario), b.status_timeout_s,
        b.hold_time_constant_s, h, scenario.sensors.radars.max_range, b.rejected_in_a_row))
    sender = builder.AddNamedSystem("command_sender", CommandSender(bus, h))
    for name in SENSORS:
        builder.Connect(receiver.GetOutputPort(name), controller.GetInputPort(name))
        builder.Connect(receiver.GetOutputPort(name), watchdog.GetInputPort(name))
    for name in ("sample_times", "sequence_gaps", "rejected_runs"):
        builder.Connect(receiver.GetOutputPort(name), watchdog.GetInputPort(name))
    for name in ("sample_times", "sequence_numbers"):
        builder.Connect(receiver.GetOutputPort(name), sender.GetInputPort(name))
    builder.Connect(controller.GetOutputPort("actuation"), watchdog.GetInputPort("actuation"))
    builder.Connect(watchdog.GetOutputPort("actuation"), sender.GetInputPort("actuation"))
    return {"command_sent": watchdog.GetOutputPort("actuation"),
            "controller_faults": watchdog.GetOutputPort("faults"),
            "controller_tripped": watchdog.GetOutputPort("tripped"),
            "measured_state": receiver.GetOutputPort("measured_state"),
            "sample_times": receiver.GetOutputPort("sample_times"),
            "sequence_gaps": receiver.GetOutputPort("sequence_gaps"),
            "status_rejected": receiver.GetOutputPort("rejected")}


def add_bridge(builder, op: OperatingPoint, world, controller, url: str):
    """Both sides in one diagram, on one in-process bus (``url``, memq:// only: both sides
    share a Simulator, and only LCM's in-process queue hands a message over before the next
    update reads it). Returns (the port driving the world's ``actuation``, {log name: port})."""
    if not url.startswith("memq://"):
        raise ScenarioError(f"--lcm {url!r}: one process runs LCM over memq:// only; between "
                            "two processes use grinding robot and grinding control")
    bus = open_bus(url, "robot")
    logs = add_robot_side(builder, op, world, bus)
    logs.update(add_controller_side(builder, op, controller, bus))
    return logs.pop("actuation"), logs
