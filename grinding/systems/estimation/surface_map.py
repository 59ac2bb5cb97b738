"""The surface of the task's area as the radars and the disc's contact see it: a height map
with its uncertainty, for the planner (scan, then plan)."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from grinding.planning.height_map import Grid, HeightMap
from grinding.systems.estimation import wall_fit
from grinding.systems.arguments import number, radar_mounts
from grinding.model.arm_state import ArmState
from grinding.systems.estimation.wall_estimator import MIN_RANGE, MIN_RANGE_STD


SUMS = 5
"""The HeightMap's per-cell arrays: information, eta, eta_a, eta_b, misses."""


class SurfaceMap(LeafSystem):
    r"""Every radar return, and the disc's face in contact, as points of the wall in W, into
    a ``HeightMap`` of the area: per cell, the information-weighted mean of the heights seen
    in it (along the area's normal n, m) and its standard deviation.

    .. pydrake_system::

        name: SurfaceMap
        input_ports:
        - ranges
        - arm_state
        - normal_force
        - stiffness
        - misfit
        output_ports:
        - height_map

    **Ports.** ``ranges`` (4, m): radar i's range along +x_T from its origin o_i =
    (-setback, y_i, z_i) in T; a reading that is no range (the WallEstimator's rule: not
    a number in [``min_range``, ``max_range``]) is a dropout. ``arm_state`` (abstract
    ``ArmState``): the tool frame T's pose. ``normal_force`` (1, N) and ``stiffness`` (1,
    N/m): the NormalForceEstimator's. ``misfit`` (1, m): the WallEstimator's, how far the
    returns stray from the smooth surface it fits under the disc. ``height_map`` (abstract
    ``HeightMap`` of ``grid``): the map so far.

    **Update**, at each period whose sample differs from the last one taken in: each
    return's point p = p_WT + R_WT (o_i + r_i x), its pose taken ``sample_delay_s`` earlier
    (p_WT - delay v_WT), into its cell with the weight 1 / sigma^2, sigma =
    max(``range_noise_std``, MIN_RANGE_STD); each beam with no return counted as a miss
    where it crosses the area's plane (``HeightMap.add_misses``). In contact
    (``normal_force`` at least ``contact_force``), every ``contact_period_s``, the surface
    under the disc's centre: the face's centre sunk F / k into the pad,
    p = p_WT - (F / k) x_T, with sigma = sqrt((F / k)^2 + misfit^2 + MIN_RANGE_STD^2) (the
    sink's own size, and how far a smooth face stands off a surface that waves under it).
    A reading of the encoders that is not finite takes nothing in.
    Discrete state: [information, eta, eta_a, eta_b, misses (cells each: ``HeightMap``),
    the last sample (4), the last contact point's time (s)], cells row-major (i along u, j
    along v).

    Arguments: ``setback`` (m) and ``radar_yz`` (4x2, m): the radars' origins in T;
    ``grid`` (``grinding.planning.height_map.Grid``); ``range_noise_std`` (m, >= 0);
    ``sample_delay_s`` (s, >= 0); ``control_period_s`` (s, > 0); ``min_range``,
    ``max_range`` (m); ``contact_force`` (N, > 0); ``contact_period_s`` (s, > 0: the
    radars' sample period, so the face weighs against them as often).
    """

    def __init__(self, setback, radar_yz, grid: Grid, range_noise_std=0.0,
                 sample_delay_s=1e-3, control_period_s=1e-3, min_range=MIN_RANGE,
                 max_range=1.0, contact_force=1.0, contact_period_s=0.01):
        super().__init__()
        self._setback, yz = radar_mounts(setback, radar_yz)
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
        self._contact = number(contact_force, "contact_force", above=0.0, unit="N")
        self._contact_period = number(contact_period_s, "contact_period_s", above=0.0,
                                      unit="s")
        self._n = grid.shape[0] * grid.shape[1]
        self._ranges = self.DeclareVectorInputPort(name="ranges", size=4)
        self._arm = self.DeclareAbstractInputPort(
            "arm_state", AbstractValue.Make(ArmState(np.zeros(6), np.zeros(6))))
        self._force = self.DeclareVectorInputPort(name="normal_force", size=1)
        self._stiffness = self.DeclareVectorInputPort(name="stiffness", size=1)
        self._misfit = self.DeclareVectorInputPort(name="misfit", size=1)
        self._state = self.DeclareDiscreteState(np.r_[np.zeros(SUMS * self._n),
                                                      np.full(4, math.inf), -math.inf])
        self.DeclarePeriodicDiscreteUpdateEvent(
            number(control_period_s, "control_period_s", above=0.0, unit="s"), 0.0,
            self._update)
        self.DeclareAbstractOutputPort(
            "height_map", lambda: AbstractValue.Make(HeightMap.empty(grid)), self._calc,
            prerequisites_of_calc={self.xd_ticket()})

    def _update(self, context, discrete_state):
        x = discrete_state.get_mutable_value(self._state)
        r = wall_fit.sanitised(self._limits, self._ranges.Eval(context))
        held, t_contact = x[SUMS * self._n:SUMS * self._n + 4], x[-1]
        t = context.get_time()
        new = not np.array_equal(r, held)
        touching = t - t_contact >= self._contact_period - 1e-9 \
            and self._force.Eval(context)[0] >= self._contact  # (False for NaN)
        if not (new or touching):
            return
        held[:] = r
        arm = self._arm.Eval(context)
        if not arm.finite:
            return
        view = HeightMap(self._grid, *self._sums(x))  # in place, into the state
        returned = np.isfinite(r)
        if new:
            p_WT = arm.p_WT - self._delay * arm.v_WT
            if returned.any():
                p_T = self._o_T[returned] + np.outer(r[returned], [1.0, 0.0, 0.0])
                view.add(p_T @ arm.R_WT.T + p_WT, self._sigma)
            if not returned.all():
                dark = self._o_T[~returned] @ arm.R_WT.T + p_WT  # the beams' origins
                view.add_misses(dark, np.tile(arm.R_WT[:, 0], (len(dark), 1)))
        k = self._stiffness.Eval(context)[0] if touching else math.nan
        if k > 0.0:  # (False for NaN)
            sink = self._force.Eval(context)[0] / k
            misfit = self._misfit.Eval(context)[0]
            sigma = math.sqrt(sink**2 + (misfit if math.isfinite(misfit) else 0.0)**2
                              + MIN_RANGE_STD**2)
            view.add(arm.p_WT - sink * arm.R_WT[:, 0], sigma)
            x[-1] = t

    def _sums(self, x):
        """The map's sums (``HeightMap``), views into the state ``x``."""
        n, shape = self._n, self._grid.shape
        return [x[k * n:(k + 1) * n].reshape(shape) for k in range(SUMS)]

    def _calc(self, context, output):
        x = context.get_discrete_state(self._state).get_value()
        output.set_value(HeightMap(self._grid, *(s.copy() for s in self._sums(x))))
