"""The tool body's motion in W, read once per plant step for the plant-side systems."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialAcceleration
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem

from grinding.model.robot import TOOL_BODY

SIZE = 24
"""Entries of ``tool_state``: R_WTool row-major (9), p_WTo (3), w (3), v_WTo (3),
alpha (3), a_WTo (3)."""


def unpack(x: np.ndarray) -> tuple:
    """(R_WTool (3x3), p_WTo, w_WTool, v_WTo, alpha_WTool, a_WTo) of a ``tool_state``
    vector: the tool body frame's orientation and origin To in W (m), its angular (rad/s)
    and To's translational velocity (m/s), its angular (rad/s^2) and To's translational
    acceleration (m/s^2), all expressed in W. Views into ``x``."""
    return x[:9].reshape(3, 3), x[9:12], x[12:15], x[15:18], x[18:21], x[21:24]


class ToolState(LeafSystem):
    """The tool body's pose, spatial velocity and spatial acceleration in W.

    The plant gives them as lists over all its bodies; converting a list to Python costs a
    few microseconds, and four systems follow the tool (the F/T sensor's compensation, the
    grinding process's tool motion, the contact monitor, the disc torque's direction).
    This block reads each list once per plant step and hands on the tool's part as one
    vector (``unpack`` splits it).

    .. pydrake_system::

        name: ToolState
        input_ports:
        - body_poses
        - body_spatial_velocities
        - body_spatial_accelerations
        output_ports:
        - tool_state

    ``tool_state`` (24): see ``unpack``. Ground truth: the world's systems only, never the
    controller.
    """

    def __init__(self, plant: MultibodyPlant):
        super().__init__()
        self._tool = int(plant.GetBodyByName(TOOL_BODY).index())
        self._poses = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()] * plant.num_bodies()))
        self._velocities = self.DeclareAbstractInputPort(
            "body_spatial_velocities", plant.get_body_spatial_velocities_output_port().Allocate())
        self._accelerations = self.DeclareAbstractInputPort(
            "body_spatial_accelerations",
            AbstractValue.Make([SpatialAcceleration()] * plant.num_bodies()))
        self.DeclareVectorOutputPort(
            "tool_state", SIZE, self._calc,
            prerequisites_of_calc={port.ticket() for port in (
                self._poses, self._velocities, self._accelerations)})

    def _calc(self, context, output: BasicVector):
        X = self._poses.Eval(context)[self._tool]
        V = self._velocities.Eval(context)[self._tool]
        A = self._accelerations.Eval(context)[self._tool]
        X_WTool = X.GetAsMatrix34()  # [R | p]
        output.SetFromVector(np.concatenate([
            X_WTool[:, :3].ravel(), X_WTool[:, 3], V.get_coeffs(), A.get_coeffs()]))
