"""The two processes of the LCM bridge: ``grinding robot`` and ``grinding control``.

``run_robot``: the world and the grinding process behind the robot driver
(``grinding.bridge.wiring.add_robot_side``), a robot on the bus. ``run_control``: the
controller of ``build_controller``, unchanged, between a StatusReceiver and a CommandSender
(``add_controller_side``). Each process simulates its own Diagram on its own clock:

- The robot, once a controller listens, starts its clock and publishes its status; it then
  holds the arm (the driver's hold) until the first command arrives. Each cycle h (the
  controller's period, a whole number of plant steps) it steps the plant from t_k with the
  command of the status of t_{k-1}, holding it for the cycle, takes the next command at
  t_k + h/2 and publishes the status of t_{k+1}. In real time (the default) it paces itself
  with ``Simulator.set_target_realtime_rate`` at the scenario's ``bridge.real_time_rate``
  r (1: real time; below 1 every simulated second takes 1/r s of wall clock), takes
  whatever command has arrived, and reports when it falls behind that pace by more than
  its watchdog's timeout (a real robot would not have waited). With ``lockstep`` it waits
  at t_k + h/2 for the command answering t_k: deterministic, for tests.
- The controller waits for the status of each t_k (in lockstep for as long as the robot
  takes; in real time until a cycle after it is due at the robot's pace from the newest
  status, then it computes on what it has and its watchdog counts the age), computes, and
  sends the command.

Both watchdogs count in simulated time, the robot's clock (the statuses' stamps), so a
slower shared clock changes the wall-clock time each side has, not what a timeout means.

A side that hears nothing from its peer for ``peer_timeout_s`` (wall clock) stops waiting:
the robot runs on to its end time, its watchdog stopping the arm; the controller runs on
until its watchdog has tripped, then stops. Each writes ``scenario.yaml`` (first) and
``logs.npz`` (at the end, also after a failure or Ctrl-C) into its ``out`` folder, and
returns 0 for a run that ended without a watchdog trip, 1 otherwise. ``two_process_run``
joins the two logs into a ``grinding.simulate.Run`` for ``compute_metrics``.
"""

import gc
import logging
import signal
import sys
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from grinding.bridge.messages import utime
from grinding.bridge.transport import open_bus
from grinding.bridge.wiring import add_controller_side, add_robot_side
from grinding.diagram import add_grinding_process, add_logger, build_controller, read_log
from grinding.model.operating_point import OperatingPoint
from grinding.model.robot import set_arm_positions
from grinding.plant.world import build_world, world_plant
from grinding.simulate import Run

log = logging.getLogger("grinding.bridge")

ROBOT_LOGS = ("arm_state", "contact_truth", "f_norm")
"""World signals the robot logs (ground truth, for the metrics), with the driver's own."""


def build_robot(op: OperatingPoint, bus):
    """(diagram, world, loggers, command receiver): the robot's Diagram on ``bus``."""
    builder = DiagramBuilder()
    world = builder.AddNamedSystem("world", build_world(op.scenario))
    logs = add_robot_side(builder, op, world, bus)
    logs["disc_torque"] = add_grinding_process(builder, op, world)
    logs.update({name: world.GetOutputPort(name) for name in ROBOT_LOGS})
    loggers = add_logger(builder, logs, op.scenario.controller.control_period)  # a cycle
    diagram = builder.Build()
    diagram.set_name("robot")
    return diagram, world, loggers, diagram.GetSubsystemByName("command_receiver")


def build_control(op: OperatingPoint, bus):
    """(diagram, loggers, status receiver): ``build_controller(op)`` on ``bus``."""
    builder = DiagramBuilder()
    controller = builder.AddNamedSystem("controller", build_controller(op))
    logs = add_controller_side(builder, op, controller, bus)
    logs.update({name: controller.GetOutputPort(name)
                 for name in ("actuation", "joint_guard_active")})
    loggers = add_logger(builder, logs, op.scenario.controller.control_period, controller)
    diagram = builder.Build()
    diagram.set_name("control")
    return diagram, loggers, diagram.GetSubsystemByName("status_receiver")


class _Peer:
    """Waits on the bus for the peer's next message; after ``timeout_s`` of silence it counts
    the peer gone and stops waiting."""

    def __init__(self, bus, timeout_s: float, what: str):
        self.bus, self.timeout_s, self.what = bus, timeout_s, what
        self.gone = False
        self.heard = time.monotonic()

    def wait(self, arrived, deadline=None) -> bool:
        """Handles the bus until ``arrived()`` or ``deadline`` (monotonic s; default: the
        peer timeout). Returns ``arrived()``."""
        if self.gone:
            self.bus.handle(0.0)
            return arrived()
        limit = self.heard + self.timeout_s
        deadline = limit if deadline is None else min(deadline, limit)
        while not arrived():
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                if time.monotonic() >= limit:
                    self.gone = True
                    log.warning("%s silent for %.1f s: no longer waiting for it", self.what,
                                self.timeout_s)
                return False
            self.bus.handle(min(remaining, 0.05))
        self.heard = time.monotonic()
        return True


