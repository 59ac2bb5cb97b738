"""The timeline of a plan made during the run (``grinding.planning.surface_raster.SurfacePlan``)
for the trajectory source: its legs, each rest to rest along a polyline that follows the
surface, chained after the trajectory's own waypoints.

A leg's targets P_0 .. P_m lie on a curve over the chord from P_0 to P_m: the tcp runs the
chord with the trajectory source's jerk-limited rest-to-rest profile s(t) (one straight
segment, ``plan_segment``) and leaves it along the offset direction n (the map's normal,
made perpendicular to the chord) by g(s), the natural cubic spline through the targets'
offsets g_i at their s_i:

    r = P_0 + s u + g(s) n,   dr = ds (u + g' n),   ddr = dds (u + g' n) + ds^2 g'' n.

The chord's limits are the task's divided by sqrt(1 + max g'^2), so the speed stays within
v_max (the offset's curvature adds ds^2 g'' to the acceleration: 0.02 m/s^2 at 0.1 m/s over
a 2 1/m wave). The disc's normal along a leg is interpolated linearly in s between the
targets' and normalized; on the straight connector to a leg that starts elsewhere, it is
that leg's first.
"""

from __future__ import annotations

import bisect
import math

import numpy as np
from scipy.interpolate import CubicSpline

_SAME_S = 1e-6
"""m: targets of a leg closer than this along its chord are one."""


class _Offset:
    """g(s), g'(s), g''(s) of a natural cubic spline (knots ``x``, coefficients ``c`` (4, m),
    scipy's: highest power first)."""

    def __init__(self, s, g):
        spline = CubicSpline(s, g, bc_type="natural")
        self.x, self.c = spline.x.tolist(), spline.c.T.tolist()

    def at(self, s):
        k = min(max(bisect.bisect_right(self.x, s) - 1, 0), len(self.c) - 1)
        h = s - self.x[k]
        c3, c2, c1, c0 = self.c[k]
        return (c0 + h * (c1 + h * (c2 + h * c3)), c1 + h * (2 * c2 + 3 * h * c3),
                2 * c2 + 6 * h * c3)


class _Leg:
    """One rest-to-rest motion: ``segment`` (the trajectory source's, along the chord from
    ``p0``, unit ``u``), the ``offset`` along ``n`` (None: straight), the disc's normals at
    the targets' arc lengths ``s`` (``normals``)."""

    def __init__(self, segment, p0, u, offset, n, s, normals):
        self.segment, self.p0, self.u, self.offset, self.n = segment, p0, u, offset, n
        self.s, self.normals = s, normals
        self.duration = segment.duration

    def at(self, tau):
        p, v, a = self.segment.at(tau)
        if self.offset is None:
            return p, v, a
        s, ds, dds = (p - self.p0) @ self.u, v @ self.u, a @ self.u
        g, g1, g2 = self.offset.at(s)
        return (p + g * self.n, v + ds * g1 * self.n,
                a + (dds * g1 + ds * ds * g2) * self.n)

    def normal(self, tau):
        if len(self.s) == 1:
            return self.normals[0]
        p, _, _ = self.segment.at(tau)
        s = (p - self.p0) @ self.u
        n = np.array([np.interp(s, self.s, self.normals[:, i]) for i in range(3)])
        return n / math.sqrt(n @ n)


