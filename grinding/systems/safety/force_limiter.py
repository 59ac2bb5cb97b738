"""Safety layer on the force axis: a ceiling on F_cmd and a reflex that backs the tool off."""

import numpy as np
from pydrake.systems.framework import LeafSystem

from grinding.compiled import kernel
from grinding.systems.arguments import number


class ForceLimiter(LeafSystem):
    r"""Keeps the normal force under ``f_limit`` from what the controller measures: a
    ceiling on the force command and a reflex when the measured force passes
    ``f_trip = f_limit - margin`` (the safety layer; not in the paper).

    .. pydrake_system::

        name: ForceLimiter
        input_ports:
        - f_cmd
        - normal_force_measured
        output_ports:
        - f_cmd
        - active

    Forces are scalars along the force-controlled direction (the tool axis x_T, the
    controller's estimate of the wall normal), positive when the tool pushes into the wall.

    - ``f_cmd`` in (1, N): F_cmd from the ForceLoop (eq. 7).
    - ``normal_force_measured`` (1, N): F_res from the wrist F/T sensor (in the diagram
      after the WrenchFilter, as the force loop reads it); NaN = no sample.
    - ``f_cmd`` out (1, N): the command for the hybrid law (eq. 1).
    - ``active`` (2): [1 while the output is below the input (the command was limited),
      1 while the reflex is engaged (F_res > f_trip, or z > 0 still recovering)].

    **Law.** With e = F_res - f_trip and e+ = max(e, 0)::

        ceiling = f_trip - K_r e+ - z
        f_cmd_out = min(f_cmd_in, max(ceiling, -max_pull))

    *The ceiling.* Pressed on a wall, the quasi-static contact force equals the applied
    command (the hybrid law applies s_f F_cmd n at the tcp), so F_cmd <= f_trip keeps the
    settled contact below the limit whatever the force loop asks for, also when the F/T
    sensor under-reads (a bias: the force loop's integral would push harder).

    *The reflex* is a PI loop regulating the measured force down to f_trip: the
    proportional part K_r e+ acts in the same sample; the integral z backs the tool off
    further while the force stays above f_trip (on a step or a wall pushing in, the
    command goes negative: the tool pulls away, the reflex with at most ``max_pull``;
    the limiter never raises a command, so the force loop's own retreat after an impact,
    K_PF (F_d - F_res), passes whole). At each periodic update (period h)::

        z <- clip(z + h K_ri e, z - h recovery_rate, f_trip + max_pull),  then z >= 0

    so z grows at K_ri e while F_res > f_trip and, once the force is back below, falls
    back to 0 at most at ``recovery_rate`` (N/s): the command returns as a ramp, not a
    jump. A missing sample (NaN) drops the proportional part and holds z.

    **Stability on a stiff wall.** There the measured force follows the command within a
    sample or two (F_res[k+1] ~ F_cmd[k]), so the loop gain of any law of the form
    F_cmd = a - K F_res is K, and the loop diverges for K > 1 (the reason K_PF is kept
    below 1). While the reflex acts, the command's gain on F_res is
    K_r + K_ri h z / (z - 1): at high frequency (z = -1, Nyquist) that is
    K_r + K_ri h / 2, which the constructor requires to be < 1. The ceiling alone adds no
    gain (a constant), and ``min`` selects one of the two loops, never their sum. A
    low-pass on F_res with gain <= 1 (the WrenchFilter) does not raise these gains.

    Arguments: ``f_limit`` > 0 (N), ``margin`` in [0, f_limit) (N), ``K_r`` >= 0,
    ``K_ri`` >= 0 (1/s), with K_r + K_ri h / 2 < 1; ``recovery_rate`` > 0 (N/s);
    ``max_pull`` >= 0 (N); ``control_period_s`` = h > 0 (s).
    """

    def __init__(self, f_limit, margin, K_r=0.5, K_ri=50.0, recovery_rate=180.0,
                 max_pull=90.0, control_period_s=1e-3):
        super().__init__()
        f_limit = number(f_limit, "f_limit", above=0.0, unit="N")
        margin = number(margin, "margin", minimum=0.0, below=f_limit, unit="N")
        self._f_trip = f_limit - margin
        self._K_r = number(K_r, "K_r", minimum=0.0)
        self._K_ri = number(K_ri, "K_ri", minimum=0.0, unit="1/s")
        self._h = number(control_period_s, "control_period_s", above=0.0, unit="s")
        gain = self._K_r + self._K_ri * self._h / 2
        if not gain < 1:
            raise ValueError(f"K_r + K_ri * control_period_s / 2 = {gain}: must be < 1, the "
                             "reflex's loop gain against a stiff wall at high frequency")
        self._rate = number(recovery_rate, "recovery_rate", above=0.0, unit="N/s")
        self._max_pull = number(max_pull, "max_pull", minimum=0.0, unit="N")
        # The kernels' constants: [f_trip, K_r, h K_ri, h recovery rate, max pull].
        self._constants = np.array([self._f_trip, self._K_r, self._h * self._K_ri,
                                    self._h * self._rate, self._max_pull])

        self._f_cmd_in = self.DeclareVectorInputPort(name="f_cmd", size=1)
        self._force = self.DeclareVectorInputPort(name="normal_force_measured", size=1)
        self._z = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._h, offset_sec=0.0, update=self._update)
        # Each output computes the law (a few scalar operations) rather than share a cache
        # entry: only ``f_cmd`` is read every period.
        inputs = {self.xd_ticket(), self._f_cmd_in.ticket(), self._force.ticket()}
        self.DeclareVectorOutputPort(
            name="f_cmd", size=1, prerequisites_of_calc=inputs,
            calc=lambda context, out: out.SetAtIndex(0, self._command(context)[0]))
        self.DeclareVectorOutputPort(
            name="active", size=2, prerequisites_of_calc=inputs,
            calc=lambda context, out: out.SetFromVector(self._command(context)[1:]))

    @property
    def f_trip(self):
        """N: the measured force above which the reflex acts, f_limit - margin."""
        return self._f_trip

    def _update(self, context, discrete_state):
        _reflex(discrete_state.get_mutable_value(self._z), self._force.Eval(context)[0],
                self._constants)

    def _command(self, context):
        """(f_cmd out (N), command limited (0/1), reflex engaged (0/1))."""
        return _limited(context.get_discrete_state(self._z).GetAtIndex(0),
                        self._f_cmd_in.Eval(context)[0], self._force.Eval(context)[0],
                        self._constants)


@kernel
def _reflex(z, force, constants):
    """z at the next sample, in place (the class's docstring); held without a measurement.
    constants: [f_trip, K_r, h K_ri, h recovery rate, max pull]."""
    f_trip, step, recovery, max_pull = constants[0], constants[2], constants[3], constants[4]
    if np.isfinite(force):
        e = force - f_trip
        z[0] = min(max(z[0] + step * e, z[0] - recovery), f_trip + max_pull)
    z[0] = max(z[0], 0.0)


@kernel
def _limited(z, f_in, force, constants):
    """(f_cmd out (N), command limited (0/1), reflex engaged (0/1))."""
    f_trip, K_r, max_pull = constants[0], constants[1], constants[4]
    e_plus = max(force - f_trip, 0.0) if np.isfinite(force) else 0.0
    ceiling = f_trip - K_r * e_plus - z
    f_out = min(f_in, max(ceiling, -max_pull))
    return (f_out, 1.0 if f_out < f_in else 0.0,
            1.0 if e_plus > 0 or z > 0 else 0.0)


__all__ = ["ForceLimiter"]
