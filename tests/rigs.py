"""Test rigs shared by several test files."""

import numpy as np
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.primitives import ConstantVectorSource

from grinding.plant.arm import make_arm_model
from grinding.plant.world import build_world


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
