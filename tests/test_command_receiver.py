"""CommandReceiver: at t_k + h/2 the newest valid command answering a status up to t_k."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from grinding.bridge import messages as m
from grinding.bridge.command_receiver import CommandReceiver
from grinding.bridge.transport import open_bus

H = 1e-3


def _receiver():
    bus = open_bus("memq://", "robot")
    receiver = CommandReceiver(bus, H)
    simulator = Simulator(receiver)
    simulator.Initialize()
    return bus, receiver, simulator


def _held(receiver, simulator):
    context = simulator.get_context()
    return (receiver.GetOutputPort("command").Eval(context).copy(),
            receiver.GetOutputPort("command_time").Eval(context)[0],
            receiver.GetOutputPort("rejected").Eval(context)[0])


def test_nothing_before_the_first_command():
    _, receiver, simulator = _receiver()
    simulator.AdvanceTo(2 * H)
    torque, t_command, rejected = _held(receiver, simulator)
    assert t_command == -np.inf and rejected == 0
    np.testing.assert_array_equal(torque, np.zeros(6))


def test_a_command_is_taken_at_mid_cycle_and_one_for_a_later_status_waits():
    bus, receiver, simulator = _receiver()
    bus.publish(m.COMMAND, m.encode_command(0, 0, np.full(6, 1.0)))
    bus.publish(m.COMMAND, m.encode_command(1000, 1, np.full(6, 2.0)))  # early
    simulator.AdvanceTo(0.4e-3)
    assert _held(receiver, simulator)[1] == -np.inf  # not before t = h/2
    simulator.AdvanceTo(0.6e-3)  # intake at 0.5 ms: the command answering t = 0
    torque, t_command, _ = _held(receiver, simulator)
    assert t_command == 0.0
    np.testing.assert_array_equal(torque, np.full(6, 1.0))
    assert receiver.newest_utime(simulator.get_context()) == 1000  # waits for its cycle
    simulator.AdvanceTo(1.6e-3)
    torque, t_command, _ = _held(receiver, simulator)
    assert t_command == pytest.approx(1e-3, abs=1e-12)
    np.testing.assert_array_equal(torque, np.full(6, 2.0))
    assert receiver.newest_utime(simulator.get_context()) is None


def test_of_two_commands_the_newest_is_held_and_an_older_one_dropped():
    bus, receiver, simulator = _receiver()
    bus.publish(m.COMMAND, m.encode_command(1000, 1, np.full(6, 2.0)))
    bus.publish(m.COMMAND, m.encode_command(0, 0, np.full(6, 1.0)))  # late, older
    simulator.AdvanceTo(1.6e-3)
    torque, t_command, _ = _held(receiver, simulator)
    assert t_command == pytest.approx(1e-3, abs=1e-12)
    np.testing.assert_array_equal(torque, np.full(6, 2.0))


def test_invalid_messages_are_counted_and_never_held():
    bus, receiver, simulator = _receiver()
    bad = m.lcmt_arm_command.decode(m.encode_command(0, 0, np.ones(6)))
    bad.command.joint_torque = [1.0, 1.0, 1.0, np.nan, 1.0, 1.0]
    bus.publish(m.COMMAND, bad.encode())
    bus.publish(m.COMMAND, m.encode_status(0, 0, np.zeros(12), np.zeros(6)))  # wrong type
    bus.publish(m.COMMAND, b"garbage")
    simulator.AdvanceTo(0.6e-3)
    torque, t_command, rejected = _held(receiver, simulator)
    assert rejected == 3 and t_command == -np.inf


def test_a_run_of_rejected_messages_is_counted_in_arrival_order():
    bus, receiver, simulator = _receiver()
    good = m.encode_command(0, 0, np.ones(6))
    for data in (b"x", good + b"\0", good, good[:-3], b"", m.encode_command(0, -1, np.ones(6))):
        bus.publish(m.COMMAND, data)  # trailing bytes, truncated, empty, seq < 0: rejected
    simulator.AdvanceTo(0.6e-3)
    _, t_command, rejected = _held(receiver, simulator)
    run = receiver.GetOutputPort("rejected_run").Eval(simulator.get_context())[0]
    assert (t_command, rejected, run) == (0.0, 5, 3)  # runs of 2, then 3
    for _ in range(4):
        bus.publish(m.COMMAND, b"garbage")
    simulator.AdvanceTo(1.6e-3)
    run = receiver.GetOutputPort("rejected_run").Eval(simulator.get_context())[0]
    assert run == 7  # the run of 3 went on: no valid command in between


def test_two_simulators_of_one_receiver_keep_what_each_took():
    bus = open_bus("memq://", "robot")
    receiver = CommandReceiver(bus, H)
    first, second = Simulator(receiver), Simulator(receiver)
    first.Initialize()
    second.Initialize()
    bus.publish(m.COMMAND, m.encode_command(0, 0, np.full(6, 1.0)))
    bus.publish(m.COMMAND, m.encode_command(1000, 1, np.full(6, 2.0)))  # waits for its cycle
    first.AdvanceTo(0.6e-3)  # takes both off the bus: holds one, keeps the other waiting
    assert receiver.newest_utime(first.get_context()) == 1000
    second.AdvanceTo(1.6e-3)  # never received either, and takes nothing of the first's
    assert _held(receiver, second)[1] == -np.inf
    assert receiver.newest_utime(second.get_context()) is None
    first.AdvanceTo(1.6e-3)
    torque, t_command, _ = _held(receiver, first)
    assert t_command == pytest.approx(1e-3, abs=1e-12)
    np.testing.assert_array_equal(torque, np.full(6, 2.0))
    # A message still on the bus goes to whichever takes it first, as on a network.
    bus.publish(m.COMMAND, m.encode_command(2000, 2, np.full(6, 3.0)))
    second.AdvanceTo(2.6e-3)
    first.AdvanceTo(2.6e-3)
    assert _held(receiver, second)[1] == pytest.approx(2e-3, abs=1e-12)
    assert _held(receiver, first)[1] == pytest.approx(1e-3, abs=1e-12)
