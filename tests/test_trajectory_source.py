"""Tests of TrajectorySource against profiles worked out by hand.

Reference chain: V, A, J = 0.5 m/s, 1 m/s^2, 5 m/s^3 and three segments of length 1 m
(along x only; diagonal in y-z with x fixed; diagonal in all three axes, backwards).
Each is long enough to reach both V and A (V >= A^2/J = 0.2 and L >= V^2/A + V A/J = 0.35),
so each is the 7-phase profile: jerk phases A/J = 0.2 s, constant-acceleration phases
V/A - A/J = 0.3 s, so each ramp to or from V takes 0.7 s and covers V/2 * 0.7 = 0.175 m;
the cruise covers the other 0.65 m in 1.3 s. T = 2.7 s = L/V + V/A + A/J = 2 + 0.5 + 0.2,
phase switches at 0, .2, .5, .7, 2.0, 2.2, 2.5, 2.7 s. With start delay 0.5 s and dwells (0.3, 0, 0.2) s:
departures 0.5, 3.5, 6.2 s; arrivals 0, 3.2, 6.2, 8.9 s; duration 9.1 s.
"""

import dataclasses as dc
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from grinding.planning.surface_raster import SurfacePlan
from grinding.systems.paper.trajectory_source import TrajectorySource

V, A, J = 0.5, 1.0, 5.0
P0 = np.array([0.2, -0.1, 0.5])
P1 = P0 + [1.0, 0.0, 0.0]
P2 = P1 + [0.0, 0.6, 0.8]
P3 = P2 - np.array([1.0, 2.0, 2.0]) / 3.0
WAYPOINTS = np.array([P0, P1, P2, P3])
DEPART = np.array([0.5, 3.5, 6.2])
ARRIVE = np.array([0.0, 3.2, 6.2, 8.9])
DURATION = 9.1
PHASE_SWITCHES = np.array([0.0, 0.2, 0.5, 0.7, 2.0, 2.2, 2.5, 2.7])

DT = 1e-3
REL = 1e-6


def make_chain():
    return TrajectorySource(
        WAYPOINTS, v_max=V, a_max=A, j_max=J, dwell_s=[0.3, 0.0, 0.2], start_delay_s=0.5
    )


def sample(system, times):
    """(r, dr, ddr) from the output ports at ``times`` (increasing multiples of the
    control period), each of shape (len(times), 3): the outputs are the plan sampled at
    the control period, so they are read from a simulation at those times."""
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    system.GetInputPort("pause").FixValue(context, [0.0])
    system.GetInputPort("hold").FixValue(context, [0.0])
    simulator.Initialize()
    ports = [system.GetOutputPort(name) for name in ("r_d", "dr_d", "ddr_d")]
    out = np.empty((3, len(times), 3))
    for k, t in enumerate(times):
        # To the sample time as Drake's periodic event computes it: the outputs are then
        # those the update at the sample before wrote for it.
        simulator.AdvanceTo(round(t / DT) * DT)
        for i, port in enumerate(ports):
            out[i, k] = port.Eval(context)
    return out


def plan(system, times):
    """(r, dr, ddr) of the plan itself (``evaluate``) at any ``times``, as ``sample``."""
    return np.array([system.evaluate(t) for t in times]).transpose(1, 0, 2)


@pytest.fixture(scope="module")
def chain():
    return make_chain()


@pytest.fixture(scope="module")
def dense(chain):
    times = np.arange(int(round((DURATION + 0.5) / DT)) + 1) * DT
    return times, sample(chain, times)


def test_ports(chain):
    assert chain.num_input_ports() == 2
    assert chain.GetInputPort("pause").size() == chain.GetInputPort("hold").size() == 1
    for name, size in (("r_d", 3), ("dr_d", 3), ("ddr_d", 3), ("normal_ref", 3),
                       ("path_end", 1), ("stage", 1)):
        assert chain.GetOutputPort(name).size() == size


