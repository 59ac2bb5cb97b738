"""Jerk-limited Cartesian reference for the tool centre point (paper, Section II-B)."""

import bisect
import dataclasses
import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem
from ruckig import (
    InputParameter,
    Result,
    Ruckig,
    RuckigError,
    Synchronization,
    Trajectory,
)

from grinding.planning.surface_raster import SurfacePlan
from grinding.systems.arguments import number
from grinding.compiled import kernel
from grinding.systems.paper.plan_timeline import PlanTimeline

# Floor for the per-axis limits, relative to the Cartesian limit, for an axis that does
# not move in a segment. ruckig 0.19.4 accepts zero limits (it checks >= 0), but the floor
# avoids relying on that; a rest-to-rest axis with zero displacement stays exactly still
# whatever its limits.
_IDLE_AXIS_LIMIT = 1e-12
# A segment whose samples leave the straight line by more than this (m) is rejected.
_LINE_TOL_M = 1e-9


@dataclasses.dataclass(frozen=True)
class _Segment:
    """A rest-to-rest constant-jerk profile of 7 phases along a straight line, copied out of
    ruckig: p(tau) = p_start + s(tau) u with u the unit direction and s the arc length.

    ruckig's objects are not kept: a LeafSystem with output ports is never freed, and
    nanobind then warns at exit about every ruckig object it still holds.
    """

    t: list  # (8,) phase start times (s) from departure; t[-1] is the duration.
    s: list  # (8,) arc length at each phase start (m).
    ds: list  # (8,) speed (m/s).
    dds: list  # (8,) acceleration along u (m/s^2).
    jerk: list  # (7,) constant jerk along u in each phase (m/s^3).
    p_start: np.ndarray  # (3,) m
    u: np.ndarray  # (3,) unit direction

    @property
    def duration(self):
        return self.t[-1]

    @staticmethod
    def from_ruckig(trajectory, where, p_start, u):
        profiles = trajectory.profiles[0]  # one section: no intermediate positions.
        times = [np.array(profile.t) for profile in profiles]
        synchronised = all(np.array_equal(t, times[0]) for t in times)
        plain = all(pr.brake.duration == 0.0 and pr.accel.duration == 0.0 for pr in profiles)
        if not (synchronised and plain):
            raise RuntimeError(f"ruckig did not phase-synchronise {where}")
        # The axes move in proportion (phase synchronisation): read the profile off the axis
        # that moves most, scaled to the arc length.
        i = int(np.argmax(np.abs(u)))
        profile, scale = profiles[i], 1.0 / u[i]
        return _Segment(
            t=np.concatenate([[0.0], np.cumsum(times[0])]).tolist(),
            s=[(x - p_start[i]) * scale for x in profile.p],
            ds=[x * scale for x in profile.v], dds=[x * scale for x in profile.a],
            jerk=[x * scale for x in profile.j], p_start=p_start.copy(), u=u.copy())

    def row(self):
        """The segment as one row of ``_ROW`` floats: t, s, ds, dds (8 each), jerk (7),
        p_start, u (3 each)."""
        return np.concatenate([self.t, self.s, self.ds, self.dds, self.jerk, self.p_start,
                               self.u])

    def at(self, tau):
        """(p, v, a) at time tau (s) after departure, 0 <= tau <= duration."""
        out = np.empty((3, 3))
        _segment_into(self.row(), tau, out)
        return out[0], out[1], out[2]


_ROW = 45


@kernel
def _segment_into(row, tau, out):
    """out = [p; v; a] (3x3) of the segment ``row`` (``_Segment.row``) at tau (s) after
    departure: the constant-jerk phase k that holds tau, from its start's state."""
    k = min(max(np.searchsorted(row[:8], tau, side="right") - 1, 0), 6)
    h = tau - row[k]
    s, ds, dds, j = row[8 + k], row[16 + k], row[24 + k], row[32 + k]
    arc = s + h * (ds + h * (dds / 2.0 + h * j / 6.0))
    speed = ds + h * (dds + h * j / 2.0)
    acceleration = dds + h * j
    for i in range(3):
        u = row[42 + i]
        out[0, i] = row[39 + i] + arc * u
        out[1, i] = speed * u
        out[2, i] = acceleration * u


