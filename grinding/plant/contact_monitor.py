"""Ground truth of the disc-wall contact, for metrics and figures only (never the controller)."""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults, MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem

from grinding.plant import tool_state
from grinding.model.robot import TCP_FRAME
from grinding.plant.grinding_process import disc_patches
from grinding.plant.vectors import cross, expressed_in
from grinding.plant.wall import WallSurface

SIGNALS = ("f_normal", "f_tangential", "cop_y", "cop_z", "tilt", "in_contact")
"""Names of the ``contact`` output's elements (N, N, m, m, rad, 0/1)."""


class ContactMonitor(LeafSystem):
    """The contact as it really is: force along the true wall normal, centre of pressure, tilt.

    The wall's inward normal n_W is the wall's own (``grinding.plant.wall.WallSurface``): in
    contact, at the contact patches' area centroid; out of contact, near the tcp. (The
    patch's area-weighted face normal, a loop over its 100-180 faces, gives the same on the
    flat wall to 1e-9 and differs by 0.004 degrees on the 1 m column, at ten times the
    cost.) From the contact results:

    - ``f_normal``: the disc's push on the wall along n_W, N;
    - ``f_tangential``: the magnitude of the in-plane part, N;
    - ``cop_y``, ``cop_z``: the centre of pressure in the tcp frame T, m (where the
      resultant's line of action crosses the disc face plane, from the force and moment at
      the patches' centroids); NaN out of contact;
    - ``tilt``: the angle between the disc axis x_T and n_W, rad;
    - ``in_contact``: 1 when a contact patch exists.

    .. pydrake_system::

        name: ContactMonitor
        input_ports:
        - contact_results
        - tool_state
        output_ports:
        - contact

    Computed once per change of the plant's outputs (what the metrics log at the control
    rate reads).
    """

    def __init__(self, plant: MultibodyPlant, disc_id, wall: WallSurface):
        super().__init__()
        X_ToTcp = plant.GetFrameByName(TCP_FRAME).GetFixedPoseInBodyFrame()
        self._R_ToTcp, self._p_ToTcp = X_ToTcp.rotation().matrix(), X_ToTcp.translation().copy()
        self._disc_id = disc_id
        self._wall = wall
        self._contact = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults()))
        self._tool_state = self.DeclareVectorInputPort("tool_state", tool_state.SIZE)
        self.DeclareVectorOutputPort(
            "contact", len(SIGNALS), self._calc,
            prerequisites_of_calc={self._contact.ticket(), self._tool_state.ticket()})

    def _calc(self, context, output: BasicVector):
        R_WTool, p_WTo = tool_state.unpack(self._tool_state.Eval(context))[:2]
        p_WT = p_WTo + R_WTool @ self._p_ToTcp
        R_WT = R_WTool @ self._R_ToTcp
        x_T = R_WT[:, 0]
        patches = disc_patches(self._contact.Eval(context), self._disc_id)
        if not patches:
            n = self._wall.inward_normal_W(p_WT)
            output.SetFromVector([0.0, 0.0, np.nan, np.nan, _angle(n, x_T), 0.0])
            return
        # The resultant on the tool about the tcp, in W: the patches' forces and moments;
        # the wall's normal at their area centroid.
        f_W, m_W, p_WC_area, total_area = np.zeros(3), np.zeros(3), np.zeros(3), 0.0
        for p_WC, F, _, area in patches:
            f_C = F.translational()
            f_W += f_C
            m_W += F.rotational() + cross(p_WC - p_WT, f_C)
            p_WC_area += area * p_WC
            total_area += area
        n = self._wall.inward_normal_W(p_WC_area / total_area)
        f, m = expressed_in(R_WT, f_W, m_W)  # in T
        # Line of action through (0, y, z) on the face plane x = 0: m = r x f, r = (0, y, z),
        # m_y = z f_x - 0, m_z = -y f_x  (for the normal part, which dominates).
        cop_y, cop_z = (-m[2] / f[0], m[1] / f[0]) if abs(f[0]) > 1e-9 else (np.nan, np.nan)
        f_normal = -float(f_W @ n)
        t = -f_W - f_normal * n
        output.SetFromVector([f_normal, math.sqrt(t @ t), cop_y, cop_z, _angle(n, x_T), 1.0])


def _angle(n, x) -> float:
    """rad between the unit vectors n and x."""
    return math.acos(max(-1.0, min(1.0, float(n @ x))))
