"""The closed loop: the controller around the simulated world, the grinding process and one
logger (``build_diagram``), from an operating point (``grinding.model.operating_point``)."""

import dataclasses as dc

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from grinding.bridge.transport import NULL_URL
from grinding.bridge.wiring import add_bridge
from grinding.diagram.controller import build_controller
from grinding.diagram.telemetry import WORLD_LOGGED, add_logger
from grinding.diagram.wiring import open_wiring
from grinding.model.operating_point import OperatingPoint, as_operating_point
from grinding.plant.world import build_world
from grinding.systems.paper.grinding_disturbance import GrindingDisturbance
from grinding.systems.safety.drive_safe_stop import DriveSafeStop
from grinding.systems.safety.supervisor import safe_switch
from grinding.visualization import add_visualizers


@dc.dataclass
class Built:
    """A closed-loop diagram and the handles a run needs: one logger of every logged
    signal, stacked as ``signals`` says (name -> slice of the logged vector)."""

    diagram: Diagram
    world: Diagram
    controller: Diagram
    logger: VectorLogSink
    signals: dict


def make_disturbance(op: OperatingPoint) -> GrindingDisturbance:
    """The grinding torque of eqs. (22)-(24) for the scenario's process, on the tool's disc
    (its radius and width of cut) and mass, on its own random stream."""
    s = op.scenario
    d = s.disturbance
    # faults.impact_factor scales the impacts (robustness trials); 1 is the scenario's.
    return GrindingDisturbance(
        U=d.U, omega_0=d.omega_0, R2=op.disc_radius, m=op.tool_mass, d=d.depth_of_cut,
        b=2 * op.disc_radius, n=d.noise, delta=d.impact * s.faults.impact_factor,
        impact_rate=d.impact_rate, seed=op.seeds["disturbance"],
        sample_period_s=s.controller.control_period)


def add_grinding_process(builder: DiagramBuilder, op: OperatingPoint, world):
    """The grinding torque (eqs. 22-24) on ``world``'s ``disc_torque`` (0 with the
    disturbance off); returns its output port."""
    if op.scenario.disturbance.enabled:
        disturbance = builder.AddNamedSystem("grinding_disturbance", make_disturbance(op))
        for name in ("v_tool", "a_tool", "f_norm", "contact_area"):
            builder.Connect(world.GetOutputPort(name), disturbance.GetInputPort(name))
        torque = disturbance.GetOutputPort("torque")
    else:
        torque = builder.AddNamedSystem("no_disturbance", ConstantVectorSource([0.0])) \
            .get_output_port()
    builder.Connect(torque, world.GetInputPort("disc_torque"))
    return torque


def connect_controller(builder: DiagramBuilder, op: OperatingPoint, world, controller,
                       lcm: str | None = None, connect=None):
    """Wires ``controller`` to ``world`` as Drake's driver config does (ApplyDriverConfig):
    with no ``lcm`` URL or ``memq://null`` directly, by port name (through ``connect``,
    default ``builder.Connect``; ``open_wiring``'s leaves chosen connections open); with
    another (memq://) URL through the LCM bridge of ``grinding.bridge``. Returns (the port
    driving the world's ``actuation``, {name: port} of the bridge's signals to log)."""
    if lcm is None or lcm == NULL_URL:
        connect = connect or builder.Connect
        for name in ("measured_state", "wrench", "ranges"):
            connect(world.GetOutputPort(name), controller.GetInputPort(name))
        actuation = add_drive_stop(builder, op, world, controller)
        connect(actuation, world.GetInputPort("actuation"))
        return actuation, {}
    return add_bridge(builder, op, world, controller, lcm)


def add_drive_stop(builder: DiagramBuilder, op: OperatingPoint, world, controller):
    """The robot's drives between ``controller`` and ``world``: the controller's
    ``actuation`` or, when its ``drive_stop`` asks (the supervisor, on an encoder trip), the
    drives' own safe stop on their own encoders (``DriveSafeStop``; evaluated only then).
    Returns the port that drives the world's ``actuation``."""
    switch = builder.AddNamedSystem("drives", safe_switch(6))
    stop = builder.AddNamedSystem("drive_safe_stop", DriveSafeStop(
        op.model, op.scenario.bridge.hold_time_constant_s))
    builder.Connect(world.GetOutputPort("arm_state"), stop.GetInputPort("measured_state"))
    builder.Connect(controller.GetOutputPort("actuation"), switch.GetInputPort("healthy"))
    builder.Connect(stop.GetOutputPort("actuation"), switch.GetInputPort("safe"))
    builder.Connect(controller.GetOutputPort("drive_stop"), switch.get_port_selector_input_port())
    return switch.get_output_port()


def build_diagram(op_or_scenario, meshcat=None, lcm: str | None = None,
                  *, open_signals=(), replace: dict | None = None,
                  world_scenario=None) -> Built:
    """World + controller + grinding process + one logger, wired by name, for an operating
    point (or a scenario's, checked: ``operating_point``); with a
    ``pydrake.geometry.Meshcat``, also the scene and contact forces drawn in it
    (``grinding.visualization.add_visualizers``); with an ``lcm`` URL other than
    ``memq://null``, LCM between controller and world (``connect_controller``). The
    connections from the outputs named in ``open_signals`` (``"world.wrench"``, or inside
    the controller ``"force_limiter.f_cmd"``) are left open, exported as an input and an
    output of the diagram of that name (``open_wiring``; direct wiring only); ``replace``:
    the user's blocks in the controller (``build_controller``); ``world_scenario``: the
    scenario the world is built from (default the operating point's; the margins build it
    with the sensors' noise and rounding off while the controller keeps the figures it is
    configured from)."""
    op = as_operating_point(op_or_scenario)
    top = ("world.", "controller.")
    inner = [name for name in open_signals if not name.startswith(top)]
    outer = [name for name in open_signals if name.startswith(top)]
    if open_signals and lcm not in (None, NULL_URL):
        raise ValueError("open_signals: only with the controller wired directly (no lcm)")
    builder = DiagramBuilder()
    world = builder.AddNamedSystem("world", build_world(world_scenario or op.scenario))
    controller = builder.AddNamedSystem("controller", build_controller(
        op, open_signals=inner, replace=replace))
    for name in inner:
        builder.ExportInput(controller.GetInputPort(name), name)
        builder.ExportOutput(controller.GetOutputPort(name), name)
    connect, check = open_wiring(builder, outer)
    actuation, bridge_logs = connect_controller(builder, op, world, controller, lcm, connect)
    check()
    torque = add_grinding_process(builder, op, world)
    logger, signals = add_logger(builder, {
        "actuation": actuation,  # as the world receives it (over LCM: the receiver's)
        "joint_guard_active": controller.GetOutputPort("joint_guard_active"),
        **bridge_logs, "disc_torque": torque,
        **{name: world.GetOutputPort(name) for name in WORLD_LOGGED}},
        op.scenario.controller.control_period, controller)
    if meshcat is not None:
        add_visualizers(builder, world, meshcat)
    diagram = builder.Build()
    diagram.set_name("grinding")
    return Built(diagram, world, controller, logger, signals)