def test_arrival_times_and_duration(chain):
    np.testing.assert_allclose(chain.arrival_times(), ARRIVE, rtol=0, atol=1e-9)
    assert chain.duration() == pytest.approx(DURATION, abs=1e-9)


def test_limits_hold_on_dense_samples(dense):
    times, (r, dr, ddr) = dense
    speed = np.linalg.norm(dr, axis=1)
    accel = np.linalg.norm(ddr, axis=1)
    # (a(t+dt) - a(t)) / dt is the mean of the jerk over [t, t+dt], so its norm is at most
    # max |jerk| exactly; the only slack needed is rounding, ~1e-16 m/s^2 / 1e-3 s.
    jerk = np.linalg.norm(np.diff(ddr, axis=0), axis=1) / DT
    assert speed.max() <= V * (1 + REL)
    assert accel.max() <= A * (1 + REL)
    assert jerk.max() <= J * (1 + REL)
    # Continuity of the acceleration: no jump between samples beyond J dt.
    assert np.abs(np.diff(ddr, axis=0)).max() <= J * DT + 1e-12
    # The limits are reached, not just respected: the profile is time-optimal.
    assert speed.max() == pytest.approx(V, rel=1e-9)
    assert accel.max() == pytest.approx(A, rel=1e-9)
    assert jerk.max() == pytest.approx(J, rel=1e-6)


def test_acceleration_continuous_at_switches(chain):
    # Every phase switch, arrival and departure, probed 1 us either side.
    eps = 1e-6
    switches = (DEPART[:, None] + PHASE_SWITCHES[None, :]).ravel()
    _, _, before = plan(chain, switches - eps)
    _, _, after = plan(chain, switches + eps)
    jumps = np.linalg.norm(after - before, axis=1)
    assert jumps.max() <= J * 2 * eps * (1 + REL)


def test_waypoints_reached_at_rest(chain):
    r, dr, ddr = sample(chain, ARRIVE)
    np.testing.assert_allclose(r, WAYPOINTS, rtol=0, atol=1e-9)
    np.testing.assert_allclose(dr, 0.0, atol=1e-9)
    np.testing.assert_allclose(ddr, 0.0, atol=1e-9)


@pytest.mark.parametrize("i", [0, 1, 2], ids=["x_only", "yz_diagonal", "xyz_diagonal"])
def test_path_stays_on_straight_segment(dense, i):
    times, (r, dr, ddr) = dense
    inside = (times >= DEPART[i]) & (times <= ARRIVE[i + 1])
    start, end = WAYPOINTS[i], WAYPOINTS[i + 1]
    u = (end - start) / np.linalg.norm(end - start)
    e = r[inside] - start
    along = e @ u
    off_line = np.linalg.norm(e - np.outer(along, u), axis=1)
    assert off_line.max() < 1e-9
    assert along.min() >= -1e-12 and along.max() <= 1.0 + 1e-12
    # Velocity and acceleration point along the segment too.
    for x in (dr[inside], ddr[inside]):
        assert np.linalg.norm(x - np.outer(x @ u, u), axis=1).max() < 1e-9


@pytest.mark.parametrize("i", [0, 1, 2], ids=["x_only", "yz_diagonal", "xyz_diagonal"])
def test_profile_values_by_hand(chain, i):
    start, end = WAYPOINTS[i], WAYPOINTS[i + 1]
    u = end - start  # unit length by construction
    # End of the first constant-acceleration phase, tau = 0.5 s: s = J 0.2^3/6 +
    # 0.1*0.3 + A 0.3^2/2 = 1/150 + 0.075, ds = 0.1 + 0.3 = 0.4, dds = A.
    # Mid-cruise, tau = 1.35 s: ds = V, dds = 0, s = 0.35/2 + 0.5*(1.35 - 0.7).
    r, dr, ddr = sample(chain, DEPART[i] + np.array([0.5, 1.35]))
    s = np.array([1 / 150 + 0.075, 0.175 + 0.325])
    np.testing.assert_allclose(r, start + np.outer(s, u), rtol=0, atol=1e-12)
    np.testing.assert_allclose(dr, np.outer([0.4, V], u), rtol=0, atol=1e-12)
    np.testing.assert_allclose(ddr, np.outer([A, 0.0], u), rtol=0, atol=1e-12)