class _Pacing:
    """Real-time bookkeeping of a loop at ``rate`` simulated seconds per second: reports
    when it falls behind that pace by more than ``report_after_s`` (simulated) and once a
    second while it stays behind."""

    def __init__(self, label: str, report_after_s: float, rate: float = 1.0):
        self.label, self.report_after_s, self.rate = label, report_after_s, rate
        self.start = time.monotonic()
        self.behind_since = None
        self.last_report = self.start

    def lag(self, t: float) -> float:
        """s (simulated): how far the loop at ``t`` is behind its pace."""
        return self.rate * (time.monotonic() - self.start) - t

    def check(self, t: float) -> None:
        lag, now = self.lag(t), time.monotonic()
        if lag <= self.report_after_s:
            return
        if self.behind_since is None:
            self.behind_since = t
            log.warning("%s: behind its pace by %.1f ms (simulated) at t = %.3f s (more "
                        "than the watchdog's %.0f ms)", self.label, 1e3 * lag, t,
                        1e3 * self.report_after_s)
        elif now - self.last_report >= 1.0:
            log.warning("%s: t = %.2f s, %.2f s behind its pace (real-time factor %.2f of "
                        "%.2f)", self.label, t, lag, t / (now - self.start), self.rate)
        else:
            return
        self.last_report = now

    def summary(self, t: float) -> str:
        wall = time.monotonic() - self.start
        text = f"{self.label}: simulated {t:.3f} s in {wall:.2f} s (real-time factor " \
               f"{t / wall if wall > 0 else float('nan'):.2f}, paced at {self.rate:g})"
        if self.behind_since is not None:
            text += f"; behind its pace from t = {self.behind_since:.3f} s"
        return text


def _write_logs(context, loggers, out) -> None:
    """``loggers``: (logger, signals) of ``grinding.diagram.add_logger``."""
    if out is None:
        return
    t, logs = read_log(*loggers, context)
    np.savez_compressed(Path(out) / "logs.npz", t=t, **logs)


def _write_scenario(scenario, out) -> None:
    if out is not None:
        from pydrake.common.yaml import yaml_dump_typed

        (Path(out) / "scenario.yaml").write_text(yaml_dump_typed(scenario))


def _received(receiver, root_context, t: float):
    """Whether ``receiver`` has a message answering or stamped at or after ``t`` (s), in
    its context of ``root_context`` or on its bus."""
    context = receiver.GetMyContextFromRoot(root_context)

    def arrived():
        newest = receiver.newest_utime(context)
        return newest is not None and newest >= utime(t)
    return arrived


def _settle() -> None:
    """Before a side's clock runs: what set-up left collected, and the rest frozen out of
    the collector's reach, so that no full collection of the set-up's objects lands in a
    cycle (a real-time loop collects in its idle time, if at all)."""
    gc.collect()
    gc.freeze()


def _steps(scenario, end_time) -> int:
    """Robot cycles (controller periods) to ``end_time``."""
    return round(end_time / scenario.controller.control_period)


def _report(progress, k: int, steps: int, h: float) -> None:
    """``progress(t, end)`` about every 0.05 s of simulated time and at the end."""
    if progress and ((k + 1) % max(1, round(0.05 / h)) == 0 or k + 1 == steps):
        progress((k + 1) * h, steps * h)


class _Stopped(Exception):
    """SIGTERM: end the loop, keep the logs."""


def _raise_stopped(signum, frame):
    raise _Stopped


def _guarded(label: str, cycles, context, loggers, out, bus) -> int:
    """``cycles()``'s exit code; SIGTERM or Ctrl-C end it with 1. Whatever happens, the
    logs up to then are written and the bus closed."""
    previous = signal.signal(signal.SIGTERM, _raise_stopped)
    try:
        return cycles()
    except (_Stopped, KeyboardInterrupt):
        log.warning("%s: stopped at t = %.3f s", label, context.get_time())
        return 1
    finally:
        signal.signal(signal.SIGTERM, previous)
        _write_logs(context, loggers, out)
        bus.close()


