"""Ground truth of the disc-wall contact, for metrics and figures only (never the controller)."""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults, MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem

from grinding.compiled import kernel
from grinding.plant import tool_state
from grinding.model.robot import TCP_FRAME
from grinding.plant.grinding_process import disc_patches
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
        patches = disc_patches(self._contact.Eval(context), self._disc_id)
        rows = np.array([np.concatenate((p_WC, F.get_coeffs(), (area,)))
                         for p_WC, F, _, area in patches]).reshape(len(patches), 10)
        R_WT, p_WT, f_W, m_W, p_WC = _resultant(self._tool_state.Eval(context), self._R_ToTcp,
                                                self._p_ToTcp, rows)
        # The wall's normal at the patches' area centroid (near the tcp out of contact).
        n = self._wall.inward_normal_W(p_WC if patches else p_WT)
        output.SetFromVector(_signals(R_WT, f_W, m_W, n, bool(patches)))


@kernel
def _resultant(x, R_ToTcp, p_ToTcp, patches):
    """(R_WT, p_WT, f_W, m_W, p_WC): the tcp frame's pose from the tool's state ``x``
    (``tool_state``), the resultant (N, N m, W) on the tool about the tcp of the disc's
    contact ``patches`` (rows [p_WC (m), F_C_W (torque, force), area (m^2)]), and their area
    centroid (m, W)."""
    R_WTool = x[:9].reshape(3, 3)  # row-major
    R_WT, p_WT = np.empty((3, 3)), np.empty(3)
    for i in range(3):
        p_WT[i] = x[9 + i] + (R_WTool[i, 0] * p_ToTcp[0] + R_WTool[i, 1] * p_ToTcp[1]
                              + R_WTool[i, 2] * p_ToTcp[2])
        for j in range(3):
            R_WT[i, j] = (R_WTool[i, 0] * R_ToTcp[0, j] + R_WTool[i, 1] * R_ToTcp[1, j]
                          + R_WTool[i, 2] * R_ToTcp[2, j])
    f_W, m_W, p_WC_area, total_area = np.zeros(3), np.zeros(3), np.zeros(3), 0.0
    r = np.empty(3)
    for row in patches:
        p_WC, tau_C, f_C, area = row[:3], row[3:6], row[6:9], row[9]
        for i in range(3):
            r[i] = p_WC[i] - p_WT[i]
        for i in range(3):
            j, k = (i + 1) % 3, (i + 2) % 3  # (a x b)_i = a_j b_k - a_k b_j
            f_W[i] += f_C[i]
            m_W[i] += tau_C[i] + (r[j] * f_C[k] - r[k] * f_C[j])
            p_WC_area[i] += area * p_WC[i]
        total_area += area
    return R_WT, p_WT, f_W, m_W, p_WC_area / total_area if total_area > 0.0 else p_WC_area


@kernel
def _signals(R_WT, f_W, m_W, n, in_contact):
    """The ``contact`` output (``SIGNALS``) from the tcp frame's orientation, the resultant
    about the tcp (N, N m, W) and the wall's inward normal n (W)."""
    tilt = math.acos(max(-1.0, min(1.0, n[0] * R_WT[0, 0] + n[1] * R_WT[1, 0]
                                   + n[2] * R_WT[2, 0])))  # between x_T and n
    if not in_contact:
        return np.array([0.0, 0.0, np.nan, np.nan, tilt, 0.0])
    f, m = np.empty(3), np.empty(3)  # in T
    for i in range(3):
        f[i] = R_WT[0, i] * f_W[0] + R_WT[1, i] * f_W[1] + R_WT[2, i] * f_W[2]
        m[i] = R_WT[0, i] * m_W[0] + R_WT[1, i] * m_W[1] + R_WT[2, i] * m_W[2]
    # Line of action through (0, y, z) on the face plane x = 0: m = r x f, r = (0, y, z),
    # m_y = z f_x - 0, m_z = -y f_x  (for the normal part, which dominates).
    cop_y, cop_z = (-m[2] / f[0], m[1] / f[0]) if abs(f[0]) > 1e-9 else (np.nan, np.nan)
    f_normal = -(f_W[0] * n[0] + f_W[1] * n[1] + f_W[2] * n[2])
    t2 = 0.0
    for i in range(3):
        t_i = -f_W[i] - f_normal * n[i]
        t2 += t_i * t_i
    return np.array([f_normal, math.sqrt(t2), cop_y, cop_z, tilt, 1.0])
