"""Test rigs shared by several test files."""

import contextlib
import functools
import io
import warnings

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from grinding.analysis.bounds import BOUNDS
from grinding.cli import main
from grinding.model.robot import TCP_FRAME, make_arm_model
from grinding.plant.world import build_world, world_plant
from grinding.systems.paper.arm_model import ArmModel


def add_held_arm(builder, scenario, disc_torque=0.0):
    """The world of ``scenario`` with the arm held at ``arm.q0`` by Drake's inverse
    dynamics controller (stiff PD on the model) and a constant disc torque (N m).
    Returns the world Diagram; the caller sets q0 in the context after Build."""
    world = builder.AddSystem(build_world(scenario))
    hold = builder.AddSystem(InverseDynamicsController(
        make_arm_model(), [400.0] * 6, [0.0] * 6, [40.0] * 6, False))
    builder.Connect(world.GetOutputPort("measured_state"), hold.get_input_port_estimated_state())
    target = builder.AddSystem(ConstantVectorSource(np.r_[scenario.arm.q0, np.zeros(6)]))
    builder.Connect(target.get_output_port(), hold.get_input_port_desired_state())
    builder.Connect(hold.get_output_port_control(), world.GetInputPort("actuation"))
    torque = builder.AddSystem(ConstantVectorSource([disc_torque]))
    builder.Connect(torque.get_output_port(), world.GetInputPort("disc_torque"))
    return world


def held_logs(scenario, ports, end):
    """The arm held at ``arm.q0`` (``add_held_arm``) simulated to ``end`` (s), the world's
    output ``ports`` logged at 1 kHz: (t (s), {port: samples x size}, world, world context)."""
    builder = DiagramBuilder()
    world = add_held_arm(builder, scenario)
    logs = {name: LogVectorOutput(world.GetOutputPort(name), builder, 1e-3) for name in ports}
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant = world_plant(world)
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), scenario.arm.q0)
    Simulator(diagram, context).AdvanceTo(end)
    data = {name: log.FindLog(context).data().T for name, log in logs.items()}
    t = logs[ports[0]].FindLog(context).sample_times()
    return t, data, world, world.GetMyContextFromRoot(context)

def with_arm_model(block, model=None, roles=None):
    """A Diagram of ``block`` fed by an ArmModel of ``model`` (default: a new
    ``make_arm_model()``) with the wrist ``roles`` (default: at q = 0): its
    ``measured_state`` input takes the encoders' [q; v], as the block's own did before the
    model was shared; every other input and output of ``block`` is exported under its
    name."""
    builder = DiagramBuilder()
    arm = builder.AddNamedSystem("arm_model", ArmModel(model or make_arm_model(), roles))
    builder.AddNamedSystem(block.get_name() or "block", block)
    builder.Connect(arm.GetOutputPort("arm_state"), block.GetInputPort("arm_state"))
    builder.ExportInput(arm.GetInputPort("measured_state"), "measured_state")
    for i in range(block.num_input_ports()):
        port = block.get_input_port(i)
        if port.get_name() != "arm_state":
            builder.ExportInput(port, port.get_name())
    for i in range(block.num_output_ports()):
        builder.ExportOutput(block.get_output_port(i), block.get_output_port(i).get_name())
    return builder.Build()


@functools.cache
def _arm_model():
    return ArmModel(make_arm_model())


def arm_state(q, v=np.zeros(6)):
    """The controller's ArmState (``grinding.systems.paper.arm_model``) at joint positions ``q``
    (rad) and velocities ``v`` (rad/s), joints 1-6, as the ArmModel block computes it."""
    return _arm_model().evaluate(np.asarray(q, float), np.asarray(v, float))


def fix_arm_state(system, context, q, v=np.zeros(6)):
    """Fixes ``system``'s ``arm_state`` input at the model's state for (q, v)."""
    system.GetInputPort("arm_state").FixValue(context, AbstractValue.Make(arm_state(q, v)))


