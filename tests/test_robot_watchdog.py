"""RobotWatchdog: the command while fresh, else the driver's damped hold, latched; the hold
is gravity compensation and damping (checked against inverse dynamics and on the plant)."""

import numpy as np
import pytest
from pydrake.multibody.tree import MultibodyForces
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from grinding.bridge.robot_watchdog import RobotWatchdog
from grinding.model.robot import make_arm_model
from grinding.plant.world import build_world, world_plant
from grinding.scenario import Scenario

T_HOLD = 0.01
LIMIT = 10  # rejected messages in a row
Q0 = np.array(Scenario().arm.q0)


def _watchdog(t, command_time, x, rejected_run=0):
    watchdog = RobotWatchdog(make_arm_model(), 0.01, T_HOLD, 1e-3, LIMIT)
    context = watchdog.CreateDefaultContext()
    context.SetTime(t)
    watchdog.GetInputPort("command").FixValue(context, np.arange(1.0, 7.0))
    watchdog.GetInputPort("command_time").FixValue(context, [command_time])
    watchdog.GetInputPort("rejected_run").FixValue(context, [rejected_run])
    watchdog.GetInputPort("measured_state").FixValue(context, x)
    return watchdog, context


def _out(watchdog, context):
    return (watchdog.GetOutputPort("actuation").Eval(context).copy(),
            watchdog.GetOutputPort("tripped").Eval(context)[0])


def _hold_by_inverse_dynamics(x):
    """g(q) - H v / T by another route: g(q) is the inverse dynamics with gravity at rest,
    H comes from CalcMassMatrixViaInverseDynamics."""
    model = make_arm_model()
    context = model.CreateDefaultContext()
    model.SetPositions(context, x[:6])
    forces = MultibodyForces(model)
    model.CalcForceElementsContribution(context, forces)  # gravity
    gravity = model.CalcInverseDynamics(context, np.zeros(6), forces)
    return gravity - model.CalcMassMatrixViaInverseDynamics(context) @ x[6:] / T_HOLD


def test_a_fresh_command_passes_unchanged():
    x = np.r_[Q0, np.zeros(6)]
    for age in (1e-3, 9e-3):
        watchdog, context = _watchdog(1.0, 1.0 - age, x)
        torque, tripped = _out(watchdog, context)
        np.testing.assert_array_equal(torque, np.arange(1.0, 7.0))
        assert tripped == 0


def test_before_the_first_command_the_arm_waits_in_the_hold():
    x = np.r_[Q0, np.zeros(6)]
    watchdog, context = _watchdog(0.0, -np.inf, x)
    torque, tripped = _out(watchdog, context)
    assert tripped == 0
    np.testing.assert_allclose(torque, _hold_by_inverse_dynamics(x), atol=1e-9)


def test_a_command_10_ms_old_trips_the_hold_for_good(caplog):
    x = np.r_[Q0, 0.1, -0.2, 0.3, 0.5, -0.4, 0.2]
    watchdog, context = _watchdog(1.010, 1.0, x)
    torque, tripped = _out(watchdog, context)
    assert tripped == 1
    np.testing.assert_allclose(torque, _hold_by_inverse_dynamics(x), rtol=1e-9, atol=1e-9)
    context.SetDiscreteState(watchdog.EvalUniquePeriodicDiscreteUpdate(context).value())
    assert "no valid command since the one answering t = 1.0000 s (10.0 ms" in caplog.text
    watchdog.GetInputPort("command_time").FixValue(context, [1.009])  # fresh again
    torque, tripped = _out(watchdog, context)
    assert tripped == 1  # latched: only a restart resumes
    np.testing.assert_allclose(torque, _hold_by_inverse_dynamics(x), rtol=1e-9, atol=1e-9)


def test_a_run_of_rejected_commands_trips_the_hold_at_once(caplog):
    x = np.r_[Q0, 0.1, -0.2, 0.3, 0.5, -0.4, 0.2]
    torque, tripped = _out(*_watchdog(1.001, 1.0, x, rejected_run=LIMIT - 1))
    assert tripped == 0  # 9 in a row: the fresh command passes
    np.testing.assert_array_equal(torque, np.arange(1.0, 7.0))
    watchdog, context = _watchdog(1.001, 1.0, x, rejected_run=LIMIT)
    torque, tripped = _out(watchdog, context)
    assert tripped == 1  # the command is 1 ms old, but the link garbles what comes
    np.testing.assert_allclose(torque, _hold_by_inverse_dynamics(x), rtol=1e-9, atol=1e-9)
    context.SetDiscreteState(watchdog.EvalUniquePeriodicDiscreteUpdate(context).value())
    assert "10 messages in a row were not valid commands (limit 10)" in caplog.text
    assert _out(watchdog, context)[1] == 1  # latched


def test_the_hold_keeps_the_arm_still_and_stops_it_within_v_T():
    """On the world's plant (1 ms SAP steps), the hold alone: at rest the arm stays (gravity
    compensated from the model); moving, every joint slows by 1 - h/T a step (and the URDF's
    joint damping), so it travels at most |v0| T and is stopped after 10 T."""
    scenario = Scenario()
    builder = DiagramBuilder()
    world = builder.AddSystem(build_world(scenario))
    watchdog = builder.AddSystem(RobotWatchdog(make_arm_model(), 0.01, T_HOLD, 1e-3, LIMIT))
    for name, value in (("command", np.zeros(6)), ("command_time", [-np.inf]),
                        ("rejected_run", [0.0])):
        source = builder.AddSystem(ConstantVectorSource(value))
        builder.Connect(source.get_output_port(), watchdog.GetInputPort(name))
    builder.Connect(world.GetOutputPort("measured_state"), watchdog.GetInputPort("measured_state"))
    builder.Connect(watchdog.GetOutputPort("actuation"), world.GetInputPort("actuation"))
    builder.Connect(builder.AddSystem(ConstantVectorSource([0.0])).get_output_port(),
                    world.GetInputPort("disc_torque"))
    diagram = builder.Build()
    plant = world_plant(world)
    for v0 in (np.zeros(6), np.array([0.1, -0.1, 0.1, 0.5, -0.5, 0.5])):
        simulator = Simulator(diagram)
        plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
        plant.SetPositions(plant_context, Q0)
        plant.SetVelocities(plant_context, v0)
        simulator.AdvanceTo(10 * T_HOLD)
        q, v = plant.GetPositions(plant_context), plant.GetVelocities(plant_context)
        travel = np.abs(q - Q0)
        assert np.all(travel <= np.abs(v0) * T_HOLD * 1.02 + 1e-6)
        assert np.all(np.abs(v) <= np.abs(v0) * np.exp(-10) * 2 + 1e-6)
        if not v0.any():
            assert np.max(travel) < 1e-6


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="timeout_s must be a finite number > 0"):
        RobotWatchdog(make_arm_model(), 0.0, T_HOLD, 1e-3, LIMIT)
    with pytest.raises(ValueError, match="time_constant_s must be a finite number > 0"):
        RobotWatchdog(make_arm_model(), 0.01, -1.0, 1e-3, LIMIT)
    with pytest.raises(ValueError, match="rejected_limit must be a finite number >= 1"):
        RobotWatchdog(make_arm_model(), 0.01, T_HOLD, 1e-3, 0)
