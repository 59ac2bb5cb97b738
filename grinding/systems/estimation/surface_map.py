"""The surface of the task's area as the radars see it: a height map with its uncertainty,
for the planner (scan, then plan)."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from grinding.planning.height_map import Grid, HeightMap
from grinding.systems.estimation import wall_fit
from grinding.systems.arguments import number
from grinding.model.arm_state import ArmState
from grinding.systems.estimation.wall_estimator import MIN_RANGE, MIN_RANGE_STD


class SurfaceMap(LeafSystem):
    r"""Every radar return, as a point of the wall in W, into a ``HeightMap`` of the area:
    per cell, the information-weighted mean of the heights seen in it (along the area's
    normal n, m) and its standard deviation.

    .. pydrake_system::

        name: SurfaceMap
        input_ports:
        - ranges
        - arm_state
        output_ports:
        - height_map

    **Ports.** ``ranges`` (4, m): radar i's range along +x_T from its origin o_i =
    (-setback, y_i, z_i) in T; a reading that is no range (the WallEstimator's rule: not
    a number in [``min_range``, ``max_range``]) is a dropout. ``arm_state`` (abstract
    ``ArmState``): the tool frame T's pose. ``height_map`` (abstract ``HeightMap`` of
    ``grid``): the map so far.

    **Update**, at each period whose sample differs from the last one taken in: each
    return's point p = p_WT + R_WT (o_i + r_i x), its pose taken ``sample_delay_s`` earlier
    (p_WT - delay v_WT), into its cell with the weight 1 / sigma^2, sigma =
    max(``range_noise_std``, MIN_RANGE_STD). A reading of the encoders that is not finite
    takes nothing in. Discrete state: [information (cells), eta (cells), the last sample
    (4)], cells row-major (i along u, j along v).

    Arguments: ``setback`` (m) and ``radar_yz`` (4x2, m): the radars' origins in T;
    ``grid`` (``grinding.planning.height_map.Grid``); ``range_noise_std`` (m, >= 0);
    ``sample_delay_s`` (s, >= 0); ``control_period_s`` (s, > 0); ``min_range``,
    ``max_range`` (m).
    """

    def __init__(self, setback, radar_yz, grid: Grid, range_noise_std=0.0,
                 sample_delay_s=1e-3, control_period_s=1e-3, min_range=MIN_RANGE,
                 max_range=1.0):
        super().__init__()
        self._setback = number(setback, "setback", minimum=0.0, unit="m")
        yz = np.asarray(radar_yz, dtype=float)
        if yz.shape != (4, 2) or not np.all(np.isfinite(yz)):
            raise ValueError(f"radar_yz must be a finite 4x2 array of (y, z) in m, "
                             f"got {radar_yz!r}")
        self._o_T = np.c_[np.full(4, -self._setback), yz]
        self._grid = grid
        sigma = max(number(range_noise_std, "range_noise_std", minimum=0.0, unit="m"),
                    MIN_RANGE_STD)
        self._sigma = sigma
        self._delay = number(sample_delay_s, "sample_delay_s", minimum=0.0, unit="s")
        min_range = number(min_range, "min_range", above=0.0, unit="m")
        max_range = number(max_range, "max_range", above=min_range, unit="m")
        self._limits = np.zeros(17)
        self._limits[wall_fit.MIN_R], self._limits[wall_fit.MAX_R] = min_range, max_range
        self._n = grid.shape[0] * grid.shape[1]
        self._ranges = self.DeclareVectorInputPort(name="ranges", size=4)
        self._arm = self.DeclareAbstractInputPort(
            "arm_state", AbstractValue.Make(ArmState(np.zeros(6), np.zeros(6))))
        self._state = self.DeclareDiscreteState(np.r_[np.zeros(2 * self._n),
                                                      np.full(4, math.inf)])
        self.DeclarePeriodicDiscreteUpdateEvent(
            number(control_period_s, "control_period_s", above=0.0, unit="s"), 0.0,
            self._update)
        self.DeclareAbstractOutputPort(
            "height_map", lambda: AbstractValue.Make(HeightMap.empty(grid)), self._calc,
            prerequisites_of_calc={self.xd_ticket()})

    def _update(self, context, discrete_state):
        x = discrete_state.get_mutable_value(self._state)
        r = wall_fit.sanitised(self._limits, self._ranges.Eval(context))
        held = x[2 * self._n:]
        if np.array_equal(r, held):
            return
        held[:] = r
        arm = self._arm.Eval(context)
        returned = np.isfinite(r)
        if not (arm.finite and returned.any()):
            return
        p_WT = arm.p_WT - self._delay * arm.v_WT
        p_T = self._o_T[returned] + np.outer(r[returned], [1.0, 0.0, 0.0])
        view = HeightMap(self._grid, x[:self._n].reshape(self._grid.shape),
                         x[self._n:2 * self._n].reshape(self._grid.shape))
        view.add(p_T @ arm.R_WT.T + p_WT, self._sigma)  # in place, into the state

    def _calc(self, context, output):
        x = context.get_discrete_state(self._state).get_value()
        shape = self._grid.shape
        output.set_value(HeightMap(self._grid, x[:self._n].reshape(shape).copy(),
                                   x[self._n:2 * self._n].reshape(shape).copy()))