def test_duration_of_long_1d_segment_by_hand():
    # L = 0.8 m along z, v = 0.2, a = 0.5, j = 4: v >= a^2/j = 0.0625 and
    # L >= v^2/a + v a/j = 0.105, so T = L/v + v/a + a/j = 4 + 0.4 + 0.125 s.
    system = TrajectorySource([[0, 0, 1.0], [0, 0, 0.2]], v_max=0.2, a_max=0.5, j_max=4.0)
    assert system.duration() == pytest.approx(4.525, abs=1e-6)
    _, dr, _ = sample(system, [2.0])  # mid-cruise
    np.testing.assert_allclose(dr[0], [0.0, 0.0, -0.2], atol=1e-12)


def test_duration_of_short_1d_segment_by_hand():
    # L = 1 mm, j = 4: neither v nor a is reached; four jerk phases of tau each with
    # L = 2 j tau^3, so tau = (L / 2j)^(1/3) = 0.05 s and T = 0.2 s (peak a = j tau = 0.2,
    # peak v = j tau^2 = 0.01, below the limits).
    system = TrajectorySource([[0, 0, 0], [0, 1e-3, 0]], v_max=0.2, a_max=0.5, j_max=4.0)
    assert system.duration() == pytest.approx(0.2, abs=1e-6)
    _, dr, ddr = sample(system, [0.05, 0.1])
    np.testing.assert_allclose(ddr[0], [0, 0.2, 0], atol=1e-9)
    np.testing.assert_allclose(dr[1], [0, 0.01, 0], atol=1e-9)


def test_start_delay_and_dwell_hold_position(chain):
    holds = [
        (0, np.linspace(0.0, 0.5, 11)),  # start delay
        (1, np.linspace(3.2, 3.5, 11)),  # dwell at waypoint 1
        (3, np.linspace(8.9, 9.1, 11)),  # dwell at the last waypoint
        (3, np.array([9.1, 10.0, 100.0])),  # after the end
    ]
    for i, times in holds:
        r, dr, ddr = sample(chain, times)
        np.testing.assert_allclose(r, np.tile(WAYPOINTS[i], (len(times), 1)), atol=1e-12)
        np.testing.assert_allclose(dr, 0.0, atol=1e-12)
        np.testing.assert_allclose(ddr, 0.0, atol=1e-12)


def test_pause_stops_the_clock_and_resume_shifts_the_rest():
    # Segment 0 departs at 0.5 s. Paused from the update at t = 1.0 s (tau = 0.5 s into the
    # segment, the end of its constant-acceleration phase: s = 1/150 + 0.075 m) to the one
    # at 1.5 s, the outputs hold r there with dr = ddr = 0. Resumed, the plan runs 0.5 s
    # late: at t = 2.0 s it is where it was at 1.5 s (mid-cruise, tau = 1.0 s:
    # s = 0.175 + 0.5 * 0.3 = 0.325 m, ds = V, dds = 0). The update at the end time of an
    # AdvanceTo runs at the start of the next one.
    chain = make_chain()
    simulator = Simulator(chain)
    context = simulator.get_mutable_context()
    pause = chain.GetInputPort("pause")
    chain.GetInputPort("hold").FixValue(context, [0.0])
    u = P1 - P0

    def outputs():
        return [chain.GetOutputPort(name).Eval(context) for name in ("r_d", "dr_d", "ddr_d")]

    pause.FixValue(context, [math.nan])  # no signal runs the clock
    simulator.AdvanceTo(1.0)
    pause.FixValue(context, [1.0])
    for t in (1.2, 1.5):
        simulator.AdvanceTo(t)
        r, dr, ddr = outputs()
        np.testing.assert_allclose(r, P0 + (1 / 150 + 0.075) * u, rtol=0, atol=1e-12)
        assert np.all(dr == 0.0) and np.all(ddr == 0.0)
    pause.FixValue(context, [0.0])
    simulator.AdvanceTo(2.0)
    r, dr, ddr = outputs()
    np.testing.assert_allclose(r, P0 + 0.325 * u, rtol=0, atol=1e-12)
    np.testing.assert_allclose(dr, V * u, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ddr, 0.0, rtol=0, atol=1e-12)
    # The whole rest of the plan is late by the pause: waypoint 3 at 8.9 + 0.5 s.
    simulator.AdvanceTo(9.35)
    assert np.linalg.norm(outputs()[0] - P3) > 1e-6
    simulator.AdvanceTo(9.4)
    np.testing.assert_allclose(outputs()[0], P3, rtol=0, atol=1e-9)