class PushAtTcp(LeafSystem):
    """tau = g(q) + J_tcp^T W - K_d v: the tcp pushes with F along +x of W, held level and
    in place along y and z by a stiff task-space spring (a pressing rig), W at the tcp."""

    def __init__(self, model, force):
        super().__init__()
        self._model, self._force = model, force
        self._yz = np.array([0.0, 1.2])
        self._context = model.CreateDefaultContext()  # test scaffolding only
        self.DeclareVectorInputPort("state", 12)
        self.DeclareVectorOutputPort("tau", 6, self._calc)

    def _calc(self, context, output):
        m, c = self._model, self._context
        x = self.get_input_port(0).Eval(context)
        m.SetPositionsAndVelocities(c, x)
        J = m.CalcJacobianSpatialVelocity(c, JacobianWrtVariable.kV, m.GetFrameByName(TCP_FRAME),
                                          [0, 0, 0], m.world_frame(), m.world_frame())
        X_WT = m.GetFrameByName(TCP_FRAME).CalcPoseInWorld(c)
        R = X_WT.rotation().matrix()
        tilt = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
        V = J @ x[6:]
        lateral = np.r_[0.0, self._yz - X_WT.translation()[1:]]
        wrench = np.r_[-200.0 * tilt - 10.0 * V[:3],
                       self._force * np.r_[1.0, 0, 0] + 5e3 * lateral - 200.0 * np.r_[0, V[4:]]]
        output.SetFromVector(-m.CalcGravityGeneralizedForces(c) + J.T @ wrench - 5.0 * x[6:])


def pressed_world(scenario, force, end_time):
    """The world of ``scenario`` with its disc pushed along +x of W by ``force`` (N)
    (``PushAtTcp``), simulated to ``end_time`` (s); returns (simulator, world, context of
    the world) for the caller to read or advance further."""
    builder = DiagramBuilder()
    world = builder.AddSystem(build_world(scenario))
    push = builder.AddSystem(PushAtTcp(make_arm_model(), force))
    builder.Connect(world.GetOutputPort("arm_state"), push.get_input_port(0))
    builder.Connect(push.get_output_port(0), world.GetInputPort("actuation"))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant = world_plant(world)
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), scenario.arm.q0)
    world_context = world.GetMyMutableContextFromRoot(context)
    world.GetInputPort("disc_torque").FixValue(world_context, [0.0])
    simulator = Simulator(diagram, context)
    simulator.AdvanceTo(end_time)
    return simulator, world, world_context


def tool_weight_S(world, world_context):
    """The tool's weight as the F/T reads it, [p_SoScm x m g_S; m g_S], from the plant's own
    tool body (mass, centre of mass) and its pose."""
    plant = world_plant(world)
    tool = plant.GetBodyByName("tool")
    R_WS = tool.EvalPoseInWorld(world.GetSubsystemContext(plant, world_context)).rotation()
    m, p = tool.default_mass(), tool.default_com()
    g_S = R_WS.inverse().matrix() @ plant.gravity_field().gravity_vector()
    return np.r_[np.cross(p, m * g_S), m * g_S]


def cli(argv):
    """(exit code, stdout, stderr) of ``grinding argv``, in-process. A warning (numpy's
    overflow, say) would be one more line on a user's terminal: it counts as stderr."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), \
            warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        code = main(argv)
    shown = "".join(f"{w.category.__name__}: {w.message}\n" for w in caught)
    return code, out.getvalue(), shown + err.getvalue()




def assert_papers_bounds(metrics: dict) -> None:
    """Every metric of ``metrics`` (metrics.json's) within its bound
    (``grinding.analysis.bounds.BOUNDS``: the paper's and the project's targets)."""
    for name, (bound, source) in BOUNDS.items():
        assert metrics[name] <= bound, f"{name} = {metrics[name]} > {bound} ({source})"
