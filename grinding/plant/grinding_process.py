"""The physical side of the grinding process: what the disc feels, and its reaction torque."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import (ContactResults, ExternallyAppliedSpatialForce,
                                     MultibodyPlant)
from pydrake.systems.framework import LeafSystem

from grinding.compiled import kernel
from grinding.plant import tool_state
from grinding.model.robot import TCP_FRAME, TOOL_BODY


def disc_patches(contact_results: ContactResults, disc_id) -> list:
    """The disc's hydroelastic contact patches: (p_WC (m), F_C_W (SpatialForce, the wall's
    force on the disc at the patch's centroid C), the wall geometry's id, area (m^2))."""
    patches = []
    for i in range(contact_results.num_hydroelastic_contacts()):
        info = contact_results.hydroelastic_contact_info(i)
        surface = info.contact_surface()
        id_M = surface.id_M()
        if id_M == disc_id:
            patches.append((surface.centroid(), info.F_Ac_W(), surface.id_N(),
                            surface.total_area()))
        elif surface.id_N() == disc_id:
            patches.append((surface.centroid(), -info.F_Ac_W(), id_M, surface.total_area()))
    return patches


_ZERO3 = np.zeros(3)


class ToolMotion(LeafSystem):
    """Ground truth the grinding process acts on: the tool's motion and the normal force.

    .. pydrake_system::

        name: ToolMotion
        input_ports:
        - tool_state
        - contact_results
        output_ports:
        - tool_motion

    ``tool_motion`` (8): [v_tool (3), a_tool (3), f_norm, contact_area]: the velocity (m/s)
    and acceleration (m/s^2) of the tool centre point, expressed in the tool frame T; N, the
    disc's push on the wall along +x_T (from the contact results; positive when pressing);
    m^2, the area of the disc's contact patches. One vector, one evaluation per step: the
    world splits it into its ports with a (C++) Demultiplexer.
    """

    SIZES = {"v_tool": 3, "a_tool": 3, "f_norm": 1, "contact_area": 1}
    """The parts of ``tool_motion``, in order."""

    def __init__(self, plant: MultibodyPlant, disc_id):
        super().__init__()
        self._p_ToTcp = plant.GetFrameByName(TCP_FRAME).GetFixedPoseInBodyFrame().translation()
        self._disc_id = disc_id
        self._tool_state = self.DeclareVectorInputPort("tool_state", tool_state.SIZE)
        self._contact = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults()))
        self.DeclareVectorOutputPort(
            "tool_motion", sum(self.SIZES.values()), self._calc,
            prerequisites_of_calc={self._tool_state.ticket(), self._contact.ticket()})

    def _calc(self, context, output):
        f_W, area = _ZERO3, 0.0
        for _, F, _, patch_area in disc_patches(self._contact.Eval(context), self._disc_id):
            f_W = f_W + F.translational()
            area += patch_area
        output.SetFromVector(
            _tool_motion(self._tool_state.Eval(context), f_W, area, self._p_ToTcp))


@kernel
def _tool_motion(x, f_W, area, p_ToTcp):
    """``tool_motion`` from the tool's state ``x`` (``tool_state``), the disc's contact force
    f_W (N, W), its patches' area (m^2) and the tcp's position in the tool frame (m): the
    tcp's velocity and acceleration shifted from To (w x (w x p) = w (w . p) - p (w . w)),
    and the force, in T."""
    R = x[:9].reshape(3, 3)  # R_WT, row-major
    w, v_To, alpha, a_To = x[12:15], x[15:18], x[18:21], x[21:24]
    p = np.empty(3)  # from the tool's origin To to the tcp, in W
    for i in range(3):
        p[i] = R[i, 0] * p_ToTcp[0] + R[i, 1] * p_ToTcp[1] + R[i, 2] * p_ToTcp[2]
    wp = w[0] * p[0] + w[1] * p[1] + w[2] * p[2]
    ww = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    v_W, a_W = np.empty(3), np.empty(3)
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3  # (a x b)_i = a_j b_k - a_k b_j
        v_W[i] = v_To[i] + (w[j] * p[k] - w[k] * p[j])
        a_W[i] = a_To[i] + (alpha[j] * p[k] - alpha[k] * p[j]) + wp * w[i] - ww * p[i]
    out = np.empty(8)
    for i in range(3):  # R_TW v_W: the columns of R_WT
        out[i] = R[0, i] * v_W[0] + R[1, i] * v_W[1] + R[2, i] * v_W[2]
        out[3 + i] = R[0, i] * a_W[0] + R[1, i] * a_W[1] + R[2, i] * a_W[2]
    out[6] = -(R[0, 0] * f_W[0] + R[1, 0] * f_W[1] + R[2, 0] * f_W[2])
    out[7] = area
    return out


class DiscTorqueApplier(LeafSystem):
    """Applies the grinding reaction torque (N m about +x_T) to the tool body.

    .. pydrake_system::

        name: DiscTorqueApplier
        input_ports:
        - torque
        - tool_state
        output_ports:
        - spatial_forces
    """

    def __init__(self, plant: MultibodyPlant):
        super().__init__()
        tool = plant.GetBodyByName(TOOL_BODY)
        self._tool = tool.index()
        self._p_ToTcp = plant.GetFrameByName(TCP_FRAME).GetFixedPoseInBodyFrame().translation()
        self._torque = self.DeclareVectorInputPort("torque", 1)
        self._tool_state = self.DeclareVectorInputPort("tool_state", tool_state.SIZE)
        self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc, prerequisites_of_calc={self._torque.ticket(),
                                               self._tool_state.ticket()})

    def _calc(self, context, output):
        x_T_W = self._tool_state.Eval(context)[0:9:3]  # R_WTool's first column
        force = ExternallyAppliedSpatialForce()
        force.body_index = self._tool
        force.p_BoBq_B = self._p_ToTcp
        force.F_Bq_W = SpatialForce(self._torque.Eval(context)[0] * x_T_W, _ZERO3)
        output.set_value([force])
