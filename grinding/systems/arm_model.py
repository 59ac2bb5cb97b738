"""The controller's model of the arm: joint indices and a scratch plant context in a cache.

Shared by the blocks that compute from the robot's model (ToolKinematics, the hybrid law,
the wrist admittance, the orientation command), as Drake's InverseDynamics keeps its
model context: in the system's context, never on ``self``.
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import ValueProducer

from grinding.plant.arm import JOINTS, TOOL_BODY, WRIST_JOINTS


def joint_state_indices(plant, joint_names=JOINTS):
    """Returns (q_index, v_index): where each named joint sits in ``plant``'s q and v.

    ``measured_state`` is ordered by joint name (joint_1 .. joint_6), the plant's
    state by its tree; this maps one onto the other. Raises ValueError unless
    ``plant`` is a finalized MultibodyPlant holding each joint with one position and
    one velocity (the arm's revolute joints).
    """
    if not isinstance(plant, MultibodyPlant):
        raise ValueError(f"plant must be a pydrake MultibodyPlant, got {type(plant).__name__}")
    if not plant.is_finalized():
        raise ValueError("plant must be finalized (call plant.Finalize() first)")
    q_index, v_index = [], []
    for name in joint_names:
        if not plant.HasJointNamed(name):
            raise ValueError(f"plant must hold the arm joint {name!r} (grinding.plant.arm)")
        joint = plant.GetJointByName(name)
        if joint.num_positions() != 1 or joint.num_velocities() != 1:
            raise ValueError(f"plant joint {name!r} must have one position and one velocity")
        q_index.append(joint.position_start())
        v_index.append(joint.velocity_start())
    return np.array(q_index), np.array(v_index)


def declare_model_context_cache(system, plant, state_port, q_index, v_index):
    """Declares on ``system`` a cache entry holding a scratch context of ``plant``.

    Its value is ``plant``'s context with q[q_index] and v[v_index] set from the
    vector on ``state_port`` ([q; v], joint order); the other entries keep their
    defaults. It depends on that input port alone, so every output computed from it
    at one input value shares one kinematics evaluation (the plant context keeps its
    own position/velocity kinematics caches). This is the pattern of Drake's
    InverseDynamics: the model's context is cache, not per-simulation data on self.
    """
    n = len(q_index)

    def allocate():
        return AbstractValue.Make(plant.CreateDefaultContext())

    def calc(context, abstract_value):
        plant_context = abstract_value.get_mutable_value()
        x = state_port.Eval(context)
        q = plant.GetPositions(plant_context).copy()
        v = plant.GetVelocities(plant_context).copy()
        q[q_index] = x[:n]
        v[v_index] = x[n:]
        plant.SetPositions(plant_context, q)
        plant.SetVelocities(plant_context, v)

    return system.DeclareCacheEntry(
        description="model plant context at measured_state",
        value_producer=ValueProducer(allocate=allocate, calc=calc),
        prerequisites_of_calc={state_port.ticket()},
    )


def check_wrist_model(plant, name="plant"):
    """The wrist's position and velocity indices, joints and the tool body frame.

    Raises ValueError naming the argument if ``plant`` is not a finalized float
    MultibodyPlant holding 1-dof joints 4-6 and the tool body.
    """
    if not isinstance(plant, MultibodyPlant):
        raise ValueError(f"{name} must be a MultibodyPlant (float), got {type(plant).__name__}")
    if not plant.is_finalized():
        raise ValueError(f"{name} must be finalized")
    try:
        joints = [plant.GetJointByName(j) for j in WRIST_JOINTS]
        tool = plant.GetBodyByName(TOOL_BODY)
    except RuntimeError as err:
        raise ValueError(
            f"{name} must hold joints {WRIST_JOINTS} and body {TOOL_BODY!r} ({err})"
        ) from None
    if any(j.num_velocities() != 1 or j.num_positions() != 1 for j in joints):
        raise ValueError(f"{name}: joints {WRIST_JOINTS} must be 1-dof (revolute)")
    return (np.array([j.position_start() for j in joints]),
            np.array([j.velocity_start() for j in joints]), joints, tool.body_frame())
