"""Where the wall presses on the disc: the centre of pressure's distance from the disc centre,
from the F/T wrench (how well the disc is seated on the wall)."""

import math

import numpy as np
from pydrake.systems.framework import LeafSystem

from grinding.compiled import kernel
from grinding.model.arm_state import check_wrist_model
from grinding.model.robot import TCP_FRAME


class CentreOfPressure(LeafSystem):
    r"""The contact's centre of pressure on the disc face, as its distance from the disc
    centre Tcp (m), from the F/T wrench.

    .. pydrake_system::

        name: CentreOfPressure
        input_ports:
        - wrench
        output_ports:
        - cop_offset

    ``wrench`` (6): the F/T reading [torque (N m); force (N)] about So in S (the tool body
    frame), the tool's weight and inertia removed (the low-passed one, ``WrenchFilter``);
    the wall pushes along -x_S, the disc axis. ``cop_offset`` (1, m): the distance, in the
    disc plane, from Tcp to the point where the normal force acts.

    The moment about Tcp is m = t - p_SoTcp x f (p_SoTcp read from the model: the frame
    ``tcp`` in S). Its components in the disc plane (y_S, z_S) are the normal force's
    alone, F_n = -f_x at the centre of pressure c: m_y = -c_z F_n, m_z = c_y F_n (a force
    along the face, the grinding friction, acts in the face plane and gives a moment about
    the axle only). So

        cop_offset = sqrt(m_y^2 + m_z^2) / F_n

    0 with the disc pressed evenly on a flat wall, up to the disc radius when it bears on
    its rim. Direct feedthrough, no state. NaN when nothing pushes on the face (F_n <= 0) or
    the reading has a non-finite entry (a dropped sample): no centre of pressure then.

    Arguments: ``plant``, the controller's finalized model of the arm (``make_arm_model()``,
    the tool body and the frame ``tcp``); only read.
    """

    def __init__(self, plant):
        super().__init__()
        _, _, _, sensor_frame = check_wrist_model(plant)
        self._p_S_tcp = plant.GetFrameByName(TCP_FRAME).CalcPose(
            plant.CreateDefaultContext(), sensor_frame).translation().copy()
        self._wrench_port = self.DeclareVectorInputPort(name="wrench", size=6)
        self.DeclareVectorOutputPort(
            name="cop_offset", size=1, calc=self._calc,
            prerequisites_of_calc={self._wrench_port.ticket()})

    @property
    def p_S_tcp(self):
        """m: the disc centre Tcp in the sensor frame S (a copy)."""
        return self._p_S_tcp.copy()

    def _calc(self, context, output):
        output.SetAtIndex(0, _cop_offset(self._wrench_port.Eval(context), self._p_S_tcp))


@kernel
def _cop_offset(wrench, p):
    """m: the centre of pressure's distance from Tcp (p: Tcp in S, m), or NaN (the class's
    docstring)."""
    for k in range(6):
        if not np.isfinite(wrench[k]):
            return np.nan
    t, f = wrench[:3], wrench[3:]
    f_n = -f[0]
    if f_n <= 0.0:
        return np.nan
    # m = t - p x f, its y and z components
    m_y = t[1] - (p[2] * f[0] - p[0] * f[2])
    m_z = t[2] - (p[0] * f[1] - p[1] * f[0])
    return math.hypot(m_y, m_z) / f_n  # (no overflow on a huge finite reading)


__all__ = ["CentreOfPressure"]
