"""A first-order low-pass on the F/T sensor's wrench, ahead of every block that reads it."""

import math

import numpy as np
from pydrake.systems.framework import LeafSystem

from grinding.compiled import kernel


class WrenchFilter(LeafSystem):
    r"""The wrist F/T wrench, low-passed sample by sample, for the force loop, the selection
    blender and the wrist admittance.

    .. pydrake_system::

        name: WrenchFilter
        input_ports:
        - wrench
        output_ports:
        - wrench_filtered

    Both ports are the sensor's [torque (N m); force (N)] about So in S (6). At each update
    t_k, with x the filter state and u the reading (exact zero-order hold of
    1 / (1 + s / omega_c), omega_c = 2 pi ``cutoff_hz``)::

        y = x + a (u - x),    a = 1 - exp(-omega_c h),    x <- y

    The output is y, computed from the present reading (direct feedthrough: no sample of
    delay beyond the filter's own lag). With a 5 N white noise sampled at 1 kHz, a 50 Hz
    cutoff passes (a / (2 - a))^(1/2) = 0.40 of its standard deviation (2 N).

    Why it cannot destabilize the force loop: |y / u| <= 1 at every frequency, so on any
    wall, however stiff, the loop gain stays below K_PF < 1 (``grinding.scenario``).

    A non-finite reading (a dropped sample, NaN) passes through as NaN on all six components
    and leaves the state as it was: the blocks downstream see the missing sample and hold,
    and the filter resumes from its last good value. The state starts at zero (an unloaded
    sensor).

    Arguments: ``cutoff_hz`` (> 0, below the Nyquist rate 1 / (2 h)), ``control_period_s``
    h (s, > 0).
    """

    def __init__(self, cutoff_hz, control_period_s=1e-3):
        super().__init__()
        h, f_c = float(control_period_s), float(cutoff_hz)
        if not (math.isfinite(h) and h > 0):
            raise ValueError(f"control_period_s must be a period > 0 s, got {control_period_s!r}")
        if not (math.isfinite(f_c) and 0 < f_c < 0.5 / h):
            raise ValueError(f"cutoff_hz must be in (0, {0.5 / h:g}) Hz (the Nyquist rate of "
                             f"the {h:g} s period), got {cutoff_hz!r}")
        self._a = -math.expm1(-2 * math.pi * f_c * h)
        self._wrench_port = self.DeclareVectorInputPort(name="wrench", size=6)
        self._state_index = self.DeclareDiscreteState(6)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=h, offset_sec=0.0,
                                                update=self._update)
        self._output_port = self.DeclareVectorOutputPort(
            name="wrench_filtered", size=6, calc=self._calc_output,
            prerequisites_of_calc={self.xd_ticket(), self._wrench_port.ticket()})

    @property
    def smoothing(self):
        """a = 1 - exp(-2 pi cutoff h): the weight of each new reading."""
        return self._a

    def _update(self, context, discrete_state):
        # y, the value the readers got (computed once), kept if finite; discrete_state
        # enters holding the current state (Drake's), so a NaN y leaves it as it was.
        _keep(self._output_port.Eval(context), discrete_state.get_mutable_value(self._state_index))

    def _calc_output(self, context, output):
        _low_pass(self._wrench_port.Eval(context),
                  context.get_discrete_state(self._state_index).get_value(), self._a,
                  output.get_mutable_value())


@kernel
def _keep(y, x):
    """x = y, unless the sum of y is not finite (a NaN sample: x kept)."""
    if np.isfinite(np.sum(y)):
        x[:] = y


@kernel
def _low_pass(u, x, a, out):
    """out = x + a (u - x), or six NaN when u has a non-finite entry."""
    for value in u:
        if not np.isfinite(value):
            out[:] = np.nan
            return
    for i in range(6):
        out[i] = x[i] + a * (u[i] - x[i])


__all__ = ["WrenchFilter"]
