"""The controller's side of the robot's status: the sensor channels off the bus, as ports."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from grinding.bridge import messages
from grinding.bridge.state_ports import StateParts
from grinding.bridge.transport import Inbox
from grinding.systems.arguments import number

CHANNELS = (  # (channel, output port, size): entry i of sample_times, sequence_* is channel i
    (messages.STATUS, "measured_state", 2 * messages.NUM_JOINTS),
    (messages.WRENCH, "wrench", 6),
    (messages.RANGES, "ranges", 4),
)
_INDEX = {channel: i for i, (channel, _, _) in enumerate(CHANNELS)}


def valid_sample(channel: str, data: bytes):
    """The sample in ``data`` (a ``messages.Sample``) if it decodes as ``channel``'s type,
    nothing after it, with seq >= 0; else None. Its values may be anything (NaN, huge): the
    ControllerWatchdog judges them."""
    try:
        sample = messages.DECODERS[channel](data)
    except ValueError:
        return None
    return sample if sample.seq >= 0 else None


class StatusReceiver(LeafSystem):
    r"""Takes the robot's status off the bus and shows, per channel, its newest sample: the
    controller's ``measured_state``, ``wrench`` and ``ranges``, under the same names.

    .. pydrake_system::

        name: StatusReceiver
        output_ports:
        - measured_state
        - wrench
        - ranges
        - sample_times
        - sequence_numbers
        - sequence_gaps
        - rejected
        - rejected_runs

    - ``measured_state`` (12: [q (rad); v (rad/s)]), ``wrench`` (6: [torque (N m);
      force (N)] on the tool at So in S), ``ranges`` (4, m): the values of the newest sample
      of ``GRINDING_ARM_STATUS``, ``GRINDING_WRENCH``, ``GRINDING_RANGES``, as received
      (NaN before the first: the ControllerWatchdog checks them).
    - ``sample_times`` (3, s: the robot's clock; -inf before one), ``sequence_numbers`` (3;
      -1 before one) of those samples, and ``sequence_gaps`` (3): how many samples each
      channel has skipped so far (a sequence number more than one past the previous).
    - ``rejected`` (1): messages that were not a sample of their channel
      (``valid_sample``: not its type, bytes after it, seq < 0), so far.
    - ``rejected_runs`` (3): per channel, the longest run of such messages in a row so far,
      in the order they arrived (a valid sample ends a run; the ControllerWatchdog trips on
      it).

    A periodic unrestricted update every ``control_period_s`` h (offset 0, so before the
    controller's discrete updates at the same time, which read it) handles the bus and
    takes, per channel and in sequence order, every sample stamped at or before the context
    time t: the newest is shown and the skipped numbers counted; one older than the sample
    shown is dropped, one stamped after t waits for its time. An unrestricted update at
    initialization takes the first sample of each channel only (StatusSender's initial one),
    so the blocks that initialise from their inputs see what they would wired directly. In
    lockstep the loop has waited for the status of t, so the controller computes from the
    samples the robot published at t (StatusSender).

    Everything of a simulation is in its context: the values shown, the counts, and the
    samples taken off the bus that wait for their time (abstract state), so two simulators
    of one diagram never see each other's. Until an update takes them the messages are the
    transport's (``grinding.bridge.transport.Inbox``). ``newest_utime(context)`` tells a
    loop what has arrived.

    Arguments: ``bus`` (a ``grinding.bridge.transport.Bus``), ``control_period_s`` h (s, > 0).
    """

    def __init__(self, bus, control_period_s):
        super().__init__()
        h = number(control_period_s, "control_period_s", above=0.0, unit="s")
        self._inbox = Inbox(bus, [channel for channel, _, _ in CHANNELS])
        c = len(CHANNELS)
        # the values (22), the samples' times, numbers and gaps (3 each), the rejected
        # count, per channel the run of rejected messages now and the longest so far
        self._parts = StateParts(self, [
            *((name, np.full(size, np.nan)) for _, name, size in CHANNELS),
            ("sample_times", np.full(c, -math.inf)), ("sequence_numbers", np.full(c, -1.0)),
            ("sequence_gaps", np.zeros(c)), ("rejected", 0.0), ("run", np.zeros(c)),
            ("rejected_runs", np.zeros(c))], hidden={"run"})
        at = self._parts.offsets
        self._offsets = [at[name] for _, name, _ in CHANNELS] + [at["sample_times"]]
        self._times, self._seqs, self._gaps = (at["sample_times"], at["sequence_numbers"],
                                               at["sequence_gaps"])
        self._rejected, self._runs, self._longest = (at["rejected"], at["run"],
                                                     at["rejected_runs"])
        # per channel, the samples taken off the bus that wait for their time
        self._waiting = self.DeclareAbstractState(AbstractValue.Make(
            messages.Samples((messages.Samples(),) * c)))
        self.DeclarePeriodicUnrestrictedUpdateEvent(h, 0.0, self._update)
        self.DeclareInitializationUnrestrictedUpdateEvent(
            lambda context, state: self._update(context, state, initial=True))

    def newest_utime(self, context, channel=messages.STATUS):
        """The newest sample time (us) received on ``channel`` and not yet taken (waiting in
        ``context`` or on the bus), or None."""
        waiting = context.get_abstract_state(self._waiting).get_value()[_INDEX[channel]]
        arrived = (valid_sample(channel, data) for c, data in self._inbox.waiting()
                   if c == channel)
        stamps = [s.utime for s in waiting] + [s.utime for s in arrived if s is not None]
        return max(stamps, default=None)

    def _receive(self, x, received):
        """Takes the bus's messages into ``received`` (per channel), counting the rejected
        ones in ``x``."""
        for channel, data in self._inbox.take():
            i = _INDEX[channel]
            sample = valid_sample(channel, data)
            if sample is None:
                x[self._rejected] += 1
                x[self._runs + i] += 1
                x[self._longest + i] = max(x[self._longest + i], x[self._runs + i])
            else:
                x[self._runs + i] = 0.0
                received[i].append(sample)

    def _update(self, context, state, initial=False):
        x = self._parts.read(context)
        received = [list(w) for w in context.get_abstract_state(self._waiting).get_value()]
        self._receive(x, received)
        now = messages.utime(context.get_time())
        for i, pending in enumerate(received):
            if initial:
                first = next((s for s in pending if s.utime <= now), None)
                due = [] if first is None else [first]
                pending[:] = [s for s in pending if s is not first]
            else:
                due = sorted((s for s in pending if s.utime <= now),
                             key=lambda s: (s.seq, s.utime))
                pending[:] = [s for s in pending if s.utime > now]
            for sample in due:
                last = x[self._seqs + i]
                if sample.seq < last:
                    continue
                if last >= 0 and sample.seq > last + 1:
                    x[self._gaps + i] += sample.seq - last - 1
                x[self._offsets[i]:self._offsets[i + 1]] = sample.values
                x[self._times + i], x[self._seqs + i] = sample.utime * 1e-6, sample.seq
        self._parts.write(state.get_mutable_discrete_state(), x)
        state.get_mutable_abstract_state(self._waiting).set_value(
            messages.Samples(map(messages.Samples, received)))
        return EventStatus.Succeeded()
