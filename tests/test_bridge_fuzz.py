"""Property-based fuzzing of the bridge's receivers and watchdogs: whatever arrives on the
bus, never a traceback, never a non-finite torque, never a stale one, and the trip exactly
at the cycle the watchdog's rules give. Each rule trips, alone, a stream made for it (and
one message short of its limit, not); among the random streams each rule is among the
first to trip somewhere.

Each example is a stream of cycles. At every cycle each channel sends its message, or not,
damaged or not: dropped, sent twice, sent a cycle late (after the next one: reordered),
followed by a copy of an older one, replaced or joined by bytes, one or a burst of them,
that are no message of its type (truncated, bytes after it, an array of the wrong length,
another channel's type, noise, a negative sequence number; for a command, torques that are
NaN or infinite), values that are NaN, +-inf, huge (the largest double, 1.8e308) or
negative, a stamp from long ago (stale) or, for a command, one answering a later status
(early). A small reference model restates the rules of the class docstrings (the
receiver's intake, the watchdog's limits) and says which cycle trips; the systems under
test must agree, cycle by cycle, and pass exactly the torques the rules pass.

The robot's side: CommandReceiver -> RobotWatchdog (the encoders fixed). The controller's
side: StatusReceiver -> ControllerWatchdog, with a joint-space PD law (a MatrixGain on the
received state) standing in for the controller, so that the torques follow what arrived.
Seeded: the examples repeat from run to run (``FUZZ_SEED`` changes them, ``FUZZ_EXAMPLES``
their number; under pytest-xdist hypothesis draws others).
"""

import contextlib
import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, MatrixGain

from grinding.bridge import messages as m
from grinding.bridge.command_receiver import CommandReceiver
from grinding.bridge.controller_watchdog import ControllerWatchdog
from grinding.bridge.robot_watchdog import RobotWatchdog
from grinding.bridge.status_receiver import CHANNELS, StatusReceiver
from grinding.bridge.transport import open_bus
from grinding.model.robot import make_arm_model
from grinding.scenario import Scenario

EXAMPLES = int(os.environ.get("FUZZ_EXAMPLES", 100))
H = 1e-3  # s, the robot's cycle and the control period
CYCLES = 25
SOUND_CYCLES = 3
SCENARIO = Scenario()
B = SCENARIO.bridge
LIMIT = B.rejected_in_a_row
MAX_RANGE = SCENARIO.sensors.radars.max_range
RADAR_CYCLES = round(SCENARIO.sensors.radars.sample_period / H)  # 10
NORMAL_AGES_US = (0, 0, RADAR_CYCLES * 1000)  # arm status, 1 kHz wrench, 100 Hz ranges
MODEL = make_arm_model()
Q0 = np.array(SCENARIO.arm.q0)
X = np.r_[Q0, 0.1, -0.2, 0.3, 0.5, -0.4, 0.2]  # [q (rad); v (rad/s)]
TORQUE = np.array([1.0, -2.0, 3.0, -4.0, 5.0, -6.0])  # N m
PD = np.hstack([50.0 * np.eye(6), 5.0 * np.eye(6)])  # N m/rad, N m s/rad
HUGE = np.finfo(float).max  # 1.8e308: a driver's "maximum" sentinel
SETTINGS = dict(max_examples=EXAMPLES, deadline=None, database=None,
                suppress_health_check=list(HealthCheck))
FUZZ_SEED = int(os.environ.get("FUZZ_SEED", 23))
TYPES = {m.STATUS: m.lcmt_arm_status, m.COMMAND: m.lcmt_arm_command, m.RANGES: m.lcmt_ranges,
         m.WRENCH: m.lcmt_wrench}
BAD_BYTES = ("truncated", "trailing", "resized", "other_type", "noise", "negative_seq")
DAMAGE = ("ok", "drop", "twice", "late", "bad", "extra", "burst", "stale")


# --- The messages ---------------------------------------------------------------------