GOOD = dict(waypoints=[[0, 0, 0], [1, 0, 0]], v_max=0.5, a_max=1.0, j_max=5.0)


@pytest.mark.parametrize(
    "bad, name",
    [
        (dict(waypoints=[[0, 0, 0]]), "waypoints"),
        (dict(waypoints=[[0, 0], [1, 0]]), "waypoints"),
        (dict(waypoints=[0.0, 1.0, 2.0]), "waypoints"),
        (dict(waypoints=[[0, 0, 0], [0, 0, 0]]), "waypoints"),
        (dict(waypoints=[[0, 0, 0], [1, 0, np.nan]]), "waypoints"),
        (dict(v_max=-0.5), "v_max"),
        (dict(a_max=0.0), "a_max"),
        (dict(j_max=np.inf), "j_max"),
        (dict(j_max="fast"), "j_max"),
        (dict(dwell_s=[0.1, 0.2]), "dwell_s"),
        (dict(dwell_s=[-0.1]), "dwell_s"),
        (dict(start_delay_s=-1.0), "start_delay_s"),
        (dict(control_period_s=0.0), "control_period_s"),
    ],
)
def test_bad_arguments_raise(bad, name):
    with pytest.raises(ValueError, match=name):
        TrajectorySource(**{**GOOD, **bad})


def test_hold_at_rest_defers_the_departure_and_a_short_one_changes_nothing():
    # Held from the start to the update at 1.0 s: the clock runs the 0.5 s start delay and
    # stops at the departure, so the plan leaves 0.5 s late: at 1.0 + tau it is where it
    # was at 0.5 + tau, the path's end 0.5 s later (+inf while held). A hold within the
    # dwell at waypoint 1 (3.2 - 3.5 s, shifted: 3.7 - 4.0 s) that ends before it changes
    # nothing.
    chain = make_chain()
    simulator = Simulator(chain)
    context = simulator.get_mutable_context()
    chain.GetInputPort("pause").FixValue(context, [0.0])
    hold = chain.GetInputPort("hold")
    hold.FixValue(context, [1.0])
    end = chain.GetOutputPort("path_end")
    simulator.AdvanceTo(0.7)
    np.testing.assert_allclose(chain.GetOutputPort("r_d").Eval(context), P0, atol=1e-12)
    assert end.Eval(context)[0] == math.inf
    simulator.AdvanceTo(1.0)
    hold.FixValue(context, [0.0])
    simulator.AdvanceTo(2.0)
    expected = chain.evaluate(1.5)
    for name, value in zip(("r_d", "dr_d", "ddr_d"), expected):
        np.testing.assert_allclose(chain.GetOutputPort(name).Eval(context), value, atol=1e-12)
    assert end.Eval(context)[0] == pytest.approx(DURATION + 0.5, abs=1e-9)
    simulator.AdvanceTo(3.8)
    hold.FixValue(context, [1.0])
    simulator.AdvanceTo(3.95)
    hold.FixValue(context, [0.0])
    simulator.AdvanceTo(5.0)
    np.testing.assert_allclose(chain.GetOutputPort("r_d").Eval(context), chain.evaluate(4.5)[0],
                               atol=1e-12)
    assert end.Eval(context)[0] == pytest.approx(DURATION + 0.5, abs=1e-9)


