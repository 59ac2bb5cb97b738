"""Position control loop of the hybrid controller (paper Fig. 2, blue; eq. 8)."""

from pydrake.systems.framework import LeafSystem

from grinding.systems.arguments import vector
from grinding.compiled import kernel

_N = 3  # operational-space dimension handled by joints 1-3 (paper, Sec. II-A)


class PositionLoop(LeafSystem):
    r"""Position control loop, eq. (8) of Mohy El Dine et al. (ROBIO 2017).

    .. math::

        \alpha_v = \ddot r_d + K_{Dr} (\dot r_d - V_{res}) + K_{Pr} (r_d - P_{res})

    .. pydrake_system::

        name: PositionLoop
        input_ports:
        - r_d
        - dr_d
        - ddr_d
        - p_measured
        - v_measured
        output_ports:
        - alpha_v

    All vectors are 3-vectors expressed in the world frame W and refer to the tool
    centre point T (the point the hybrid law, eq. 1, controls):

    - ``r_d`` (m): desired position p_WT_desired, from the trajectory generator.
    - ``dr_d`` (m/s): desired velocity v_WT_desired.
    - ``ddr_d`` (m/s^2): desired acceleration a_WT_desired (feed-forward).
    - ``p_measured`` (m): P_res, the TCP position from direct kinematics of the
      joint encoders.
    - ``v_measured`` (m/s): V_res, the TCP velocity from direct kinematics.
    - ``alpha_v`` (m/s^2): the acceleration command alpha_v, which the hybrid law
      multiplies by Lambda(q) S_v (eq. 1).

    The gains are diagonal matrices: ``K_Pr`` in 1/s^2 and ``K_Dr`` in 1/s, each given
    as a positive scalar (same on all axes) or a length-3 vector (the diagonal, W
    axes x, y, z). With a perfectly decoupled plant (eq. 1) the error e = r_d - p obeys
    e'' + K_Dr e' + K_Pr e = 0 on each axis; ``grinding.model.gains.gains_from_bandwidth``
    picks them from a natural frequency and damping ratio.

    The block is stateless and direct-feedthrough: alpha_v is a pure function of the
    current inputs, evaluated at the control rate by the discrete-time law that reads
    it. A non-finite input gives a non-finite alpha_v on its axes (IEEE arithmetic,
    nothing held); the hybrid law refuses it (``HybridForcePositionLaw``: held torques).
    """

    def __init__(self, K_Pr, K_Dr):
        super().__init__()
        self._K_Pr = vector(K_Pr, "K_Pr", _N, unit="1/s^2")
        self._K_Dr = vector(K_Dr, "K_Dr", _N, unit="1/s")

        self._r_d_port = self.DeclareVectorInputPort(name="r_d", size=_N)
        self._dr_d_port = self.DeclareVectorInputPort(name="dr_d", size=_N)
        self._ddr_d_port = self.DeclareVectorInputPort(name="ddr_d", size=_N)
        self._p_port = self.DeclareVectorInputPort(name="p_measured", size=_N)
        self._v_port = self.DeclareVectorInputPort(name="v_measured", size=_N)
        self._alpha_v_port = self.DeclareVectorOutputPort(
            name="alpha_v", size=_N, calc=self._calc_alpha_v,
            prerequisites_of_calc={port.ticket() for port in (
                self._r_d_port, self._dr_d_port, self._ddr_d_port, self._p_port,
                self._v_port)})

    @property
    def K_Pr(self):
        """Diagonal of the position gain K_Pr (1/s^2), a copy."""
        return self._K_Pr.copy()

    @property
    def K_Dr(self):
        """Diagonal of the velocity gain K_Dr (1/s), a copy."""
        return self._K_Dr.copy()

    def _calc_alpha_v(self, context, output):
        _alpha_v(self._r_d_port.Eval(context), self._dr_d_port.Eval(context),
                 self._ddr_d_port.Eval(context), self._p_port.Eval(context),
                 self._v_port.Eval(context), self._K_Pr, self._K_Dr, output.get_mutable_value())


@kernel
def _alpha_v(r_d, dr_d, ddr_d, p, v, K_Pr, K_Dr, out):
    """out = eq. (8)"""
    for i in range(_N):
        out[i] = ddr_d[i] + K_Dr[i] * (dr_d[i] - v[i]) + K_Pr[i] * (r_d[i] - p[i])


__all__ = ["PositionLoop"]