@kernel
def _plan_into(t, t_depart, rows, waypoints, out):
    """out = [r; dr; ddr] (3x3) of the plan at time t (``TrajectorySource.evaluate``)."""
    i = np.searchsorted(t_depart, t, side="right") - 1
    if i < 0 or t - t_depart[i] >= rows[i, 7]:
        out[:, :] = 0.0
        out[0] = waypoints[0] if i < 0 else waypoints[i + 1]
    else:
        _segment_into(rows[i], t - t_depart[i], out)


def _timetable(segments, delay, dwell):
    """(t_depart (n,), t_arrive (n + 1,), duration), s: each segment's departure and each
    waypoint's arrival time (element 0 is 0) after ``delay``, with ``dwell[i]`` held at
    waypoint i + 1."""
    t_depart, t_arrive = np.empty(len(segments)), np.zeros(len(segments) + 1)
    t = delay
    for i, segment in enumerate(segments):
        t_depart[i] = t
        t += segment.duration
        t_arrive[i + 1] = t
        t += dwell[i]
    return t_depart, t_arrive, t


def _non_negative_array(name, value, shape):
    try:
        x = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of shape {shape}, got {value!r}") from None
    if x.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got shape {x.shape}")
    if not (np.all(np.isfinite(x)) and np.all(x >= 0.0)):
        raise ValueError(f"{name} must be finite and non-negative, got {value!r}")
    return x


