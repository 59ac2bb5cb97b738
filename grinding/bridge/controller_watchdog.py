"""The controller's watchdog on the robot's status: never act on a stale or broken sample."""

import logging

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from grinding.bridge import messages
from grinding.systems.safety.drive_safe_stop import DampedHold
from grinding.bridge.status_receiver import CHANNELS
from grinding.compiled import kernel
from grinding.systems.arguments import number, vector

_N = messages.NUM_JOINTS
log = logging.getLogger("grinding.bridge")


class ControllerWatchdog(LeafSystem):
    r"""Passes the controller's ``actuation`` while the status it computes from is sound;
    otherwise the damped hold (``DampedHold``: no force command, no stiffness), latched.

    .. pydrake_system::

        name: ControllerWatchdog
        input_ports:
        - actuation
        - measured_state
        - wrench
        - ranges
        - sample_times
        - sequence_gaps
        - rejected_runs
        output_ports:
        - actuation
        - faults
        - tripped

    - ``actuation`` in (6, N m): the controller's (``build_controller``), unchanged.
    - ``measured_state``, ``wrench``, ``ranges``, ``sample_times``, ``sequence_gaps``,
      ``rejected_runs``: the StatusReceiver's, what the controller computed from (channel
      order of ``status_receiver.CHANNELS``: arm status, wrench, ranges).
    - ``actuation`` out (6, N m): to the CommandSender; always finite.
    - ``faults`` (4): 1 while [a channel is stale, a channel has skipped a sample, a value is
      not usable, a channel has had ``rejected_limit`` messages rejected in a row];
      ``tripped`` (1): 1 from the cycle any of them first showed.

    At time t channel c is *stale* when its newest sample is older than ``timeout_s``
    beyond the age it has in normal operation, a_c (``normal_ages_s``): t - t_c > a_c +
    ``timeout_s``. In lockstep the arm status and a 1 kHz wrench of t are there at t
    (a_c = 0: stale when older than 5 ms); a range sample shows one cycle after the radars
    take it and the next one a radar period T_r later (a_c = T_r: stale when older than
    15 ms at 100 Hz). A *gap* is any skipped sequence number. A value *not usable*: a NaN or
    infinite joint state or wrench; a range that is NaN, negative or finite beyond the
    radar's ``max_range_m`` (what no radar reads: a driver's "maximum" sentinel such as
    1.8e308; +inf is a valid "no return"); or controller torques that are not finite. A
    *rejected run*: ``rejected_limit`` messages in a row on one channel that were not its
    samples (a garbling link, even when valid samples still come in between shorter runs).
    Any of these and the watchdog trips, logs why, and from then on sends the hold instead
    of the controller's torques: the controller's own state (its force integral, its
    trajectory clock) has run on samples it should not have trusted, so only a restart
    resumes.

    The hold is computed at the newest valid arm status: the present one while it is finite
    and fresh (the damping acts on the arm's measured speed), else the last valid one with
    v = 0, gravity compensation alone (damping a speed that old would push the arm at a
    constant torque). The commands then answer that old status, so the robot's own watchdog
    stops the arm within its timeout of it (RobotWatchdog). A status so far out of range
    that the hold at it is not finite (joint speeds of 1e300 rad/s) is passed over for the
    last valid one at rest; with none, the torque is zero: never a non-finite command.

    The output is direct feedthrough; a periodic discrete update every ``control_period_s``
    latches the trip and keeps the last valid arm status.

    Arguments: ``model`` (the arm's finalized model), ``normal_ages_s`` (3, s, >= 0: arm
    status, wrench, ranges; ``grinding.bridge.wiring.normal_ages``), ``timeout_s`` (s, > 0),
    ``hold_time_constant_s`` (s, > 0), ``control_period_s`` (s, > 0), ``max_range_m`` (m,
    > 0: the radars' maximum range), ``rejected_limit`` (messages, >= 1).
    """

    def __init__(self, model, normal_ages_s, timeout_s, hold_time_constant_s,
                 control_period_s, max_range_m, rejected_limit):
        super().__init__()
        ages = vector(normal_ages_s, "normal_ages_s", len(CHANNELS), allow_zero=True, unit="s")
        timeout = number(timeout_s, "timeout_s", above=0.0, unit="s")
        h = number(control_period_s, "control_period_s", above=0.0, unit="s")
        self._max_range = number(max_range_m, "max_range_m", above=0.0, unit="m")
        self._rejected_limit = number(rejected_limit, "rejected_limit", minimum=1.0)
        self._limits_us = np.array([messages.utime(timeout + a) for a in ages], float)
        self._hold = DampedHold(self, model, hold_time_constant_s)
        self._actuation = self.DeclareVectorInputPort("actuation", _N)
        self._inputs = {name: self.DeclareVectorInputPort(name, size)
                        for _, name, size in CHANNELS}
        self._times = self.DeclareVectorInputPort("sample_times", len(CHANNELS))
        self._gaps = self.DeclareVectorInputPort("sequence_gaps", len(CHANNELS))
        self._runs = self.DeclareVectorInputPort("rejected_runs", len(CHANNELS))
        # [tripped, last valid arm status (12, NaN before one)]
        self._state = self.DeclareDiscreteState(np.r_[0.0, np.full(2 * _N, np.nan)])
        self.DeclarePeriodicDiscreteUpdateEvent(h, 0.0, self._latch)
        self.DeclareVectorOutputPort("actuation", _N, self._output)
        # Computed once per context (Drake caches an output); everything else reads it.
        self._faults = self.DeclareVectorOutputPort("faults", 4, lambda context, out:
                                                    out.SetFromVector(self._fault_flags(context)))
        self.DeclareVectorOutputPort("tripped", 1, lambda context, out: out.SetFromVector(
            [float(self._tripped(context))]))
        # The kernels loaded (compiled, or from numba's cache) now, not in a cycle or a trip.
        zeros = np.zeros(len(CHANNELS))
        _fault_flags(0.0, zeros, self._limits_us, zeros, zeros, 1.0, np.zeros(2 * _N),
                     np.zeros(6), np.zeros(4), np.zeros(_N), 1.0)
        _ages_us(0.0, zeros)
        _unusable_ranges(np.zeros(4), 1.0)

    def _ages_us(self, context):
        """Each channel's newest sample's age (us, a float: +inf before one)."""
        return _ages_us(float(messages.utime(context.get_time())), self._times.Eval(context))

    def _values(self, context):
        """(measured_state, wrench, ranges, controller torques) as the inputs hold them."""
        return (*(self._inputs[name].Eval(context) for _, name, _ in CHANNELS),
                self._actuation.Eval(context))

    def _fault_flags(self, context):
        """[stale, gap, unusable value, rejected run] as 0/1 (the ``faults`` output)."""
        return _fault_flags(float(messages.utime(context.get_time())),
                            self._times.Eval(context), self._limits_us,
                            self._gaps.Eval(context), self._runs.Eval(context),
                            self._rejected_limit, *self._values(context), self._max_range)

    def _causes(self, context) -> list:
        """Why the watchdog trips, one description per fault, for the log."""
        x, wrench, ranges, torques = self._values(context)
        causes = [f"{channel} sample {1e-3 * age:.1f} ms old (limit {1e-3 * limit:.1f} ms)"
                  if np.isfinite(age) else f"no {channel} sample yet"
                  for (channel, _, _), age, limit in zip(CHANNELS, self._ages_us(context),
                                                         self._limits_us) if age > limit]
        causes += [f"{channel} skipped {int(g)} sample(s)"
                   for (channel, _, _), g in zip(CHANNELS, self._gaps.Eval(context)) if g > 0]
        causes += [f"non-finite {name}" for name, value in (("measured_state", x),
                                                            ("wrench", wrench))
                   if not np.all(np.isfinite(value))]
        if _unusable_ranges(ranges, self._max_range):
            causes.append(f"ranges {np.array2string(ranges, precision=4)} m (a radar reads 0 "
                          f"to {self._max_range:g} m or +inf)")
        if not np.all(np.isfinite(torques)):
            causes.append("non-finite controller torques")
        causes += [f"{channel}: {int(n)} messages in a row rejected (limit "
                   f"{self._rejected_limit:g})"
                   for (channel, _, _), n in zip(CHANNELS, self._runs.Eval(context))
                   if n >= self._rejected_limit]
        return causes

    def _tripped(self, context) -> bool:
        return (context.get_discrete_state(self._state).get_value()[0] > 0.5
                or bool(self._faults.Eval(context).any()))

    def _valid_status(self, context):
        """The arm status to hold at: the present one if finite and fresh, else None."""
        x = self._inputs["measured_state"].Eval(context)
        fresh = self._ages_us(context)[0] <= self._limits_us[0]
        return x if fresh and np.all(np.isfinite(x)) else None

    def _output(self, context, output):
        if not self._tripped(context):
            output.SetFromVector(self._actuation.Eval(context))
            return
        at_rest = context.get_discrete_state(self._state).get_value()[1:].copy()
        at_rest[_N:] = 0.0
        for x in (self._valid_status(context), at_rest):
            if x is not None and np.all(np.isfinite(x)):
                with np.errstate(over="ignore", invalid="ignore"):  # judged just below
                    torque = self._hold.torque(context, x)
                if np.all(np.isfinite(torque)):
                    output.SetFromVector(torque)
                    return
        output.SetFromVector(np.zeros(_N))

    def _latch(self, context, state):
        s = context.get_discrete_state(self._state).get_value().copy()
        if s[0] < 0.5 and self._faults.Eval(context).any():
            log.warning("controller watchdog at t = %.4f s: %s: force command zeroed, arm held "
                        "(gravity compensation and damping)", context.get_time(),
                        "; ".join(self._causes(context)))
            s[0] = 1.0
        x = self._valid_status(context)
        if x is not None:
            s[1:] = x
        state.get_mutable_vector(self._state).SetFromVector(s)
        return EventStatus.Succeeded()


