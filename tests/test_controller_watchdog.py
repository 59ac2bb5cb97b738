"""ControllerWatchdog: the controller's torques while its status is sound, else the damped
hold, latched; stale by each channel's rate, gaps, values not usable (non-finite, a range
beyond the radar's), runs of rejected messages; never a non-finite torque."""

import numpy as np
import pytest

from grinding.bridge.controller_watchdog import ControllerWatchdog
from grinding.systems.safety.drive_safe_stop import DampedHold
from grinding.model.robot import make_arm_model
from grinding.scenario import Scenario

NORMAL_AGES = (0.0, 0.0, 0.01)  # arm status, wrench at 1 kHz, ranges at 100 Hz
Q0 = np.array(Scenario().arm.q0)
X = np.r_[Q0, 0.1, -0.2, 0.3, 0.5, -0.4, 0.2]
ACTUATION = np.arange(1.0, 7.0)
MAX_RANGE = 1.0  # m, the radars'
LIMIT = 10  # rejected messages in a row


def _watchdog(t=1.0, ages=(0.0, 0.0, 0.0), gaps=(0, 0, 0), x=X, wrench=np.zeros(6),
              ranges=(0.1, np.inf, 0.1, 0.1), runs=(0, 0, 0), actuation=ACTUATION):
    watchdog = ControllerWatchdog(make_arm_model(), NORMAL_AGES, 0.005, 0.01, 1e-3,
                                  MAX_RANGE, LIMIT)
    context = watchdog.CreateDefaultContext()
    context.SetTime(t)
    fix = {"actuation": actuation, "measured_state": x, "wrench": wrench,
           "ranges": np.asarray(ranges, float), "sample_times": t - np.asarray(ages),
           "sequence_gaps": np.asarray(gaps, float), "rejected_runs": np.asarray(runs, float)}
    for name, value in fix.items():
        watchdog.GetInputPort(name).FixValue(context, value)
    return watchdog, context


def _out(watchdog, context):
    return (watchdog.GetOutputPort("actuation").Eval(context).copy(),
            watchdog.GetOutputPort("faults").Eval(context).copy(),
            watchdog.GetOutputPort("tripped").Eval(context)[0])


def _hold(x):
    """The hold at x, from DampedHold on a scratch system (its own tests: RobotWatchdog)."""
    from pydrake.systems.framework import LeafSystem

    system = LeafSystem()
    hold = DampedHold(system, make_arm_model(), 0.01)
    return hold.torque(system.CreateDefaultContext(), x)


@pytest.mark.parametrize("fix", [
    dict(ages=(0.0, 0.0, 0.0)),
    # 5 ms is not older than 5 ms; the 100 Hz ranges are normally up to 10 ms old: 15 ms ok
    dict(ages=(0.005, 0.005, 0.015)),
    # at the radar's maximum range, or no return at all; 9 rejected in a row is below 10
    dict(ranges=(MAX_RANGE, np.inf, 0.0, 0.1)), dict(runs=(LIMIT - 1, 3, LIMIT - 1)),
])
def test_a_sound_status_passes_the_controllers_torques(fix):
    torque, faults, tripped = _out(*_watchdog(**fix))
    np.testing.assert_array_equal(torque, ACTUATION)
    np.testing.assert_array_equal(faults, [0, 0, 0, 0])
    assert tripped == 0


@pytest.mark.parametrize("ages, stale_status", [((0.006, 0.0, 0.0), True),
                                                ((0.0, 0.006, 0.0), False),
                                                ((0.0, 0.0, 0.016), False)])
def test_a_stale_channel_trips_the_hold(ages, stale_status, caplog):
    watchdog, context = _watchdog(ages=ages)
    torque, faults, tripped = _out(watchdog, context)
    assert tripped == 1 and list(faults) == [1, 0, 0, 0]
    context.SetDiscreteState(watchdog.EvalUniquePeriodicDiscreteUpdate(context).value())
    assert "ms old (limit" in caplog.text and "force command zeroed" in caplog.text
    if stale_status:
        # no fresh arm status yet: nothing valid to hold at -> no torque rather than a guess
        np.testing.assert_array_equal(torque, np.zeros(6))
    else:
        # the arm status is fresh: hold at it, damping its measured speed
        np.testing.assert_allclose(torque, _hold(X), rtol=1e-12)