def test_hold_under_way_lets_the_motion_end_and_holds_the_next_departure():
    # Held from the update at 1.0 s (0.5 s into segment 0): the segment runs on to
    # waypoint 1 (3.2 s), its 0.3 s dwell runs out and the clock stops at 3.5 s.
    chain = make_chain()
    simulator = Simulator(chain)
    context = simulator.get_mutable_context()
    chain.GetInputPort("pause").FixValue(context, [0.0])
    chain.GetInputPort("hold").FixValue(context, [0.0])
    simulator.AdvanceTo(1.0)
    chain.GetInputPort("hold").FixValue(context, [1.0])
    simulator.AdvanceTo(2.0)
    np.testing.assert_allclose(chain.GetOutputPort("r_d").Eval(context), chain.evaluate(2.0)[0],
                               atol=1e-12)
    simulator.AdvanceTo(4.0)
    np.testing.assert_allclose(chain.GetOutputPort("r_d").Eval(context), P1, atol=1e-12)
    assert chain.GetOutputPort("path_end").Eval(context)[0] == math.inf


def wave_plan(q0, length, amplitude, normals_tilt):
    """A leg along +y from ``q0`` over ``length`` m whose targets leave the chord along +x
    by amplitude sin(pi s / length), every 10 mm; the normals turn about z from +x by
    ``normals_tilt`` rad at the start to -``normals_tilt`` at the end."""
    s = np.linspace(0.0, length, int(round(length / 0.01)) + 1)
    points = q0 + np.c_[amplitude * np.sin(np.pi * s / length), s, np.zeros_like(s)]
    angle = normals_tilt * (1 - 2 * s / length)
    normals = np.c_[np.cos(angle), np.sin(angle), np.zeros_like(s)]
    return SurfacePlan(legs=((points, normals),), offset_W=np.array([1.0, 0.0, 0.0]))


def test_a_plan_continues_the_scan_along_its_legs_on_the_surface():
    # The scan P0 -> P1 (1 m along x at V: 2.7 s), then, at rest there, the plan: a
    # connector P1 -> Q0 and the leg over 0.3 m with a 5 mm wave, its normals turning.
    q0, length = P1 + [0.0, 0.1, 0.0], 0.3
    source = TrajectorySource([P0, P1], v_max=V, a_max=A, j_max=J, accepts_plan=True,
                              normal_lead_s=0.1)
    assert source.num_input_ports() == 3
    simulator = Simulator(source)
    context = simulator.get_mutable_context()
    for name in ("pause", "hold"):
        source.GetInputPort(name).FixValue(context, [0.0])
    plan_port = source.GetInputPort("plan")
    plan_port.FixValue(context, SurfacePlan())
    port = {name: source.GetOutputPort(name) for name in
            ("r_d", "dr_d", "normal_ref", "path_end", "stage")}
    simulator.AdvanceTo(1.0)
    assert port["stage"].Eval(context)[0] == 0 and port["path_end"].Eval(context)[0] == math.inf
    assert np.all(np.isnan(port["normal_ref"].Eval(context)))
    simulator.AdvanceTo(3.5)  # the scan ended at 2.7 s: waiting at P1
    assert port["stage"].Eval(context)[0] == 1
    np.testing.assert_allclose(port["r_d"].Eval(context), P1, atol=1e-12)
    plan = wave_plan(q0, length, 0.005, 0.1)
    plan_port.FixValue(context, plan)
    points, normals = plan.legs[0]
    simulator.AdvanceTo(3.6)
    assert port["stage"].Eval(context)[0] == 2
    np.testing.assert_allclose(port["normal_ref"].Eval(context), normals[0], atol=1e-12)
    end = port["path_end"].Eval(context)[0]
    assert 3.6 < end < 3.6 + 3.0
    r, speed = [], []
    while context.get_time() < end + 0.2:
        simulator.AdvanceTo(context.get_time() + DT)
        r.append(port["r_d"].Eval(context).copy())
        speed.append(np.linalg.norm(port["dr_d"].Eval(context)))
    r = np.array(r)
    # Every target is passed (within a period's travel), at most at V, the end at rest.
    gaps = np.min(np.linalg.norm(r[:, None, :] - points[None, :, :], axis=2), axis=0)
    assert gaps.max() <= V * DT
    assert max(speed) <= V * (1 + 1e-9) and speed[-1] == 0.0
    np.testing.assert_allclose(r[-1], points[-1], atol=1e-12)
    np.testing.assert_allclose(port["normal_ref"].Eval(context), normals[-1], atol=1e-12)
    assert port["path_end"].Eval(context)[0] == end