def _resized(channel: str, good: bytes) -> bytes:
    """A well-formed message of ``channel``'s type with one value too many."""
    msg = TYPES[channel].decode(good)
    if channel == m.STATUS:
        s = msg.status
        s.num_joints = 7
        for name in ("joint_position_measured", "joint_velocity_estimated",
                     "joint_position_commanded", "joint_position_ipo", "joint_torque_measured",
                     "joint_torque_commanded", "joint_torque_external"):
            setattr(s, name, list(getattr(s, name)) + [0.0])
    elif channel == m.COMMAND:
        msg.command.num_torques = 7
        msg.command.joint_torque = list(msg.command.joint_torque) + [0.0]
    elif channel == m.RANGES:
        r = msg.ranges
        r.dim, r.val, r.coord = 5, list(r.val) + [0.1], list(r.coord) + ["radar_5"]
    else:  # a wrench has no array: the bytes of another one after it
        return good + good
    return msg.encode()


def _bad_bytes(draw, channel: str, good: bytes) -> bytes:
    """Bytes on ``channel`` that are no message of its type."""
    kind = draw(st.sampled_from(BAD_BYTES))
    if kind == "truncated":
        return good[:draw(st.integers(0, len(good) - 1))]
    if kind == "trailing":
        return good + draw(st.binary(min_size=1, max_size=64))
    if kind == "resized":
        return _resized(channel, good)
    if kind == "other_type":
        others = [c for c in m.DECODERS if c != channel]
        return {m.STATUS: m.encode_status(0, 0, X, TORQUE), m.WRENCH: m.encode_wrench(
            0, 0, np.zeros(6)), m.RANGES: m.encode_ranges(0, 0, [0.1] * 4),
            m.COMMAND: m.encode_command(0, 0, TORQUE)}[draw(st.sampled_from(others))]
    if kind == "noise":
        return draw(st.binary(max_size=200))
    return None  # negative_seq: the caller encodes its message with seq < 0


def _damaged(draw, damage: str, channel: str, good: bytes, valid, bad_seq) -> list:
    """[(bytes, valid or None)] of a message ``good`` (``valid``: what the rules see of it)
    under ``damage`` other than a change of its values or stamp; ``bad_seq(n)``: its bytes
    with the sequence number n < 0."""
    if damage == "drop":
        return []
    if damage == "twice":
        return [(good, valid)] * 2
    if damage not in ("bad", "extra", "burst"):
        return [(good, valid)]
    count = draw(st.integers(2, 2 * LIMIT)) if damage == "burst" else 1
    bad = [(_bad_bytes(draw, channel, good) or bad_seq(-draw(st.integers(1, 1000))), None)
           for _ in range(count)]
    if damage == "bad":
        return bad
    cut = draw(st.integers(0, count))  # the message among the bad ones
    return bad[:cut] + [(good, valid)] + bad[cut:]


def _link(draw, damages):
    """A link's character: the strategy of what happens to each message, drawn from one to
    three kinds of damage (or none), so that some links garble a message now and then and
    others most of them."""
    kinds = draw(st.lists(st.sampled_from(damages), min_size=1, max_size=3, unique=True))
    return st.sampled_from(kinds)


ODD = {"odd": [math.nan, math.inf, -math.inf, -0.01],
       "huge": [HUGE, -HUGE, HUGE, -HUGE, 1e300]}


def _odd_values(draw, size: int, good, kind="odd") -> np.ndarray:
    """``good`` with some entries NaN, +-inf or negative (``kind`` "odd") or finite and huge,
    up to 1.8e308 ("huge")."""
    values = np.array(good, float)
    picks = draw(st.lists(st.tuples(st.integers(0, size - 1), st.sampled_from(ODD[kind])),
                          min_size=1, max_size=3))
    for i, v in picks:
        values[i] = v
    return values


# --- The robot's side: commands -------------------------------------------------------

