"""Direct kinematics of the tool centre point (paper Fig. 2, "direct kinematics")."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from grinding.model import arm_terms
from grinding.model.arm_state import ArmState


class ToolKinematics(LeafSystem):
    r"""Direct kinematics of the tool centre point Tcp from the joint encoders.

    The "direct kinematics" block of the paper's Fig. 2 (Mohy El Dine et al., ROBIO
    2017, Sec. II-B: "V_res and P_res ... computed by the direct kinematics"): it
    gives the position loop (eq. 8) P_res and V_res, and the tool axis x_T that the
    hybrid law (eq. 1) takes as the force-controlled direction.

    .. pydrake_system::

        name: ToolKinematics
        input_ports:
        - arm_state
        output_ports:
        - p_tcp
        - v_tcp
        - x_tool

    Frames: W world (z up), T the frame ``tcp`` on the body ``tool``: origin Tcp at
    the disc face centre, +x_T along the disc axis (towards the wall when grinding).

    - ``arm_state`` (abstract ``ArmState``): the controller's model of the arm at the
      encoders' reading (``ArmModel``), which evaluates the kinematics once per reading.
    - ``p_tcp`` (3, m): p_WTcp, expressed in W.
    - ``v_tcp`` (3, m/s): v_WTcp, the translational velocity of Tcp in W, expressed in W.
    - ``x_tool`` (3): the unit disc axis x_T expressed in W (first column of R_WT).

    Stateless, direct feedthrough. A non-finite reading gives NaN outputs; consumers
    decide (the hybrid law holds its torque).
    """

    def __init__(self):
        super().__init__()
        self._state_port = self.DeclareAbstractInputPort(
            "arm_state", AbstractValue.Make(ArmState(np.zeros(6), np.zeros(6))))
        prerequisites = {self._state_port.ticket()}
        # Each a slice of the ArmState's terms (NaN there for a non-finite reading).
        R_WT, p_WT, v_WT = (arm_terms.PARTS[name][0] for name in ("R_WT", "p_WT", "v_WT"))
        for name, part in (("p_tcp", slice(p_WT, p_WT + 3)), ("v_tcp", slice(v_WT, v_WT + 3)),
                           ("x_tool", slice(R_WT, R_WT + 9, 3))):
            self.DeclareVectorOutputPort(
                name=name, size=3, prerequisites_of_calc=prerequisites,
                calc=lambda context, output, part=part: output.SetFromVector(
                    self._state_port.Eval(context).terms[part]))


__all__ = ["ToolKinematics"]
