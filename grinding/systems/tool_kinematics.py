"""Direct kinematics of the tool centre point (paper Fig. 2, "direct kinematics")."""

from pydrake.systems.framework import LeafSystem

from grinding.plant.arm import JOINTS, TCP_FRAME
from grinding.systems.arm_model import declare_model_context_cache, joint_state_indices

_NUM_JOINTS = len(JOINTS)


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


__all__ = ["ToolKinematics"]