@st.composite
def command_stream(draw):
    """[cycle k: [(bytes, what the rules see: None for rejected, else (utime, seq, torque))]]
    for the messages the receiver finds on the bus at its intake of cycle k; the first
    ``SOUND_CYCLES`` sound."""
    cycles = [[] for _ in range(CYCLES + 1)]
    link = _link(draw, DAMAGE + ("early", "odd", "huge"))
    for k in range(CYCLES):
        # the first commands sound (before one the robot waits, not a trip), then the link
        damage = draw(link) if k >= SOUND_CYCLES else "ok"
        answers, torque = k, TORQUE
        if damage == "stale":
            answers = k - draw(st.integers(1, 30))
        elif damage == "early":
            answers = k + draw(st.integers(1, 3))
        elif damage == "huge":  # finite: a valid command, applied as it is
            torque = _odd_values(draw, 6, TORQUE, "huge")
        elif damage == "odd":  # NaN or infinite torques: not a valid command
            torque = _odd_values(draw, 6, TORQUE)
            torque[0] = draw(st.sampled_from([math.nan, math.inf, -math.inf]))
        good = m.encode_command(answers * 1000, answers, torque)
        valid = (answers * 1000, answers, torque) if np.all(np.isfinite(torque)) else None
        sent = _damaged(draw, damage, m.COMMAND, good, valid, lambda seq: m.encode_command(
            answers * 1000, seq, torque))
        if damage == "late":  # after the next cycle's: the two arrive in the wrong order
            cycles[k + 1].extend(sent)
        else:
            cycles[k][:0] = sent  # before anything sent late into this cycle
    return cycles[:CYCLES]


def _robot_rules(cycles):
    """([(tripped, torque or None for the hold)] at t_{k+1}, what the plant applies then;
    the rule that tripped first, or None), from the class docstrings of CommandReceiver and
    RobotWatchdog."""
    held, waiting, run, longest, cause = None, [], 0, 0, None
    timeout_us = round(B.command_timeout_s * 1e6)
    out = []
    for k, arrived in enumerate(cycles):
        for _, valid in arrived:
            run = run + 1 if valid is None else 0
            longest = max(longest, run)
            if valid is not None:
                waiting.append(valid)
        due = [c for c in waiting if c[0] <= k * 1000]
        waiting = [c for c in waiting if c[0] > k * 1000]
        for command in due:  # in arrival order, the newest answering a status up to t_k
            if held is None or command[0] >= held[0]:
                held = command
        stale = held is not None and (k + 1) * 1000 - held[0] >= timeout_us
        cause = cause or ("stale" if stale else "rejected run" if longest >= LIMIT else None)
        out.append((cause is not None, None if cause or held is None else held[2]))
    return out, cause


def _robot_rig():
    bus = open_bus("memq://", "robot")
    builder = DiagramBuilder()
    receiver = builder.AddNamedSystem("command_receiver", CommandReceiver(bus, H))
    watchdog = builder.AddNamedSystem("robot_watchdog", RobotWatchdog(
        MODEL, B.command_timeout_s, B.hold_time_constant_s, H, LIMIT))
    for name in ("command", "command_time", "rejected_run"):
        builder.Connect(receiver.GetOutputPort(name), watchdog.GetInputPort(name))
    encoders = builder.AddNamedSystem("encoders", ConstantVectorSource(X))
    builder.Connect(encoders.get_output_port(), watchdog.GetInputPort("measured_state"))
    return bus, watchdog, builder.Build()


def _run_robot_side(cycles):
    """Feeds ``cycles`` (``command_stream``'s form) to CommandReceiver -> RobotWatchdog and
    checks every cycle against ``_robot_rules``; returns the rule that tripped first."""
    rules, cause = _robot_rules(cycles)
    bus, watchdog, diagram = _robot_rig()
    with contextlib.closing(bus):
        simulator = Simulator(diagram)
        simulator.Initialize()
        context = watchdog.GetMyContextFromRoot(simulator.get_context())
        hold = watchdog.GetOutputPort("actuation").Eval(context).copy()  # before a command
        for k, (arrived, (tripped, torque)) in enumerate(zip(cycles, rules)):
            for data, _ in arrived:
                bus.publish(m.COMMAND, data)
            simulator.AdvanceTo((k + 1) * H)  # the intake at t_k + h/2; the plant's t_k+1
            applied = watchdog.GetOutputPort("actuation").Eval(context)
            assert np.all(np.isfinite(applied)), (k, applied)
            assert watchdog.GetOutputPort("tripped").Eval(context)[0] == tripped, k
            if torque is None:  # the hold, at the fixed encoders
                np.testing.assert_allclose(applied, hold, rtol=1e-12, atol=1e-12)
            else:  # the command held, fresh (the rules checked its age)
                np.testing.assert_array_equal(applied, torque)
    return cause