@kernel
def _ages_us(now_us, times):
    """Each channel's newest sample's age at ``now_us`` (us) from its sample time ``times``
    (s, -inf before one: then +inf), in whole microseconds as the headers count them."""
    ages = np.empty(times.size)
    for i in range(times.size):
        ages[i] = now_us - np.rint(times[i] * 1e6) if np.isfinite(times[i]) else np.inf
    return ages


@kernel
def _unusable_ranges(ranges, max_range):
    """Whether any range is NaN, negative or finite beyond ``max_range`` (m)."""
    for r in ranges:
        if np.isnan(r) or r < 0.0 or (np.isfinite(r) and r > max_range):
            return True
    return False


@kernel
def _fault_flags(now_us, times, limits_us, gaps, runs, rejected_limit, x, wrench, ranges,
                 torques, max_range):
    """[stale, gap, unusable value, rejected run] as 0/1 at the time ``now_us`` (us) from the
    channels' newest sample ``times`` (s, -inf before one), their age limits (us), sequence
    gaps and rejected runs, and the values (class docstring)."""
    flags = np.zeros(4)
    ages = _ages_us(now_us, times)
    for i in range(times.size):
        if ages[i] > limits_us[i]:
            flags[0] = 1.0
        if gaps[i] > 0.0:
            flags[1] = 1.0
        if runs[i] >= rejected_limit:
            flags[3] = 1.0
    finite = (np.all(np.isfinite(x)) and np.all(np.isfinite(wrench))
              and np.all(np.isfinite(torques)))
    if not finite or _unusable_ranges(ranges, max_range):
        flags[2] = 1.0
    return flags