def test_a_leg_whose_last_two_targets_coincide_ends_on_the_last():
    # A step-over as the map's planner gives it on a long raster: targets every 20 mm over
    # 60 mm, 1e-8 m off the chord, the last 1e-10 m short of the one before it along the
    # chord. The spline's knots must rise strictly: the near-duplicate gives way to the
    # leg's last target.
    q0 = P1 + [0.0, 0.1, 0.0]
    s = np.array([0.0, 0.02, 0.04, 0.06, 0.06 - 1e-10])
    points = q0 + np.c_[[0.0, 2.6e-8, -1.7e-8, 0.0, 1e-8], s, np.zeros(5)]
    normals = np.tile([1.0, 0.0, 0.0], (5, 1))
    plan = SurfacePlan(legs=((points, normals),), offset_W=np.array([1.0, 0.0, 0.0]))
    source = TrajectorySource([P0, P1], v_max=V, a_max=A, j_max=J, accepts_plan=True)
    simulator = Simulator(source)
    context = simulator.get_mutable_context()
    for name in ("pause", "hold"):
        source.GetInputPort(name).FixValue(context, [0.0])
    source.GetInputPort("plan").FixValue(context, SurfacePlan())
    simulator.AdvanceTo(3.5)  # the scan ended at 2.7 s: waiting at P1
    source.GetInputPort("plan").FixValue(context, plan)
    simulator.AdvanceTo(3.6)
    end = source.GetOutputPort("path_end").Eval(context)[0]
    assert 3.6 < end < 3.6 + 3.0
    simulator.AdvanceTo(end + 0.1)
    np.testing.assert_allclose(source.GetOutputPort("r_d").Eval(context), points[-1],
                               atol=1e-12)