def _sound_commands():
    return [[(m.encode_command(k * 1000, k, TORQUE), (k * 1000, k, TORQUE))]
            for k in range(CYCLES)]


def _commands_stop_after(k: int):
    cycles = _sound_commands()
    return cycles[:k + 1] + [[] for _ in cycles[k + 1:]]


def _burst_at(cycles, k: int, channel: str, count: int):
    """``cycles`` with ``count`` garbage messages on ``channel`` after cycle k's own."""
    cycles = [list(arrived) for arrived in cycles]
    garbage = (b"garbage", None) if channel == m.COMMAND else (channel, b"garbage", None)
    cycles[k] += [garbage] * count
    return cycles


@pytest.mark.parametrize("cycles, cause", [
    (_sound_commands(), None),
    (_commands_stop_after(5), "stale"),  # the command answering t = 5 ms, 10 ms old at 15
    (_burst_at(_sound_commands(), 5, m.COMMAND, LIMIT), "rejected run"),
    (_burst_at(_sound_commands(), 5, m.COMMAND, LIMIT - 1), None),
])
def test_each_rule_of_the_robot_side_trips_where_it_says(cycles, cause):
    assert _run_robot_side(cycles) == cause


def test_the_robot_side_takes_any_command_stream():
    seen = {}

    @seed(FUZZ_SEED)
    @settings(**SETTINGS)
    @given(command_stream())
    def check(cycles):
        cause = _run_robot_side(cycles)
        seen[cause] = seen.get(cause, 0) + 1

    check()
    print(seen)
    # Every rule is exercised, among the ones that trip first; and streams that do not trip.
    assert set(seen) == {None, "stale", "rejected run"}, seen


# --- The controller's side: the status -------------------------------------------------

GOOD = {m.STATUS: X, m.WRENCH: np.array([0.1, -0.2, 0.05, -90.0, 1.0, -0.5]),
        m.RANGES: np.array([0.12, 0.121, np.inf, 0.119])}
ENCODE = {m.STATUS: lambda t_us, seq, x: m.encode_status(t_us, seq, x, TORQUE),
          m.WRENCH: m.encode_wrench, m.RANGES: m.encode_ranges}


def _samples_due(k: int):
    """[(channel, utime, seq)] the robot sends at cycle k (StatusSender's schedule: the
    wrench and the status every cycle; range sample j at cycle j n_r + 1)."""
    due = [(m.WRENCH, k * 1000, k)]
    if k >= 1 and (k - 1) % RADAR_CYCLES == 0:
        j = (k - 1) // RADAR_CYCLES
        due.append((m.RANGES, j * RADAR_CYCLES * 1000, j))
    return due + [(m.STATUS, k * 1000, k)]


@st.composite
def status_stream(draw):
    """[cycle k: [(channel, bytes, None for rejected or (utime, seq, values))]], cycle 0
    sound (the robot's first samples, which initialize the controller), then some of the
    channels damaged."""
    cycles = [[] for _ in range(CYCLES + 1)]
    cycles[0] = [(c, ENCODE[c](0, 0, GOOD[c]), (0, 0, GOOD[c])) for c in GOOD]
    damaged = draw(st.sets(st.sampled_from(list(GOOD))))  # the others' links are sound
    links = {c: _link(draw, DAMAGE + ("odd", "huge", "replay")) if c in damaged
             else st.just("ok") for c in GOOD}
    for k in range(1, CYCLES):
        for channel, t_us, seq in _samples_due(k):
            damage = draw(links[channel])
            values = GOOD[channel]
            if damage == "stale":
                t_us -= draw(st.integers(1, 40)) * 1000
            elif damage in ("odd", "huge"):
                values = _odd_values(draw, len(values), values, damage)
            good = ENCODE[channel](t_us, seq, values)
            sent = [(channel, data, valid) for data, valid in _damaged(
                draw, damage, channel, good, (t_us, seq, values),
                lambda n: ENCODE[channel](t_us, n, values))]
            if damage == "replay":  # then a copy of one sent before, arriving now
                back = min(draw(st.integers(1, 3)), seq)
                old_us = t_us - back * (1000 if channel != m.RANGES else RADAR_CYCLES * 1000)
                sent.append((channel, ENCODE[channel](old_us, seq - back, values),
                             (old_us, seq - back, values)))
            if damage == "late":
                cycles[k + 1].extend(sent)
            else:
                cycles[k][:0] = sent  # (the channels' order within a cycle is kept)
    return cycles[:CYCLES]