def test_a_stale_status_holds_gravity_at_the_last_valid_one():
    watchdog, context = _watchdog()
    context.SetDiscreteState(watchdog.EvalUniquePeriodicDiscreteUpdate(context).value())
    watchdog.GetInputPort("sample_times").FixValue(context, [1.0 - 0.006, 1.0, 1.0])
    watchdog.GetInputPort("measured_state").FixValue(context, X + 1.0)  # stale, ignored
    torque, faults, tripped = _out(watchdog, context)
    assert tripped == 1
    np.testing.assert_allclose(torque, _hold(np.r_[Q0, np.zeros(6)]), rtol=1e-12)


@pytest.mark.parametrize("fix, fault", [
    (dict(gaps=(0, 1, 0)), [0, 1, 0, 0]),
    (dict(wrench=np.r_[np.zeros(5), np.nan]), [0, 0, 1, 0]),
    (dict(ranges=(0.1, np.nan, 0.1, 0.1)), [0, 0, 1, 0]),
    (dict(ranges=(0.1, -0.01, 0.1, 0.1)), [0, 0, 1, 0]),
    # finite, but no radar reads it: a driver's "maximum" sentinel, or just past the range
    (dict(ranges=(0.1, np.finfo(float).max, 0.1, 0.1)), [0, 0, 1, 0]),  # 1.8e308
    (dict(ranges=(0.1, 0.1, MAX_RANGE * (1 + 1e-9), 0.1)), [0, 0, 1, 0]),
    (dict(x=np.r_[X[:11], np.inf]), [0, 0, 1, 0]),
    (dict(actuation=np.r_[ACTUATION[:5], np.nan]), [0, 0, 1, 0]),
    (dict(runs=(0, LIMIT, 0)), [0, 0, 0, 1]),
])
def test_gaps_unusable_values_and_rejected_runs_trip_and_the_trip_latches(fix, fault):
    watchdog, context = _watchdog(**fix)
    torque, faults, tripped = _out(watchdog, context)
    assert tripped == 1 and list(faults) == fault
    assert not np.array_equal(torque, ACTUATION)
    context.SetDiscreteState(watchdog.EvalUniquePeriodicDiscreteUpdate(context).value())
    # a sound status afterwards: still the hold
    for name, value in (("measured_state", X), ("wrench", np.zeros(6)),
                        ("ranges", [0.1, np.inf, 0.1, 0.1]), ("sample_times", [1.0] * 3),
                        ("sequence_gaps", np.zeros(3)), ("rejected_runs", np.zeros(3)),
                        ("actuation", ACTUATION)):
        watchdog.GetInputPort(name).FixValue(context, np.asarray(value, float))
    torque, faults, tripped = _out(watchdog, context)
    assert tripped == 1 and list(faults) == [0, 0, 0, 0]
    np.testing.assert_allclose(torque, _hold(X), rtol=1e-12)


def test_a_status_whose_hold_overflows_holds_the_last_valid_one_at_rest():
    # v = 1e306 rad/s is finite, but H v / T is not: never a non-finite torque
    watchdog, context = _watchdog()
    context.SetDiscreteState(watchdog.EvalUniquePeriodicDiscreteUpdate(context).value())
    huge = np.r_[Q0 + 0.1, np.full(6, 1e306)]
    watchdog.GetInputPort("measured_state").FixValue(context, huge)
    watchdog.GetInputPort("actuation").FixValue(context, np.full(6, np.inf))
    with np.errstate(over="ignore", invalid="ignore"):
        assert not np.all(np.isfinite(_hold(huge)))
    torque, faults, tripped = _out(watchdog, context)
    assert tripped == 1 and list(faults) == [0, 0, 1, 0]
    np.testing.assert_allclose(torque, _hold(np.r_[Q0, np.zeros(6)]), rtol=1e-12)
    # and with no valid status before it, no torque rather than a guess
    fresh, context = _watchdog(x=huge, actuation=np.full(6, np.inf))
    np.testing.assert_array_equal(_out(fresh, context)[0], np.zeros(6))
