"""StatusReceiver: per channel the newest sample stamped up to now, gaps counted."""

import numpy as np
from pydrake.systems.analysis import Simulator

from grinding.bridge import messages as m
from grinding.bridge.status_receiver import StatusReceiver
from grinding.bridge.transport import open_bus

H = 1e-3


def _receiver():
    bus = open_bus("memq://", "controller")
    receiver = StatusReceiver(bus, H)
    return bus, receiver, Simulator(receiver)


def _status(bus, k, value=None):
    x = np.full(12, float(k)) if value is None else value
    bus.publish(m.STATUS, m.encode_status(k * 1000, k, x, np.zeros(6)))


def _outputs(receiver, simulator):
    context = simulator.get_context()
    return {name: receiver.GetOutputPort(name).Eval(context).copy() for name in (
        "measured_state", "wrench", "ranges", "sample_times", "sequence_numbers",
        "sequence_gaps", "rejected", "rejected_runs")}


def test_before_any_sample_everything_is_missing():
    _, receiver, simulator = _receiver()
    simulator.Initialize()
    out = _outputs(receiver, simulator)
    assert np.all(np.isnan(out["measured_state"])) and np.all(np.isnan(out["ranges"]))
    np.testing.assert_array_equal(out["sample_times"], [-np.inf] * 3)
    np.testing.assert_array_equal(out["sequence_numbers"], [-1] * 3)


def test_initialization_takes_the_first_sample_and_the_first_update_the_newest():
    bus, receiver, simulator = _receiver()
    _status(bus, 0, np.full(12, 7.0))  # StatusSender's initial sample
    _status(bus, 0, np.full(12, 8.0))  # its t = 0 publish
    bus.publish(m.RANGES, m.encode_ranges(0, 0, [np.inf] * 4))
    bus.publish(m.RANGES, m.encode_ranges(0, 0, [0.12] * 4))
    simulator.Initialize()
    out = _outputs(receiver, simulator)
    np.testing.assert_array_equal(out["measured_state"], np.full(12, 7.0))
    np.testing.assert_array_equal(out["ranges"], [np.inf] * 4)
    simulator.AdvanceTo(0.5e-3)  # the update at t = 0
    out = _outputs(receiver, simulator)
    np.testing.assert_array_equal(out["measured_state"], np.full(12, 8.0))
    np.testing.assert_array_equal(out["ranges"], [0.12] * 4)
    np.testing.assert_array_equal(out["sequence_gaps"], [0, 0, 0])


def test_samples_wait_for_their_time_and_gaps_are_counted():
    bus, receiver, simulator = _receiver()
    simulator.Initialize()
    for k in (0, 1, 3):
        _status(bus, k)
    bus.publish(m.WRENCH, m.encode_wrench(1000, 1, np.arange(6.0)))
    simulator.AdvanceTo(1.5e-3)  # updates at 0 and 1 ms
    out = _outputs(receiver, simulator)
    np.testing.assert_array_equal(out["measured_state"], np.full(12, 1.0))
    np.testing.assert_array_equal(out["sample_times"][:2], [1e-3, 1e-3])
    np.testing.assert_array_equal(out["sequence_gaps"], [0, 0, 0])
    assert receiver.newest_utime(simulator.get_context()) == 3000  # waits for t = 3 ms
    simulator.AdvanceTo(3.5e-3)
    out = _outputs(receiver, simulator)
    np.testing.assert_array_equal(out["measured_state"], np.full(12, 3.0))
    np.testing.assert_array_equal(out["sequence_numbers"][0], 3)
    np.testing.assert_array_equal(out["sequence_gaps"], [1, 0, 0])  # seq 2 never came


def test_an_older_sample_is_dropped_and_garbage_counted():
    bus, receiver, simulator = _receiver()
    simulator.Initialize()
    _status(bus, 2)
    simulator.AdvanceTo(2.5e-3)
    _status(bus, 1)  # arrives after 2 was taken
    bus.publish(m.WRENCH, b"not a wrench")
    simulator.AdvanceTo(3.5e-3)
    out = _outputs(receiver, simulator)
    np.testing.assert_array_equal(out["measured_state"], np.full(12, 2.0))
    assert out["rejected"][0] == 1


def test_runs_of_rejected_messages_are_counted_per_channel():
    bus, receiver, simulator = _receiver()
    simulator.Initialize()
    wrench = m.encode_wrench(0, 0, np.zeros(6))
    for data in (wrench + b"\0", wrench[:-1], b"", wrench, b"x", b"y", b"z"):
        bus.publish(m.WRENCH, data)  # trailing bytes, truncated, empty: rejected
    bus.publish(m.STATUS, m.encode_status(0, -1, np.zeros(12), np.zeros(6)))  # seq < 0
    bus.publish(m.RANGES, m.encode_ranges(0, 0, [0.1] * 4))
    simulator.AdvanceTo(0.5e-3)
    out = _outputs(receiver, simulator)
    assert out["rejected"][0] == 7
    np.testing.assert_array_equal(out["rejected_runs"], [1, 3, 0])  # wrench: 3, then 3
    assert out["sequence_numbers"][0] == -1  # the status of seq -1 is not taken


def test_two_simulators_of_one_receiver_keep_what_each_took():
    bus = open_bus("memq://", "controller")
    receiver = StatusReceiver(bus, H)
    first, second = Simulator(receiver), Simulator(receiver)
    first.Initialize()
    second.Initialize()
    for k in (0, 1, 3):
        _status(bus, k)
    first.AdvanceTo(1.5e-3)  # takes all three off the bus: shows 1, keeps 3 waiting
    second.AdvanceTo(3.5e-3)  # never received them, and takes nothing of the first's
    assert np.all(np.isnan(_outputs(receiver, second)["measured_state"]))
    assert receiver.newest_utime(second.get_context()) is None
    first.AdvanceTo(3.5e-3)
    out = _outputs(receiver, first)
    np.testing.assert_array_equal(out["measured_state"], np.full(12, 3.0))
    np.testing.assert_array_equal(out["sequence_gaps"], [1, 0, 0])