class PlanTimeline:
    """A plan's legs on the trajectory's clock, from ``t0`` (s): each leg departs when the one
    before arrives (no dwell: the plan clock holds a departure when the force asks).
    ``evaluate``, ``normal`` and ``next_departure`` take the clock's time tau (s);
    ``duration`` is the clock's time at the last arrival; ``round`` and ``final`` the last
    plan's taken in (``SurfacePlan``: a round may follow unless final)."""

    def __init__(self, legs, t0, round=0, final=True):
        self.legs, self.round, self.final = legs, round, final
        self.t_depart = np.cumsum([t0] + [leg.duration for leg in legs[:-1]]).tolist()
        self.duration = t0 + sum(leg.duration for leg in legs)
        self.end_W = legs[-1].at(legs[-1].duration)[0] if legs else None

    def __deepcopy__(self, memo):
        return self  # immutable: a context's copy may share it

    @classmethod
    def of(cls, plan, start, t0: float, limits, plan_segment) -> "PlanTimeline":
        """The timeline of ``plan``'s legs from the tcp at rest at ``start`` (m, W) at ``t0``:
        a straight connector before every leg that starts elsewhere than the last one ended.
        ``limits`` (v_max, a_max, j_max); ``plan_segment(index, p0, p1, limits)`` the
        trajectory source's straight rest-to-rest segment."""
        legs, here, n_W = [], np.asarray(start, float), np.asarray(plan.offset_W, float)
        for points, normals in plan.legs:
            points, normals = np.asarray(points, float), np.asarray(normals, float)
            if np.linalg.norm(points[0] - here) > _SAME_S:
                legs.append(_straight(len(legs), here, points[0], normals[0], limits,
                                      plan_segment))
            legs.append(_curved(len(legs), points, normals, n_W, limits, plan_segment))
            here = points[-1]
        return cls(legs, t0, plan.round, plan.final)

    def then(self, plan, limits, plan_segment) -> "PlanTimeline":
        """This timeline with ``plan``'s legs (the next round) after its end, from where
        it ends; the legs before keep their times."""
        more = PlanTimeline.of(plan, self.end_W, self.duration, limits, plan_segment)
        return PlanTimeline(self.legs + more.legs, self.t_depart[0], plan.round, plan.final)

    def _index(self, tau):
        return bisect.bisect_right(self.t_depart, tau) - 1

    def evaluate(self, tau):
        """(r, dr, ddr) at the clock's time tau (s) >= t0: three arrays (3,)."""
        i = self._index(tau)
        leg = self.legs[max(i, 0)]
        t = tau - self.t_depart[max(i, 0)]
        if t >= leg.duration:
            return leg.at(leg.duration)[0], np.zeros(3), np.zeros(3)
        return leg.at(max(t, 0.0))

    def normal(self, tau):
        """The disc's unit normal (W) the plan asks at tau (s)."""
        i = max(self._index(tau), 0)
        leg = self.legs[i]
        return leg.normal(min(max(tau - self.t_depart[i], 0.0), leg.duration))

    def next_departure(self, tau) -> float:
        """The first departure at or after tau (s); inf if none (the last leg is under way
        or the plan has ended)."""
        k = bisect.bisect_left(self.t_depart, tau)
        return self.t_depart[k] if k < len(self.t_depart) else math.inf


def _straight(index, p0, p1, normal, limits, plan_segment):
    d = p1 - p0
    return _Leg(plan_segment(index, p0, p1, limits), p0, d / np.linalg.norm(d), None, None,
                np.zeros(1), np.asarray([normal]))


def _curved(index, points, normals, n_W, limits, plan_segment):
    """The leg through ``points`` (k x 3) over its chord, offset along ``n_W`` made
    perpendicular to the chord; straight where the offsets are all zero."""
    p0, p1 = points[0], points[-1]
    u = (p1 - p0) / np.linalg.norm(p1 - p0)
    n = n_W - (n_W @ u) * u
    n /= np.linalg.norm(n)
    s = (points - p0) @ u
    # Targets ahead of the last one kept by more than _SAME_S, and the leg's end, its last
    # target, in place of any kept within _SAME_S before it (a step-over whose last two
    # targets coincide): the spline's knots rise strictly.
    keep = [0]
    for k in range(1, len(s) - 1):
        if s[k] > s[keep[-1]] + _SAME_S:
            keep.append(k)
    keep = [k for k in keep if s[k] < s[-1] - _SAME_S] + [len(s) - 1]
    s, g, normals = s[keep], (points[keep] - p0) @ n, normals[keep]
    if len(s) < 3 or np.all(np.abs(g) < 1e-12):
        return _Leg(plan_segment(index, p0, p1, limits), p0, u, None, None, s, normals)
    offset = _Offset(s, g)
    fine = np.linspace(0.0, s[-1], 200)
    slope = max(abs(offset.at(x)[1]) for x in fine)
    scale = 1.0 / math.sqrt(1.0 + slope * slope)
    segment = plan_segment(index, p0, p0 + s[-1] * u, np.asarray(limits) * scale)
    return _Leg(segment, p0, u, offset, n, s, normals)