def _usable(channel, values) -> bool:
    if channel == m.RANGES:
        return not np.any(np.isnan(values) | (values < 0)
                          | (np.isfinite(values) & (values > MAX_RANGE)))
    return bool(np.all(np.isfinite(values)))


def _controller_rules(cycles):
    """([(tripped, torque or None for the hold)] at t_k; the rules that tripped first, or
    None), from the class docstrings of StatusReceiver and ControllerWatchdog (torques: the
    PD law on the status shown)."""
    names = [c for c, _, _ in CHANNELS]
    shown = {c: None for c in names}  # (utime, seq, values)
    waiting = {c: [] for c in names}
    gaps, run, longest = ({c: 0 for c in names} for _ in range(3))
    timeout_us = round(B.status_timeout_s * 1e6)
    cause, out = None, []
    for k, arrived in enumerate(cycles):
        for channel, _, valid in arrived:
            run[channel] = run[channel] + 1 if valid is None else 0
            longest[channel] = max(longest[channel], run[channel])
            if valid is not None:
                waiting[channel].append(valid)
        for c in names:
            due = sorted((s for s in waiting[c] if s[0] <= k * 1000),
                         key=lambda s: (s[1], s[0]))
            waiting[c] = [s for s in waiting[c] if s[0] > k * 1000]
            if k == 0:  # initialization: the first sample of each channel
                due = due[:1]
            for sample in due:
                if shown[c] is not None and sample[1] < shown[c][1]:
                    continue  # older than the one shown
                if shown[c] is not None and sample[1] > shown[c][1] + 1:
                    gaps[c] += sample[1] - shown[c][1] - 1
                shown[c] = sample
        with np.errstate(over="ignore", invalid="ignore"):
            torque = PD @ shown[m.STATUS][2]
        faults = {
            "stale": any(k * 1000 - shown[c][0] > timeout_us + a
                         for c, a in zip(names, NORMAL_AGES_US)),
            "gap": any(gaps.values()),
            "rejected run": any(n >= LIMIT for n in longest.values()),
            "unusable value": not all(_usable(c, shown[c][2]) for c in names),
            "non-finite torque": not np.all(np.isfinite(torque))}
        cause = cause or (" + ".join(name for name, f in faults.items() if f) or None)
        out.append((cause is not None, None if cause else torque))
    return out, cause


def _controller_rig():
    bus = open_bus("memq://", "controller")
    builder = DiagramBuilder()
    receiver = builder.AddNamedSystem("status_receiver", StatusReceiver(bus, H))
    watchdog = builder.AddNamedSystem("controller_watchdog", ControllerWatchdog(
        MODEL, [a * 1e-6 for a in NORMAL_AGES_US], B.status_timeout_s,
        B.hold_time_constant_s, H, MAX_RANGE, LIMIT))
    law = builder.AddNamedSystem("pd_law", MatrixGain(PD))
    builder.Connect(receiver.GetOutputPort("measured_state"), law.get_input_port())
    builder.Connect(law.get_output_port(), watchdog.GetInputPort("actuation"))
    for _, name, _ in CHANNELS:
        builder.Connect(receiver.GetOutputPort(name), watchdog.GetInputPort(name))
    for name in ("sample_times", "sequence_gaps", "rejected_runs"):
        builder.Connect(receiver.GetOutputPort(name), watchdog.GetInputPort(name))
    return bus, receiver, watchdog, builder.Build()


