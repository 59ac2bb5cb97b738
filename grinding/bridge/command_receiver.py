"""The robot driver's command side: the controller's joint torques off the bus, once a cycle."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from grinding.bridge import messages
from grinding.bridge.state_ports import StateParts
from grinding.bridge.transport import Inbox
from grinding.systems.arguments import number

_N = messages.NUM_JOINTS


def valid_command(data: bytes):
    """The command in ``data`` (a ``messages.Sample``) if it is a valid one, else None:
    an ``lcmt_arm_command`` of six finite torques, nothing after it, seq >= 0."""
    try:
        sample = messages.decode_command(data)
    except ValueError:
        return None
    return sample if sample.seq >= 0 and np.all(np.isfinite(sample.values)) else None


class CommandReceiver(LeafSystem):
    r"""Takes the controller's commands (``GRINDING_ARM_COMMAND``) off the bus and holds the
    one the drives apply this cycle.

    .. pydrake_system::

        name: CommandReceiver
        output_ports:
        - command
        - command_time
        - rejected
        - rejected_run

    - ``command`` (6, N m): the joint torques of the command held (0 before the first).
    - ``command_time`` (1, s): the sample time of the status that command answers, on the
      robot's clock; -inf before the first (the RobotWatchdog reads its age).
    - ``rejected`` (1): how many messages were not valid commands so far.
    - ``rejected_run`` (1): the longest run of messages in a row that were not valid
      commands, so far (the RobotWatchdog trips on it).

    A periodic unrestricted update every robot cycle h at mid-cycle, t_k + h/2, handles the
    bus and takes, of the valid commands received, the newest one answering a status sampled
    at or before t_k; the plant's step at t_{k+1} applies it. So the command computed from
    the status of t_k acts from t_{k+1}: one cycle of transport delay, however early a
    command arrives, deterministic in lockstep and the same in real time while the
    controller answers within half a cycle. (The intake cannot be at t_{k+1} itself:
    Drake's discrete MultibodyPlant steps in an unrestricted update, which sees the context
    as it was before the other updates of the same time.) A command answering a later status
    waits for its cycle; one older than the command held is dropped. Valid: an
    ``lcmt_arm_command`` of six finite torques and nothing after it, seq >= 0
    (``valid_command``); the messages count in the order they arrived, a valid one ending a
    run of rejected ones.

    Everything of a simulation is in its context: the command held, the counts, and the
    commands taken off the bus that wait for their cycle (abstract state), so two
    simulators of one diagram never see each other's. Until an update takes them the
    messages are the transport's (``grinding.bridge.transport.Inbox``).
    ``newest_utime(context)`` tells a lockstep loop what has arrived.

    Arguments: ``bus`` (a ``grinding.bridge.transport.Bus``), ``cycle_s`` h (s, > 0).
    """

    def __init__(self, bus, cycle_s):
        super().__init__()
        self._h = number(cycle_s, "cycle_s", above=0.0, unit="s")
        self._inbox = Inbox(bus, [messages.COMMAND])
        # the torque, the time of the status it answers, the rejected count, the run of
        # rejected messages now and the longest so far
        self._parts = StateParts(self, [
            ("command", np.zeros(_N)), ("command_time", -math.inf), ("rejected", 0.0),
            ("run", 0.0), ("rejected_run", 0.0)], hidden={"run"})
        at = self._parts.offsets
        self._time, self._rejected, self._run, self._longest = (
            at["command_time"], at["rejected"], at["run"], at["rejected_run"])
        self._waiting = self.DeclareAbstractState(AbstractValue.Make(messages.Samples()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(self._h, self._h / 2, self._update)

    def newest_utime(self, context):
        """The newest status time (us) a valid command received and not yet applied
        answers (waiting in ``context`` or on the bus), or None."""
        waiting = context.get_abstract_state(self._waiting).get_value()
        arrived = (valid_command(data) for _, data in self._inbox.waiting())
        stamps = [s.utime for s in waiting] + [s.utime for s in arrived if s is not None]
        return max(stamps, default=None)

    def _update(self, context, state):
        x = self._parts.read(context)
        received = list(context.get_abstract_state(self._waiting).get_value())
        for _, data in self._inbox.take():
            sample = valid_command(data)
            if sample is None:
                x[self._rejected] += 1
                x[self._run] += 1
                x[self._longest] = max(x[self._longest], x[self._run])
            else:
                x[self._run] = 0.0
                received.append(sample)
        held = messages.utime(x[self._time]) if math.isfinite(x[self._time]) else None
        limit = messages.utime(context.get_time() - self._h / 2)
        waiting = []
        for sample in received:
            if sample.utime > limit:
                waiting.append(sample)
            elif held is None or sample.utime >= held:
                x[:_N], x[self._time], held = sample.values, sample.utime * 1e-6, sample.utime
        self._parts.write(state.get_mutable_discrete_state(), x)
        state.get_mutable_abstract_state(self._waiting).set_value(messages.Samples(waiting))
        return EventStatus.Succeeded()