def test_a_paused_plan_asks_for_the_normal_where_it_stands():
    # The plan of the test above; paused 0.5 s into its leg: normal_ref, which runs
    # normal_lead_s = 0.1 s ahead on the moving clock, is the normal at the held r_d
    # (the normals turn linearly in s, the arc along the chord +y: angle 0.1 (1 - 2 s / L)
    # about z); running again, it looks ahead once more.
    q0, length = P1 + [0.0, 0.1, 0.0], 0.3
    source = TrajectorySource([P0, P1], v_max=V, a_max=A, j_max=J, accepts_plan=True,
                              normal_lead_s=0.1)
    simulator = Simulator(source)
    context = simulator.get_mutable_context()
    pause = source.GetInputPort("pause")
    pause.FixValue(context, [0.0])
    source.GetInputPort("hold").FixValue(context, [0.0])
    source.GetInputPort("plan").FixValue(context, wave_plan(q0, length, 0.0, 0.1))
    r_d, normal = source.GetOutputPort("r_d"), source.GetOutputPort("normal_ref")

    def normal_at(s):
        angle = 0.1 * (1 - 2 * s / length)
        return np.array([math.cos(angle), math.sin(angle), 0.0])

    simulator.AdvanceTo(3.5)  # the scan over at 2.7 s, the plan taken in
    assert source.GetOutputPort("stage").Eval(context)[0] == 2
    start = context.get_time()
    while context.get_time() < start + 0.5 - DT / 2:  # the connector, then into the leg
        simulator.AdvanceTo(context.get_time() + DT)
    s_now = (r_d.Eval(context) - q0)[1]
    assert 0.0 < s_now < length
    assert np.linalg.norm(normal.Eval(context) - normal_at(s_now)) > 1e-3  # ahead
    pause.FixValue(context, [1.0])
    simulator.AdvanceTo(context.get_time() + 0.1)
    s_held = (r_d.Eval(context) - q0)[1]
    # The leg interpolates the normals' components between targets 10 mm apart (6.7e-3
    # rad): its angle departs from the linear one by at most 4.8e-9 rad.
    np.testing.assert_allclose(normal.Eval(context), normal_at(s_held), rtol=0.0, atol=5e-9)
    pause.FixValue(context, [0.0])
    simulator.AdvanceTo(context.get_time() + 0.01)
    assert np.linalg.norm(normal.Eval(context) - normal_at((r_d.Eval(context) - q0)[1])) > 1e-3


def test_a_plan_that_is_not_final_waits_at_each_round_s_end_for_the_next():
    # The scan P0 -> P1 (2.7 s), the plan's round 0: the 0.3 m leg from Q0 (a connector
    # first), not final; at its end the clock waits (stage 3, path_end inf) where the
    # leg ended; round 1, a straight 0.1 m leg from there along -y, runs next; round 2,
    # final and empty, ends the path where round 1 left it.
    q0, length = P1 + [0.0, 0.1, 0.0], 0.3
    source = TrajectorySource([P0, P1], v_max=V, a_max=A, j_max=J, accepts_plan=True)
    simulator = Simulator(source)
    context = simulator.get_mutable_context()
    for name in ("pause", "hold"):
        source.GetInputPort(name).FixValue(context, [0.0])
    plan_port = source.GetInputPort("plan")
    raster = dc.replace(wave_plan(q0, length, 0.0, 0.0), final=False)
    plan_port.FixValue(context, raster)
    r_d, stage, end = (source.GetOutputPort(name) for name in ("r_d", "stage", "path_end"))
    simulator.AdvanceTo(3.0)
    assert stage.Eval(context)[0] == 2 and end.Eval(context)[0] == math.inf
    simulator.AdvanceTo(12.0)  # the connector and the leg: some 6 s
    q1 = q0 + [0.0, length, 0.0]
    assert stage.Eval(context)[0] == 3 and end.Eval(context)[0] == math.inf
    np.testing.assert_allclose(r_d.Eval(context), q1, atol=1e-12)
    points = q1 + np.outer(np.linspace(0.0, -0.1, 11), [0.0, 1.0, 0.0])
    plan_port.FixValue(context, SurfacePlan(((points, np.tile([1.0, 0.0, 0.0], (11, 1))),),
                                            raster.offset_W, round=1, final=False))
    simulator.AdvanceTo(12.01)
    assert stage.Eval(context)[0] == 2
    simulator.AdvanceTo(14.5)  # 0.1 m rest to rest at V, A, J: 1.4 s
    assert stage.Eval(context)[0] == 3
    np.testing.assert_allclose(r_d.Eval(context), points[-1], atol=1e-12)
    plan_port.FixValue(context, SurfacePlan((), raster.offset_W, round=2, final=True))
    simulator.AdvanceTo(14.6)
    assert stage.Eval(context)[0] == 2
    assert 14.5 <= end.Eval(context)[0] <= 14.51  # ended when the final round came
    np.testing.assert_allclose(r_d.Eval(context), points[-1], atol=1e-12)