LIMITS_US = np.array([round(B.status_timeout_s * 1e6) + a for a in NORMAL_AGES_US])


def _run_controller_side(cycles):
    """Feeds ``cycles`` (``status_stream``'s form) to StatusReceiver -> ControllerWatchdog
    (the PD law between) and checks every cycle against ``_controller_rules``; returns the
    rules that tripped first ("a + b"), or None."""
    rules, cause = _controller_rules(cycles)
    bus, receiver, watchdog, diagram = _controller_rig()
    with contextlib.closing(bus):
        simulator = Simulator(diagram)
        root = simulator.get_context()
        context = watchdog.GetMyContextFromRoot(root)
        times = receiver.GetOutputPort("sample_times")
        for k, (arrived, (tripped, torque)) in enumerate(zip(cycles, rules)):
            for channel, data, _ in arrived:
                bus.publish(channel, data)
            if k == 0:
                simulator.Initialize()
            simulator.AdvanceTo(k * H + 1e-7)  # just after the intake and the latch at t_k
            sent = watchdog.GetOutputPort("actuation").Eval(context)
            assert np.all(np.isfinite(sent)), (k, sent)
            assert watchdog.GetOutputPort("tripped").Eval(context)[0] == tripped, k
            if torque is not None:  # the controller's, computed from fresh samples only
                np.testing.assert_array_equal(sent, torque)
                shown = times.Eval(receiver.GetMyContextFromRoot(root))
                assert np.all(k * 1000 - np.round(shown * 1e6) <= LIMITS_US), k
    return cause


def _sound_status(change=None):
    """The robot's messages, cycle by cycle (``status_stream``'s form); ``change(channel,
    k, values)`` may return other values for one, or None to leave it out."""
    cycles = [[(c, ENCODE[c](0, 0, GOOD[c]), (0, 0, GOOD[c])) for c in GOOD]]
    for k in range(1, CYCLES):
        cycles.append([])
        for channel, t_us, seq in _samples_due(k):
            values = GOOD[channel] if change is None else change(channel, k, GOOD[channel])
            if values is not None:
                cycles[k].append((channel, ENCODE[channel](t_us, seq, values),
                                  (t_us, seq, values)))
    return cycles


@pytest.mark.parametrize("change, cause", [
    (None, None),
    # the status stops after 2 ms: older than 5 ms at 8 ms
    (lambda c, k, v: None if c == m.STATUS and k > 2 else v, "stale"),
    (lambda c, k, v: None if c == m.STATUS and k == 3 else v, "gap"),  # seen at 4 ms
    (lambda c, k, v: np.r_[v[:3], HUGE] if c == m.RANGES and k == 11 else v,
     "unusable value"),  # the 1.8e308 sentinel
    # finite, but 50 N m/rad x 1.8e308 rad is not: the torques alone trip
    (lambda c, k, v: np.r_[HUGE, v[1:]] if c == m.STATUS and k == 3 else v,
     "non-finite torque"),
])
def test_each_rule_of_the_controller_side_trips_where_it_says(change, cause):
    assert _run_controller_side(_sound_status(change)) == cause


@pytest.mark.parametrize("count, cause", [(LIMIT, "rejected run"), (LIMIT - 1, None)])
def test_a_run_of_rejected_status_messages_trips_at_the_limit(count, cause):
    assert _run_controller_side(_burst_at(_sound_status(), 3, m.WRENCH, count)) == cause


def test_the_controller_side_takes_any_status_stream():
    seen = {}

    @seed(FUZZ_SEED)
    @settings(**SETTINGS)
    @given(status_stream())
    def check(cycles):
        cause = _run_controller_side(cycles)
        seen[cause] = seen.get(cause, 0) + 1

    check()
    print(seen)
    # Every rule is exercised, among the ones that trip first; and streams that do not trip.
    first = {rule for cause in seen if cause for rule in cause.split(" + ")}
    assert None in seen and first == {"stale", "gap", "rejected run", "unusable value",
                                      "non-finite torque"}, seen
