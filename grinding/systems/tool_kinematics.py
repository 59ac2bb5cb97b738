"""Direct kinematics of the tool centre point (paper Fig. 2, "direct kinematics")."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem, ValueProducer

from grinding.plant.arm import JOINTS, TCP_FRAME

_NUM_JOINTS = len(JOINTS)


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


class ToolKinematics(LeafSystem):
    r"""Direct kinematics of the tool centre point Tcp from the joint encoders.

    The "direct kinematics" block of the paper's Fig. 2 (Mohy El Dine et al., ROBIO
    2017, Sec. II-B: "V_res and P_res ... computed by the direct kinematics"): it
    gives the position loop (eq. 8) P_res and V_res, and the tool axis x_T that the
    hybrid law (eq. 1) takes as the force-controlled direction.

    .. pydrake_system::

        name: ToolKinematics
        input_ports:
        - measured_state
        output_ports:
        - p_tcp
        - v_tcp
        - x_tool
        - R_WT

    Frames: W world (z up), T the frame ``tcp`` on the body ``tool``: origin Tcp at
    the disc face centre, +x_T along the disc axis (towards the wall when grinding).

    - ``measured_state`` (12): [q (6, rad); v (6, rad/s)] of joint_1 .. joint_6, in
      that order (the encoders' order, mapped onto the model's own ordering).
    - ``p_tcp`` (3, m): p_WTcp, expressed in W.
    - ``v_tcp`` (3, m/s): v_WTcp, the translational velocity of Tcp in W, expressed in W.
    - ``x_tool`` (3): the unit disc axis x_T expressed in W (first column of R_WT).
    - ``R_WT`` (9): the rotation matrix R_WT, row-major
      (R_WT[3 i + j] = R_WT(i, j)).

    The outputs are pure functions of ``measured_state`` (stateless, direct
    feedthrough), evaluated on ``plant``, the controller's model of the arm
    (``grinding.plant.arm.make_arm_model``). The model context is held in a cache
    entry, so all four outputs share one kinematics evaluation per input value.
    Non-finite inputs propagate to non-finite outputs; consumers decide (the hybrid
    law holds its torque).
    """

    def __init__(self, plant):
        super().__init__()
        q_index, v_index = joint_state_indices(plant)
        if not plant.HasFrameNamed(TCP_FRAME):
            raise ValueError(f"plant must hold the frame {TCP_FRAME!r} (grinding.plant.arm)")
        self._plant = plant
        self._tcp = plant.GetFrameByName(TCP_FRAME)

        self._state_port = self.DeclareVectorInputPort(
            name="measured_state", size=2 * _NUM_JOINTS
        )
        self._model_context = declare_model_context_cache(
            self, plant, self._state_port, q_index, v_index
        )
        prerequisites = {self._model_context.ticket()}
        self._p_port = self.DeclareVectorOutputPort(
            name="p_tcp", size=3, calc=self._calc_p, prerequisites_of_calc=prerequisites
        )
        self._v_port = self.DeclareVectorOutputPort(
            name="v_tcp", size=3, calc=self._calc_v, prerequisites_of_calc=prerequisites
        )
        self._x_port = self.DeclareVectorOutputPort(
            name="x_tool", size=3, calc=self._calc_x, prerequisites_of_calc=prerequisites
        )
        self._R_port = self.DeclareVectorOutputPort(
            name="R_WT", size=9, calc=self._calc_R, prerequisites_of_calc=prerequisites
        )

    def _X_WT(self, context):
        return self._tcp.CalcPoseInWorld(self._model_context.Eval(context))

    def _calc_p(self, context, output):
        output.SetFromVector(self._X_WT(context).translation())

    def _calc_v(self, context, output):
        V_WT = self._tcp.CalcSpatialVelocityInWorld(self._model_context.Eval(context))
        output.SetFromVector(V_WT.translational())

    def _calc_x(self, context, output):
        output.SetFromVector(self._X_WT(context).rotation().matrix()[:, 0])

    def _calc_R(self, context, output):
        output.SetFromVector(self._X_WT(context).rotation().matrix().reshape(9))


__all__ = ["ToolKinematics", "declare_model_context_cache", "joint_state_indices"]
