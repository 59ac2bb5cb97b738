"""The controller's sensor boundary: each reading checked against its sensor's range."""

import math

import numpy as np
from pydrake.systems.framework import LeafSystem

from grinding.compiled import kernel
from grinding.systems.arguments import number

NO_RETURN = math.inf
"""m: a radar's reading when its beam gives no return."""


class SensorGate(LeafSystem):
    r"""Passes each sensor's reading on when a sensor could have given it (its data sheet's
    range), else marks it as no reading: no value from outside a range ever reaches a block's
    state (not in the paper; every reader sees the same gated reading).

    .. pydrake_system::

        name: SensorGate
        input_ports:
        - measured_state
        - wrench
        - ranges
        output_ports:
        - measured_state
        - wrench
        - ranges

    - ``measured_state`` (2n: q (rad), v (rad/s)), the encoders: passed whole when every
      |q_j| <= ``position_range`` and every |v_j| <= ``velocity_range``, else all NaN (a
      dropout: the joint state observer predicts through it; sustained, the supervisor
      trips ``encoders_nonfinite``).
    - ``wrench`` (6: [torque (N m); force (N)] in S), the F/T sensor: passed whole when
      every |w_i| < ``wrench_range[i]``, else all NaN. A reading at its range is the sensor
      saturated, and one saturated gauge spoils all six components (the calibration matrix
      mixes the gauges): a dropout the estimators ride through; sustained, the supervisor
      trips ``ft_nonfinite`` after its timeout.
    - ``ranges`` (4, m), the radars: each beam's reading passed when in [``min_range``,
      ``max_range``], else +inf (no return: the wall estimator, the edge stop and the
      supervisor's dark rule read it as a beam that sees nothing). A driver's "max range"
      sentinel such as 1.8e308 is no return.

    NaN and +-inf fail every range; -0.0 and denormals are numbers within the encoders' and
    the F/T's ranges and pass as they are (as radar readings they are below ``min_range``: no
    return). Nothing is held: the gate is direct feedthrough, without state.

    Arguments: ``num_joints`` n >= 1; ``position_range`` (rad, > 0); ``velocity_range``
    (rad/s, > 0); ``wrench_range`` (6 numbers > 0, N m and N); ``min_range`` (m, >= 0) <
    ``max_range`` (m).
    """

    def __init__(self, num_joints, *, position_range, velocity_range, wrench_range,
                 min_range, max_range):
        super().__init__()
        n = int(number(num_joints, "num_joints", minimum=1))
        limits = np.r_[np.full(n, number(position_range, "position_range", above=0.0,
                                         unit="rad")),
                       np.full(n, number(velocity_range, "velocity_range", above=0.0,
                                         unit="rad/s"))]
        wrench = np.array([number(w, "wrench_range", above=0.0, unit="N m and N")
                           for w in np.ravel(wrench_range)])
        if wrench.shape != (6,):
            raise ValueError(f"wrench_range must be 6 numbers > 0 (N m and N), got "
                             f"{wrench_range!r}")
        low = number(min_range, "min_range", minimum=0.0, unit="m")
        high = number(max_range, "max_range", above=low, unit="m")
        # The encoders' reading may reach its range; the F/T's at its range is saturated.
        for name, bound, strict in (("measured_state", limits, False), ("wrench", wrench, True)):
            port = self.DeclareVectorInputPort(name, bound.size)
            self.DeclareVectorOutputPort(
                name, bound.size, prerequisites_of_calc={port.ticket()},
                calc=lambda context, out, port=port, bound=bound, strict=strict:
                _within(port.Eval(context), bound, strict, out.get_mutable_value()))
        ranges = self.DeclareVectorInputPort("ranges", 4)
        self.DeclareVectorOutputPort(
            "ranges", 4, prerequisites_of_calc={ranges.ticket()},
            calc=lambda context, out: _returns(ranges.Eval(context), low, high,
                                               out.get_mutable_value()))


@kernel
def _within(reading, bound, strict, out):
    """out = ``reading`` if every |reading_i| is within ``bound_i`` (below it when
    ``strict``), else all NaN (a NaN is within no bound)."""
    for i in range(reading.size):
        size = abs(reading[i])
        if not (size < bound[i] if strict else size <= bound[i]):
            out[:] = math.nan
            return
    out[:] = reading


@kernel
def _returns(ranges, low, high, out):
    """m: out = each reading in [low, high], the others +inf (no return)."""
    for i in range(ranges.size):
        out[i] = ranges[i] if ranges[i] >= low and ranges[i] <= high else NO_RETURN


