"""The wall's edge from the radars: the slide stops with the disc on the wall they have seen."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from grinding.compiled import kernel
from grinding.model import arm_terms
from grinding.model.arm_state import ArmState
from grinding.systems.arguments import number, radar_mounts
from grinding.systems.estimation.wall_estimator import MIN_RANGE

NO_EDGE = [math.nan] * 3 + [0.0] * 3
"""The edge state before any edge is seen: (e, u) = (NaN, 0)."""


class EdgeStop(LeafSystem):
    r"""The position reference (r_d, dr_d, ddr_d), pulled back along the wall so the disc stays
    on the wall the radars have seen: a leading radar dark in contact is the wall's edge.

    .. pydrake_system::

        name: EdgeStop
        input_ports:
        - ranges
        - arm_state
        - t_impact
        - r_d
        - dr_d
        - ddr_d
        output_ports:
        - r_d
        - dr_d
        - ddr_d
        - edge

    **Ports.** ``ranges`` (4, m): the radars' readings along +x_T from their origins
    o_i = (-setback, y_i, z_i) in T; a return is a number in [``min_range``, ``max_range``],
    anything else (NaN, inf, a sentinel, 0) is no return. ``arm_state`` (abstract
    ``ArmState``): the tool frame T's pose X_WT from the encoders (not finite: nothing is
    learnt that period). ``t_impact`` (1, s): the force loop's contact time, NaN out of
    contact. ``r_d``, ``dr_d``, ``ddr_d`` (3 each; m, m/s, m/s^2, in W): the trajectory's
    reference. Outputs: the reference pulled back by c along the edge's outward direction
    u, r_d - c u, dr_d - c' u, ddr_d - c'' u (the input itself, bit for bit, until an edge is
    seen); ``edge`` (4): the edge as a line in the wall, its outward direction u (3, unit, in
    W; zeros before any edge) and the tcp's farthest allowed position along it, u . e - R + o
    (m; NaN before any edge); state.

    **The edge.** The disc slides in contact (``t_impact`` finite) along the reference's
    velocity in the disc's plane, v = (I - x_T x_T^T) dr_d. A radar leads when its origin
    lies ahead of the tcp, (R_WT o_i) . v > 0. When a leading radar has had no return for
    ``dark_s`` while two others or more return, the wall ends between its last return and
    the wall it no longer sees (a step or a recess still returns; a dropout of all four is
    the supervisor's): the edge passes through e, the last point it returned from,
    p_WT + R_WT (o_i + r_i x), normal to u = v / |v| in the wall. The wall does not move: the
    edge is kept (the latest one seen replaces it).

    **The pull-back.** The disc (radius ``disc_radius`` R) stays on the wall seen, hanging at
    most ``overhang`` o over its edge, when its centre is no farther than u . e - R + o along
    u (o > 0 grinds right up to the edge: with the rim on it, the edge's line gets nothing,
    ``grinding.planning.surface_raster.edge_overhang``). The reference's excess, taken 2 / w
    ahead on it, c* = max(0, u . (r_d + (2 / w) dr_d) - (u . e - R + o)), is taken off through a
    critically damped second order at ``bandwidth`` w (c'' = w^2 (c* - c) - 2 w c';
    semi-implicit Euler at the control period), so the reference stays smooth when the edge
    is found with the disc already past it (found ``dark_s`` late, while moving). The look
    ahead cancels the second order's lag behind a reference that runs on at a steady speed
    (2 / w times it): on an edge already known, the pull-back starts 2 v / w before the
    reference reaches it and the reference stops on it (at w = a_max / v_max, with the
    task's a_max). The slide stops on the edge's near side and goes on along it, and away
    from it, as the plan goes; c >= 0 stays 0 until an edge.

    State: per radar its last return point (3, m in W) and how long it has been dark (s);
    the edge (e, u); the pull-back (c, c').

    Arguments: ``setback`` (m, >= 0) and ``radar_yz`` (4x2, m): the radars' origins in T
    (``grinding.model.robot.radar_geometry``); ``disc_radius`` (m, > 0); ``overhang`` (m, in
    [0, disc_radius)); ``dark_s`` (s, > 0);
    ``bandwidth`` (rad/s, > 0); ``control_period_s`` (s, > 0); ``min_range``, ``max_range``
    (m, 0 < min_range < max_range): the readings a radar can give.
    """

    def __init__(self, setback, radar_yz, disc_radius, dark_s, bandwidth,
                 control_period_s=1e-3, min_range=MIN_RANGE, max_range=1.0, overhang=0.0):
        super().__init__()
        setback, yz = radar_mounts(setback, radar_yz)
        self._o_T = np.c_[np.full(4, -setback), yz]
        R = number(disc_radius, "disc_radius", above=0.0, unit="m")
        # m: how far behind the edge the disc's centre stops, R - o
        self._behind = R - number(overhang, "overhang", minimum=0.0, below=R, unit="m")
        self._dark_s = number(dark_s, "dark_s", above=0.0, unit="s")
        self._w = number(bandwidth, "bandwidth", above=0.0, unit="rad/s")
        self._h = number(control_period_s, "control_period_s", above=0.0, unit="s")
        self._min = number(min_range, "min_range", above=0.0, unit="m")
        self._max = number(max_range, "max_range", above=self._min, unit="m")
        self._constants = np.r_[self._behind, self._dark_s, self._w, self._h, self._min,
                                self._max, self._o_T.ravel()]
        self._ranges = self.DeclareVectorInputPort("ranges", 4)
        self._arm = self.DeclareAbstractInputPort(
            "arm_state", AbstractValue.Make(ArmState(np.zeros(6), np.zeros(6))))
        self._t_impact = self.DeclareVectorInputPort("t_impact", 1)
        self._ref = [self.DeclareVectorInputPort(name, 3) for name in ("r_d", "dr_d", "ddr_d")]
        self._radars = self.DeclareDiscreteState([math.nan] * 12 + [0.0] * 4)
        self._edge = self.DeclareDiscreteState(NO_EDGE)
        self._pull = self.DeclareDiscreteState(2)  # c (m), c' (m/s)
        self.DeclarePeriodicDiscreteUpdateEvent(self._h, 0.0, self._update)
        for k, name in enumerate(("r_d", "dr_d", "ddr_d")):
            self.DeclareVectorOutputPort(
                name, 3, lambda context, out, k=k: out.SetFromVector(self._output(context, k)),
                prerequisites_of_calc={self._ref[k].ticket(), self._ref[0].ticket(),
                                       self._ref[1].ticket(), self.xd_ticket()})
        self.DeclareVectorOutputPort("edge", 4, self._edge_output,
                                     prerequisites_of_calc={self.xd_ticket()})
        # Loaded (compiled, or from numba's cache) now, not when the first edge is found: the
        # argument types of _output's call (the state read-only, the inputs writable).
        no_edge = np.array(NO_EDGE)
        no_edge.flags.writeable = False
        _pull_acceleration(no_edge, np.zeros(3), np.zeros(3), 0.0, 0.0, self._w, self._behind)

    def _output(self, context, k: int) -> np.ndarray:
        """The reference's derivative ``k`` (0, 1, 2) pulled back: minus c, c', c'' along u."""
        reference = self._ref[k].Eval(context)
        c, dc = context.get_discrete_state(self._pull).get_value()
        if k < 2:
            pull = (c, dc)[k]
            if not pull:
                return reference
            return reference - pull * context.get_discrete_state(self._edge).get_value()[3:]
        e_u = context.get_discrete_state(self._edge).get_value()
        if not (c or dc or math.isfinite(e_u[0])):
            return reference  # c'' = w^2 (0 - 0) - 2 w 0: nothing to pull before an edge
        pull = _pull_acceleration(e_u, self._ref[0].Eval(context), self._ref[1].Eval(context),
                                  c, dc, self._w, self._behind)
        return reference - pull * e_u[3:] if pull else reference

    def _edge_output(self, context, out):
        e_u = context.get_discrete_state(self._edge).get_value()
        u = e_u[3:]
        out.SetFromVector(np.r_[u, u @ e_u[:3] - self._behind if math.isfinite(e_u[0])
                                else math.nan])

    def _update(self, context, discrete_state):
        # discrete_state enters holding the current state (Drake's); the kernel updates it.
        arm = self._arm.Eval(context)
        _update(discrete_state.get_mutable_value(self._radars),
                discrete_state.get_mutable_value(self._edge),
                discrete_state.get_mutable_value(self._pull), self._ranges.Eval(context),
                arm.finite, arm.terms, self._t_impact.Eval(context)[0],
                self._ref[0].Eval(context), self._ref[1].Eval(context), self._constants)


@kernel
def _excess(e_u, r_d, dr_d, w, R):
    """m: c*, how far the disc centre ``2 / w`` ahead on the reference, r_d + (2 / w) dr_d,
    lies past u . e - R along the edge ``e_u`` = (e, u) (finite) (0 if not); R here is the
    disc's radius less its overhang."""
    lead = 2.0 / w
    along = 0.0
    for j in range(3):
        along += e_u[3 + j] * (r_d[j] + lead * dr_d[j] - e_u[j])
    return max(0.0, along + R)


@kernel
def _pull_acceleration(e_u, r_d, dr_d, c, dc, w, R):
    """m/s^2: c'' = w^2 (c* - c) - 2 w c', c* of the edge ``e_u`` (0 before any edge)."""
    excess = _excess(e_u, r_d, dr_d, w, R) if np.isfinite(e_u[0]) else 0.0
    return w * w * (excess - c) - 2.0 * w * dc


@kernel
def _update(radars, e_u, pull, ranges, finite, a, t_impact, r_d, dr_d, constants):
    """One period, in place on the state (the class's docstring): ``radars`` [last return
    points (4x3, m in W), dark time (4, s)], the edge ``e_u`` (6), the pull-back ``pull``
    (c, c') from the readings ``ranges`` (4, m), the ArmState's terms ``a`` (used if
    ``finite``), ``t_impact`` (s), the reference r_d, dr_d (3 each, W). constants: [the
    disc's radius less the overhang R - o, dark_s, bandwidth w, period h, min_range,
    max_range, the radars' origins o_T (4x3, m, row-major)]."""
    R, dark_s, w, h, low, high = constants[:6]
    o_T = constants[6:18].reshape(4, 3)
    returns = np.empty(4, np.bool_)
    for i in range(4):
        returns[i] = ranges[i] >= low and ranges[i] <= high  # NaN: not
        radars[12 + i] = 0.0 if returns[i] else radars[12 + i] + h
    if finite:
        R_WT, p_WT = arm_terms.R_WT(a), arm_terms.p_WT(a)
        for i in range(4):
            if returns[i]:
                hit = (o_T[i, 0] + ranges[i], o_T[i, 1], o_T[i, 2])
                for j in range(3):
                    radars[3 * i + j] = p_WT[j] + (R_WT[j, 0] * hit[0] + R_WT[j, 1] * hit[1]
                                                   + R_WT[j, 2] * hit[2])
        _found_edge(radars, returns, np.isfinite(t_impact), R_WT, dr_d, o_T, dark_s, h, e_u)
    excess = _excess(e_u, r_d, dr_d, w, R) if np.isfinite(e_u[0]) else 0.0
    c, dc = pull[0], pull[1]
    if excess > 0.0 or c != 0.0 or dc != 0.0:
        dc += h * (w * w * (excess - c) - 2.0 * w * dc)
        pull[0], pull[1] = c + h * dc, dc


@kernel
def _found_edge(radars, returns, in_contact, R_WT, dr_d, o_T, dark_s, h, e_u):
    """Writes into ``e_u`` the edge (e, u) a leading radar has just found (the class's
    docstring), if one has."""
    if not in_contact or returns.sum() < 2:  # two others or more must see the wall
        return
    along_x = R_WT[0, 0] * dr_d[0] + R_WT[1, 0] * dr_d[1] + R_WT[2, 0] * dr_d[2]
    v = np.empty(3)
    for j in range(3):
        v[j] = dr_d[j] - along_x * R_WT[j, 0]  # in the disc's plane
    speed = np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if speed == 0.0:
        return
    u = v / speed
    best, nearest = -1, np.inf
    for i in range(4):
        ahead = 0.0
        for j in range(3):
            ahead += (R_WT[j, 0] * o_T[i, 0] + R_WT[j, 1] * o_T[i, 1]
                      + R_WT[j, 2] * o_T[i, 2]) * v[j]
        dark = radars[12 + i]
        if (ahead > 0.0 and dark >= dark_s - 1e-9 and dark - h < dark_s - 1e-9
                and np.isfinite(radars[3 * i])):
            along = radars[3 * i] * u[0] + radars[3 * i + 1] * u[1] + radars[3 * i + 2] * u[2]
            if along < nearest:  # the nearest edge along the slide
                best, nearest = i, along
    if best >= 0:
        e_u[:3] = radars[3 * best:3 * best + 3]
        e_u[3:] = u


__all__ = ["EdgeStop"]
