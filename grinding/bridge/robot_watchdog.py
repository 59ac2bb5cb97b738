"""The robot driver's watchdog: no valid command for a while, and the driver's safe stop."""

import logging
import math

from pydrake.systems.framework import EventStatus, LeafSystem

from grinding.bridge import messages
from grinding.systems.safety.drive_safe_stop import DampedHold
from grinding.systems.arguments import number

_N = messages.NUM_JOINTS
log = logging.getLogger("grinding.bridge")


class RobotWatchdog(LeafSystem):
    r"""Passes the command to the drives while it is fresh; otherwise the driver's own safe
    stop, gravity compensation and joint damping (``DampedHold``), latched.

    .. pydrake_system::

        name: RobotWatchdog
        input_ports:
        - command
        - command_time
        - rejected_run
        - measured_state
        output_ports:
        - actuation
        - tripped

    - ``command`` (6, N m) and ``command_time`` (1, s): the CommandReceiver's, the torques
      and the sample time of the status they answer (-inf: none yet); ``rejected_run``
      (1): its longest run of rejected messages in a row so far.
    - ``measured_state`` (12): the robot's own encoders, [q (rad); v (rad/s)].
    - ``actuation`` (6, N m): to the world's ``actuation``.
    - ``tripped`` (1): 1 from the first cycle the command was stale or ``rejected_limit``
      messages in a row were rejected (the hold drives the arm from then on).

    At time t the command's age is a = t - command_time (in integer microseconds). Before
    the first command the arm waits in the hold (not a trip: the driver holds until a
    controller answers). Then the command passes while a < ``timeout_s``; at the first cycle
    with a >= ``timeout_s`` (no valid command for that long: the controller, its process or
    the network is gone, or it answers statuses that old) the watchdog trips, logs it, and
    from then on the hold drives the arm, whatever arrives: a stale controller has lost
    track of the arm, so only a restart resumes. It trips the same way, and at once, when
    ``rejected_limit`` messages in a row on the command channel were not valid commands: the
    link garbles what the controller sends, even if valid commands still come in between
    runs shorter than that. No position stiffness, so a tool pressed on the wall goes limp
    instead of holding the push. Normally a = one cycle (the transport's delay), so
    ``timeout_s`` must exceed it.

    The output is direct feedthrough (it acts on the cycle's encoders and command); a
    periodic discrete update every ``cycle_s`` latches the trip.

    Arguments: ``model`` (the arm's finalized model), ``timeout_s`` (s, > 0),
    ``hold_time_constant_s`` (s, > 0, ``DampedHold``), ``cycle_s`` (s, > 0),
    ``rejected_limit`` (messages, >= 1).
    """

    def __init__(self, model, timeout_s, hold_time_constant_s, cycle_s, rejected_limit):
        super().__init__()
        self._timeout_us = messages.utime(number(timeout_s, "timeout_s", above=0.0, unit="s"))
        self._rejected_limit = number(rejected_limit, "rejected_limit", minimum=1.0)
        h = number(cycle_s, "cycle_s", above=0.0, unit="s")
        self._hold = DampedHold(self, model, hold_time_constant_s)
        self._command = self.DeclareVectorInputPort("command", _N)
        self._command_time = self.DeclareVectorInputPort("command_time", 1)
        self._rejected_run = self.DeclareVectorInputPort("rejected_run", 1)
        self._state_in = self.DeclareVectorInputPort("measured_state", 2 * _N)
        self._tripped = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(h, 0.0, self._latch)
        self.DeclareVectorOutputPort("actuation", _N, self._actuation)
        self.DeclareVectorOutputPort("tripped", 1, lambda context, out: out.SetFromVector(
            [float(self._is_tripped(context))]))

    def _age_us(self, context):
        """The command's age (us), or None before the first command."""
        t_command = self._command_time.Eval(context)[0]
        if not math.isfinite(t_command):
            return None
        return messages.utime(context.get_time()) - messages.utime(t_command)

    def _stale(self, context) -> bool:
        age = self._age_us(context)
        return age is not None and age >= self._timeout_us

    def _garbled(self, context) -> bool:
        return self._rejected_run.Eval(context)[0] >= self._rejected_limit

    def _is_tripped(self, context) -> bool:
        return (context.get_discrete_state(self._tripped).get_value()[0] > 0.5
                or self._stale(context) or self._garbled(context))

    def _actuation(self, context, output):
        if self._is_tripped(context) or self._age_us(context) is None:
            output.SetFromVector(self._hold.torque(context, self._state_in.Eval(context)))
        else:
            output.SetFromVector(self._command.Eval(context))

    def _latch(self, context, state):
        if context.get_discrete_state(self._tripped).get_value()[0] > 0.5:
            return EventStatus.Succeeded()
        t, t_command = context.get_time(), self._command_time.Eval(context)[0]
        if self._stale(context):
            why = (f"no valid command since the one answering t = {t_command:.4f} s "
                   f"({1e3 * (t - t_command):.1f} ms at t = {t:.4f} s)")
        elif self._garbled(context):
            why = (f"{self._rejected_run.Eval(context)[0]:.0f} messages in a row were not "
                   f"valid commands (limit {self._rejected_limit:g}) at t = {t:.4f} s")
        else:
            return EventStatus.Succeeded()
        log.warning("robot watchdog: %s: safe stop, gravity compensation and joint damping",
                    why)
        state.get_mutable_vector(self._tripped).SetFromVector([1.0])
        return EventStatus.Succeeded()