class TrajectorySource(LeafSystem):
    """Trapezoidal trajectory generator with continuous acceleration through waypoints.

    The paper's position loop, eq. (8), takes the desired position, velocity and
    acceleration r_d, dr_d, ddr_d of the end effector "from the trapezoidal trajectory
    generator with continuous acceleration as detailed in [54]" (Section II-B). This source
    produces them for the tool centre point in the world frame W: a jerk-limited
    ("7-phase") profile that moves rest to rest along the straight line between each pair
    of consecutive waypoints: first the approach to the wall, then the path on it.

    Each segment is one offline ruckig computation with three degrees of freedom. The
    per-axis limits are the Cartesian limits scaled by the direction cosines,
    ``v_max |d_i| / |d|`` (likewise for a and j), with phase synchronization. So all three
    axes follow the same normalised profile, the motion stays on the line, and the norms
    of the Cartesian velocity, acceleration and jerk reach at most v_max, a_max, j_max.
    The constructor checks this on each segment. ruckig's ``intermediate_positions`` is not
    used (it calls a cloud service); the segments are chained instead.

    Timeline: at rest on ``waypoints[0]`` for ``start_delay_s``, then segment i, then at
    rest on ``waypoints[i+1]`` for ``dwell_s[i]``, and so on; after the end, at rest on the
    last waypoint. ``evaluate(tau)`` gives the profile at time tau of this timeline, a pure
    function; ``duration()`` and ``arrival_times()`` are on it too.

    **Pause.** The outputs follow an internal clock tau = t - lag, which stops while the
    ``pause`` input is 1: a periodic update every ``control_period_s`` samples ``pause``;
    at the first sample t_k with pause >= 0.5 the clock holds tau_hold = t_k - lag, and
    the outputs are ``r_d`` = r(tau_hold), ``dr_d`` = ``ddr_d`` = 0 (the tool is held where
    the plan had got to); at the first sample t_k with pause < 0.5 the clock runs again
    from tau_hold (lag <- t_k - tau_hold), so the rest of the plan is shifted by the time
    paused. Never paused, tau = t and the outputs are exactly ``evaluate(t)``. State (in
    the context): [lag (s), tau_hold (s, NaN while running)], and the outputs.

    **The outputs are discrete state**, sampled at the control period: the update at t_k
    writes the plan's values at the next sample t_k+1 (the plan is known ahead), an
    initialization event those at the start. So at every sample time the outputs equal
    the plan at that time, computed once per period, without depending on the context's
    time (between samples they hold the next sample's values).

    **Hold.** While the ``hold`` input is 1 the plan does not set off again: the clock runs
    (a motion under way ends, a dwell runs out) up to the next departure and stops there.
    The plan clock holds the departure from the approach until the force is in its band, so
    a dwell that already waits long enough is not lengthened.

    **A plan made during the run** (``accepts_plan``): the waypoints are a scan; at their
    end the clock waits for the ``plan`` input (``grinding.planning.surface_raster.
    SurfacePlan``, from the SurfacePlanner), then runs its legs from there
    (``grinding.systems.paper.plan_timeline``: each rest to rest along a polyline on the
    surface), kept in the context's abstract state, taken in by a periodic unrestricted
    update (before the outputs' update of the same time reads it). A plan that is not
    ``final`` is continued: at its legs' end the clock waits again, for the next round
    (a plan of a higher ``round``, its legs run from there; a final one with no legs ends
    the path).

    .. pydrake_system::

        name: TrajectorySource
        input_ports:
        - pause
        - hold
        - plan
        output_ports:
        - r_d
        - dr_d
        - ddr_d
        - normal_ref
        - path_end
        - stage

    Input ports: ``pause`` (1): 1 stops the internal clock, 0 runs it (only sampled);
    ``hold`` (1): 1 holds the next departure (above); ``plan`` (abstract ``SurfacePlan``,
    only with ``accepts_plan``).

    Output ports (the 3-vectors expressed in the world frame W):

    - ``r_d``: desired tool centre point position p_WT (m).
    - ``dr_d``: desired velocity v_WT (m/s).
    - ``ddr_d``: desired acceleration a_WT (m/s^2).
    - ``normal_ref`` (3): the disc's unit normal the plan asks ``normal_lead_s`` ahead of
      the clock (the orientation command's lag), at the clock itself while it is held or
      paused (the disc stands still: the normal ahead is not the one under it); NaN where
      the plan gives none (the waypoints, the scan).
    - ``path_end`` (1, s): the time the path ends as planned now (its duration plus the
      time held), +inf while held or waiting for a plan or its next round; once ended,
      when it did.
    - ``stage`` (1): 0 on the scan, 1 at its end waiting for the plan, 2 on the plan, 3
      at the end of a round of it that is not final, waiting for the next (a trajectory
      of waypoints alone: 2 throughout).

    Args:
        waypoints: N >= 2 points p_WT (m), shape (N, 3); consecutive points must differ.
        v_max: limit on the Cartesian speed (m/s), > 0; or one per segment (N - 1); a
            plan's legs move at the first.
        a_max: limit on the Cartesian acceleration norm (m/s^2), > 0.
        j_max: limit on the Cartesian jerk norm (m/s^3), > 0.
        dwell_s: N-1 times (s, >= 0) to wait at rest after reaching waypoints 1..N-1;
            zeros when None.
        start_delay_s: time (s, >= 0) at rest on waypoints[0] before the first segment.
        control_period_s: period (s, > 0) at which ``pause`` is sampled.
        accepts_plan: whether the waypoints are a scan the ``plan`` input continues.
        normal_lead_s: how far ahead (s, >= 0) ``normal_ref`` looks.

    Raises:
        ValueError: on a bad argument (the message names it).
        RuntimeError: if ruckig fails on a segment or leaves its straight line.
    """

    def __init__(self, waypoints, v_max, a_max, j_max, dwell_s=None, start_delay_s=0.0,
                 control_period_s=1e-3, accepts_plan=False, normal_lead_s=0.0):
        super().__init__()
        try:
            points = np.array(waypoints, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(
                f"waypoints must be a sequence of N >= 2 points of 3 floats, got {waypoints!r}"
            ) from None
        if points.ndim != 2 or points.shape[0] < 2 or points.shape[1] != 3:
            raise ValueError(
                f"waypoints must have shape (N, 3) with N >= 2, got shape {points.shape}"
            )
        if not np.all(np.isfinite(points)):
            raise ValueError("waypoints must be finite")
        lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
        if np.any(lengths == 0.0):
            i = int(np.flatnonzero(lengths == 0.0)[0])
            raise ValueError(
                f"waypoints[{i}] and waypoints[{i + 1}] coincide; consecutive waypoints "
                "must differ (use dwell_s to wait at a point)"
            )
        n_seg = points.shape[0] - 1
        speeds = np.ravel(np.asarray(v_max, dtype=object))
        if len(speeds) not in (1, n_seg):
            raise ValueError(f"v_max must be one speed or {n_seg}, one per segment, got "
                             f"{v_max!r}")
        speeds = [number(v, "v_max", above=0.0, unit="m/s") for v in speeds]
        limits = np.array([
            speeds[0],
            number(a_max, "a_max", above=0.0, unit="m/s^2"),
            number(j_max, "j_max", above=0.0, unit="m/s^3"),
        ])
        dwell = (
            np.zeros(n_seg)
            if dwell_s is None
            else _non_negative_array("dwell_s", dwell_s, (n_seg,))
        )
        delay = number(start_delay_s, "start_delay_s", minimum=0.0, unit="s")

        self._waypoints = points
        self._limits = limits
        self._segments = [
            self._plan_segment(i, points[i], points[i + 1],
                               np.r_[speeds[min(i, len(speeds) - 1)], limits[1:]])
            for i in range(n_seg)
        ]
        self._t_depart, self._t_arrive, self._duration = _timetable(self._segments, delay, dwell)
        self._rows = np.array([segment.row() for segment in self._segments])

        self._pause_port = self.DeclareVectorInputPort(name="pause", size=1)
        self._hold_port = self.DeclareVectorInputPort(name="hold", size=1)
        self._h = number(control_period_s, "control_period_s", above=0.0, unit="s")
        self._lead = number(normal_lead_s, "normal_lead_s", minimum=0.0, unit="s")
        # [lag (s): time lost to pauses; tau_hold (s): the held clock, NaN while running]
        self._clock_index = self.DeclareDiscreteState(np.array([0.0, np.nan]))
        # Default values: the plan at t = 0, so that the other blocks' initialization events
        # (which read these outputs before this one's own) see the start of the plan.
        self._output_indices = [self.DeclareDiscreteState(value) for value in self.evaluate(0.0)]
        self._plan_index = None
        if accepts_plan:
            self._plan_port = self.DeclareAbstractInputPort(
                "plan", AbstractValue.Make(SurfacePlan()))
            # [the PlanTimeline, or None before the plan]: a list, as newer pydrake cannot
            # hold a bare None in an AbstractValue
            self._plan_index = self.DeclareAbstractState(AbstractValue.Make([None]))
            self.DeclarePeriodicUnrestrictedUpdateEvent(self._h, 0.0, self._take_plan)
        # [normal_ref (3)], [path_end], [stage], as of the outputs' sample
        self._progress_indices = [self.DeclareDiscreteState(value) for value in (
            np.full(3, np.nan), [math.inf if accepts_plan else self._duration],
            [0.0 if accepts_plan else 2.0])]
        self.DeclareInitializationDiscreteUpdateEvent(update=self._initialize_outputs)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._h, offset_sec=0.0, update=self._update_clock)
        for name, index in zip(("r_d", "dr_d", "ddr_d", "normal_ref", "path_end", "stage"),
                               self._output_indices + self._progress_indices):
            self.DeclareStateOutputPort(name, index)

    @staticmethod
    def _plan_segment(index, p_start, p_end, limits):
        """One rest-to-rest ruckig trajectory on the line p_start -> p_end."""
        d = p_end - p_start
        u = d / np.linalg.norm(d)
        v_max, a_max, j_max = limits
        cosines = np.abs(u)
        inp = InputParameter(3)
        inp.current_position = p_start.tolist()
        inp.current_velocity = [0.0] * 3
        inp.current_acceleration = [0.0] * 3
        inp.target_position = p_end.tolist()
        inp.target_velocity = [0.0] * 3
        inp.target_acceleration = [0.0] * 3
        inp.max_velocity = np.maximum(v_max * cosines, _IDLE_AXIS_LIMIT * v_max).tolist()
        inp.max_acceleration = np.maximum(a_max * cosines, _IDLE_AXIS_LIMIT * a_max).tolist()
        inp.max_jerk = np.maximum(j_max * cosines, _IDLE_AXIS_LIMIT * j_max).tolist()
        inp.synchronization = Synchronization.Phase
        trajectory = Trajectory(3)
        where = f"segment {index} ({p_start.tolist()} -> {p_end.tolist()})"
        try:
            result = Ruckig(3).calculate(inp, trajectory)
        except RuckigError as e:
            raise RuntimeError(f"ruckig rejected {where}: {e}".strip()) from e
        if result not in (Result.Working, Result.Finished):
            raise RuntimeError(f"ruckig failed on {where}: {result}")
        segment = _Segment.from_ruckig(trajectory, where, p_start, u)
        # Phase synchronisation must have kept the motion on the line, and the copied
        # profile must reproduce ruckig's: check both at every phase switch and halfway.
        phases = np.array(segment.t)
        times = np.union1d(phases, 0.5 * (phases[1:] + phases[:-1]))
        for t in times:
            expected = np.array(trajectory.at_time(t))
            if not np.allclose(np.array(segment.at(t)), expected, rtol=0.0, atol=1e-12):
                raise RuntimeError(f"copy of ruckig's profile disagrees on {where} at t = {t} s")
            e = expected[0] - p_start
            if np.linalg.norm(e - np.dot(e, u) * u) > _LINE_TOL_M:
                raise RuntimeError(f"ruckig left the straight line on {where} at t = {t} s")
        return segment

    def _update_clock(self, context, discrete_state):
        lag, tau_hold = context.get_discrete_state(self._clock_index).get_value().tolist()
        t = context.get_time()
        timeline = self._timeline(context)
        held = not math.isnan(tau_hold)
        tau = tau_hold if held else t - lag
        stop = self._stop(context, tau, timeline)
        # The next sample time as Drake's periodic event computes it, offset 0.
        t_next = (round(t / self._h) + 1) * self._h
        if not held and t_next - lag > stop:
            tau_hold = stop  # held there from the next sample on
        elif held and stop > tau_hold:
            lag, tau_hold = t - tau_hold, np.nan  # runs again from where it was held
        discrete_state.set_value(self._clock_index, [lag, tau_hold])
        self._write_outputs(context, discrete_state, t_next, lag, tau_hold, timeline)

    def _stop(self, context, tau, timeline):
        """The clock's time (s) the plan must not pass at tau: now when paused, the next
        departure when held, the scan's end while no plan came."""
        if self._pause_port.Eval(context)[0] >= 0.5:  # False for NaN: runs
            return tau
        stop = (self._duration if self._plan_index is not None and timeline is None
                else timeline.duration if timeline is not None and not timeline.final
                else math.inf)
        if self._hold_port.Eval(context)[0] >= 0.5:
            if timeline is not None and tau >= self._duration:
                stop = min(stop, timeline.next_departure(tau))
            else:
                k = bisect.bisect_left(self._t_depart, tau)
                stop = min(stop, self._t_depart[k] if k < len(self._t_depart) else math.inf)
        return stop

    def _initialize_outputs(self, context, discrete_state):
        lag, tau_hold = context.get_discrete_state(self._clock_index).get_value().tolist()
        self._write_outputs(context, discrete_state, context.get_time(), lag, tau_hold,
                            self._timeline(context))

    def _write_outputs(self, context, discrete_state, t, lag, tau_hold, timeline):
        held = not math.isnan(tau_hold)
        tau = tau_hold if held else t - lag
        on_plan = timeline is not None and tau >= self._duration
        values = timeline.evaluate(tau) if on_plan else self.evaluate(tau)
        if held:
            rest = np.zeros(3)
            values = values[0], rest, rest
        for index, value in zip(self._output_indices, values):
            discrete_state.set_value(index, value)
        normal_index, end_index, stage_index = self._progress_indices
        if timeline is not None:  # a clock that stands still asks for the normal it is at
            ahead = 0.0 if held else self._lead
            discrete_state.set_value(normal_index, timeline.normal(tau + ahead))
        total = (math.inf if timeline is not None and not timeline.final
                 else timeline.duration if timeline is not None
                 else self._duration if self._plan_index is None else math.inf)
        ended = context.get_discrete_state(end_index).GetAtIndex(0)
        if not (ended <= t and tau >= total):
            discrete_state.set_value(end_index, [math.inf if held else total + lag])
        stage = (2.0 if self._plan_index is None
                 else 0.0 if tau < self._duration else 1.0 if not on_plan
                 else 3.0 if not timeline.final and tau >= timeline.duration else 2.0)
        discrete_state.set_value(stage_index, [stage])

    def _timeline(self, context):
        """The plan's timeline taken in (``PlanTimeline``), or None."""
        if self._plan_index is None:
            return None
        return context.get_abstract_state(self._plan_index).get_value()[0]

    def _take_plan(self, context, state):
        timeline = self._timeline(context)
        plan = self._plan_port.Eval(context)
        if timeline is None and plan.legs:
            timeline = PlanTimeline.of(plan, self._waypoints[-1], self._duration,
                                       self._limits, self._plan_segment)
        elif timeline is not None and not timeline.final and plan.round > timeline.round:
            timeline = timeline.then(plan, self._limits, self._plan_segment)
        else:
            return
        state.get_mutable_abstract_state(self._plan_index).set_value([timeline])

    def duration(self):
        """Total time (s) from t = 0 to rest on the last waypoint, delays and dwells included
        (of the plan as made: a pause makes a run's path end later by the time paused)."""
        return self._duration

    def arrival_times(self):
        """Times (s) at which each waypoint is reached (element 0 is 0), shape (N,)."""
        return self._t_arrive.copy()

    def evaluate(self, t):
        """Desired (r, dr, ddr) in W at time t (s): three arrays of shape (3,)."""
        out = np.empty((3, 3))
        _plan_into(float(t), self._t_depart, self._rows, self._waypoints, out)
        return out[0], out[1], out[2]