def run_robot(op: OperatingPoint, url: str, *, end_time: float, lockstep: bool = False,
              out=None, connect_timeout_s: float = 30.0, peer_timeout_s: float = 1.0,
              progress=None) -> int:
    """``grinding robot``: the world of ``op``'s scenario as a robot on the bus ``url``
    (module docstring); ``progress(t, end)`` is called about every 0.05 s of simulated
    time."""
    scenario = op.scenario
    _write_scenario(scenario, out)
    bus = open_bus(url, "robot")
    diagram, world, loggers, receiver = build_robot(op, bus)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant = world_plant(world)
    set_arm_positions(plant, plant.GetMyMutableContextFromRoot(context), op.q0)
    h = scenario.controller.control_period  # the robot's cycle: plant steps a command holds
    tripped = diagram.GetSubsystemByName("robot_watchdog").GetOutputPort("tripped")
    peer = _Peer(bus, connect_timeout_s, "the controller")

    def cycles() -> int:
        t = 0.0
        if not bus.wait_for_peer(connect_timeout_s):
            log.warning("robot: no controller listened within %.0f s", connect_timeout_s)
            return 1
        simulator.Initialize()
        _settle()
        # The first step holds the arm (no command is due yet); done before the clock starts.
        # An AdvanceTo to the time the simulator is at would take the command due there.
        simulator.AdvanceTo(h / 2)
        if not peer.wait(_received(receiver, context, 0.0)):
            log.warning("robot: no command within %.0f s", connect_timeout_s)
            return 1
        peer.timeout_s = peer_timeout_s
        rate = scenario.bridge.real_time_rate
        pacing = _Pacing("robot", scenario.bridge.command_timeout_s, rate)
        if not lockstep:
            simulator.set_target_realtime_rate(rate)
        simulator.ResetStatistics()
        steps = _steps(scenario, end_time)
        for k in range(steps):
            t = (k + 1) * h
            if lockstep:
                if k > 0:  # (at k = 0 the first step is done: at h/2 already)
                    simulator.AdvanceTo(k * h + h / 2)
                peer.wait(_received(receiver, context, k * h))
            simulator.AdvanceTo(t)
            if not lockstep:
                pacing.check(t)
            _report(progress, k, steps, h)
        print(pacing.summary(t), file=sys.stderr)
        return 1 if tripped.Eval(tripped.get_system().GetMyContextFromRoot(context))[0] else 0

    return _guarded("robot", cycles, context, loggers, out, bus)


def run_control(op: OperatingPoint, url: str, *, end_time: float, lockstep: bool = False,
                out=None, connect_timeout_s: float = 30.0, peer_timeout_s: float = 1.0,
                progress=None) -> int:
    """``grinding control``: ``build_controller(op)`` on the bus ``url``."""
    scenario = op.scenario
    _write_scenario(scenario, out)
    bus = open_bus(url, "controller")
    diagram, loggers, receiver = build_control(op, bus)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    h = scenario.controller.control_period
    watchdog = diagram.GetSubsystemByName("controller_watchdog")
    tripped = watchdog.GetOutputPort("tripped")
    peer = _Peer(bus, connect_timeout_s, "the robot")

    def cycles() -> int:
        if not (bus.wait_for_peer(connect_timeout_s)
                and peer.wait(_received(receiver, context, 0.0))):
            log.warning("control: no robot status within %.0f s", connect_timeout_s)
            return 1
        first = receiver.newest_utime(receiver.GetMyContextFromRoot(context))
        if first != 0:
            log.warning("control: the robot's clock is at t = %.3f s, not 0: the plan starts "
                        "with the robot (restart it)", 1e-6 * first)
            return 1
        peer.timeout_s = peer_timeout_s
        simulator.Initialize()
        _settle()
        anchor = (0.0, time.monotonic())  # (sample time, wall clock) of the newest status
        seen_trip = False
        steps = _steps(scenario, end_time)
        rate = scenario.bridge.real_time_rate
        for k in range(steps):
            # In real time the status of t_k is due at the robot's pace since the newest one
            # came, and is waited for until a cycle later.
            deadline = None if lockstep else anchor[1] + (k * h - anchor[0] + h) / rate
            if peer.wait(_received(receiver, context, k * h), deadline):
                anchor = (k * h, time.monotonic())
            simulator.AdvanceTo((k + 1) * h)
            if k == 0:  # the robot's clock starts when the first command arrives
                anchor = (0.0, time.monotonic())
            _report(progress, k, steps, h)
            if peer.gone and seen_trip:  # the trip latched (and was logged) in this step
                log.warning("control: the robot is gone; stopping at t = %.3f s",
                            context.get_time())
                break
            seen_trip = tripped.Eval(watchdog.GetMyContextFromRoot(context))[0] > 0.5
        return 1 if tripped.Eval(watchdog.GetMyContextFromRoot(context))[0] else 0

    return _guarded("control", cycles, context, loggers, out, bus)


def two_process_run(op: OperatingPoint, robot_logs, control_logs) -> Run:
    """The Run at ``op`` of a two-process run from the ``logs.npz`` of each side (same sample
    times; the arm's ``actuation`` is the robot's, what the drives applied)."""
    robot, control = np.load(robot_logs), np.load(control_logs)
    n = min(len(robot["t"]), len(control["t"]))
    logs = {name: control[name][:n] for name in control.files if name != "t"}
    logs.update({name: robot[name][:n] for name in robot.files if name != "t"})
    return Run(op, robot["t"][:n], logs, wall_time_s=float("nan"))
