"""The disc pressed into the wall: contact force and the F/T reading (the environment's
wrench plus the tool's weight, its inertia removed)."""

import dataclasses as dc

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from rigs import add_held_arm, held_logs, pressed_world, tool_weight_S

from grinding.plant.grinding_process import disc_patches
from grinding.plant.world import disc_geometry_id, world_plant
from grinding.scenario import ForceTorqueSensor as ForceTorqueSensorConfig
from grinding.scenario import Scenario, Wall


@pytest.mark.parametrize("force", [40.0, 90.0])
def test_pressed_disc_settles_at_force_and_ft_agrees(force):
    # The default arm pose puts the disc face at x = 1.43 m, level; the wall 0.5 mm ahead.
    scenario = Scenario(wall=Wall(surface_point=[1.4305, 0.0, 1.2]))
    _, world, world_context = pressed_world(scenario, force, 1.5)
    plant = world_plant(world)

    contact = world.GetOutputPort("contact_results").Eval(world_context)
    patches = disc_patches(contact, disc_geometry_id(plant))
    assert len(patches) == 1
    f_W = patches[0][1].translational()
    # The wall pushes back on the tool along -x of W with the applied force.
    assert -f_W[0] == pytest.approx(force, rel=0.01)
    wrench = world.GetOutputPort("wrench").Eval(world_context) \
        - tool_weight_S(world, world_context)
    # Sensor frame = tool frame, level: the contact force reads along -x_S.
    assert -wrench[3] == pytest.approx(-f_W[0], rel=0.01)
    np.testing.assert_allclose(wrench[4:], f_W[1:], atol=0.01 * force)
    assert world.GetOutputPort("f_norm").Eval(world_context)[0] == pytest.approx(force, rel=0.01)


def test_disc_torque_reaches_the_tool_and_the_ft_sensor():
    """A 3 N m grinding torque about the disc axle, the arm held in free space: the F/T
    reads 3 N m about x_S and the tool's weight, nothing else (its inertia removed)."""
    scenario = Scenario(wall=Wall(surface_point=[3.0, 0.0, 1.2]))  # out of reach
    builder = DiagramBuilder()
    world = add_held_arm(builder, scenario, disc_torque=3.0)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant = world_plant(world)
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), scenario.arm.q0)
    Simulator(diagram, context).AdvanceTo(1.0)
    world_context = world.GetMyContextFromRoot(context)
    wrench = world.GetOutputPort("wrench").Eval(world_context)
    weight = tool_weight_S(world, world_context)
    assert np.linalg.norm(weight[3:]) == pytest.approx(5.0 * 9.81, rel=1e-3)  # the 5 kg tool
    np.testing.assert_allclose(wrench - weight, [3.0, 0, 0, 0, 0, 0], atol=0.03)


def _held_wrench(force_torque, end=0.05):
    """The F/T reading (samples x 6) of the arm held at q0 in free space, at 1 kHz."""
    scenario = Scenario()
    scenario = dc.replace(scenario, sensors=dc.replace(scenario.sensors,
                                                       force_torque=force_torque))
    return held_logs(scenario, ["wrench"], end)[1]["wrench"]


def test_ft_resolution_rounds_each_component_to_its_step():
    # Same seed, same noise: rounding to a step r moves each reading by at most r / 2 and
    # leaves it an integer multiple of r; a component with step 0 is left as it was.
    noise = [0.002, 0.002, 0.002, 0.1, 0.1, 0.1]
    step = np.array([1 / 376, 1 / 188, 0.0, 0.25, 0.25, 0.25])
    raw = _held_wrench(ForceTorqueSensorConfig(noise_std=noise))
    rounded = _held_wrench(ForceTorqueSensorConfig(noise_std=noise, resolution=list(step)))
    on = step > 0
    np.testing.assert_allclose(rounded[:, ~on], raw[:, ~on], rtol=0, atol=0)
    assert np.all(np.abs(rounded[:, on] - raw[:, on]) <= step[on] / 2 + 1e-12)
    counts = rounded[:, on] / step[on]
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-9)
    assert np.any(rounded[:, on] != raw[:, on])
