"""Fault injection: the sensors' faults alone, the scenario's checks, and the closed loop
under each fault of the matrix against the requirements of grinding/analysis/faults.py: one
run per fault, shared by every test that reads it."""

import dataclasses as dc
import json
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput
from rigs import add_held_arm, held_logs, tool_weight_S

import grinding.analysis.faults
from grinding.analysis.fault_judging import HOLD_S, RECOVERY_DEADLINE_S, evaluate, fault_window
from grinding.analysis.fault_report import write_matrix
from grinding.analysis.faults import FAULTS, FAULTS_BY_NAME, Fault, apply_fault, run_fault, run_matrix
from grinding.analysis.metrics import compute_metrics, contact_signal
from grinding.model.robot import joint_limits, make_arm_model
from grinding.plant.contact_monitor import SIGNALS
from grinding.plant.world import world_plant
from grinding.scenario import Faults, Scenario, ScenarioError, load_scenario
from grinding.systems.safety.supervisor import CAUSES

# A window well inside the short sensor runs; samples within MARGIN of its ends are not
# asserted on (the 10 ms radar hold, event times rounded).
START, DURATION, MARGIN = 0.1, 0.2, 0.011


def held_readings(faults: Faults, *, seed=0, end=0.4, ft_noise=None):
    """The arm held at q0 in free space (the wall 0.12 m ahead of the radars, out of the
    disc's reach): logged t (s), F/T wrench (6) less the tool's weight (which the sensor
    reads) and radar ranges (4) at 1 kHz."""
    scenario = Scenario(faults=faults, seed=seed)
    if ft_noise is not None:
        sensors = scenario.sensors
        scenario = dc.replace(scenario, sensors=dc.replace(sensors, force_torque=dc.replace(
            sensors.force_torque, noise_std=list(ft_noise))))
    t, logs, world, world_context = held_logs(scenario, ["wrench", "ranges"], end)
    weight = tool_weight_S(world, world_context)  # held still
    return t, logs["wrench"] - weight, logs["ranges"]


def window(t):
    """Masks: surely inside the fault window, surely outside it (after the first plant
    step: the F/T's compensation uses the plant's body accelerations, zero at t = 0)."""
    inside = (t > START + MARGIN) & (t < START + DURATION - MARGIN)
    outside = (t > 0.002) & ((t < START - MARGIN) | (t > START + DURATION + MARGIN))
    return inside, outside


def faults(**kwargs) -> Faults:
    return Faults(start_s=START, duration_s=DURATION, **kwargs)


# --- the sensors alone ------------------------------------------------------------------


def test_no_fault_readings():
    # Held in free space, compensated: the F/T reads ~0; every radar 1.5 - 1.38 = 0.12 m.
    t, wrench, ranges = held_readings(Faults())
    np.testing.assert_allclose(wrench[t > 0.002], 0.0, atol=0.05)
    np.testing.assert_allclose(ranges, 0.12, atol=1e-3)


def test_dead_radars_read_no_return_only_inside_the_window():
    t, _, ranges = held_readings(faults(radars_dead=[1, 3]))
    inside, outside = window(t)
    assert np.all(np.isinf(ranges[inside][:, [0, 2]]))
    np.testing.assert_allclose(ranges[inside][:, [1, 3]], 0.12, atol=1e-3)
    np.testing.assert_allclose(ranges[outside], 0.12, atol=1e-3)


def test_radar_spikes_jump_by_the_amount_at_the_probability():
    t, _, ranges = held_readings(faults(radar_spike_m=0.05, radar_spike_probability=0.5))
    inside, outside = window(t)
    samples = ranges[inside][::10]  # one logged row per 10 ms radar sample
    spiked = np.isclose(samples, 0.17, atol=1e-3)
    assert np.all(spiked | np.isclose(samples, 0.12, atol=1e-3))
    # 18 samples x 4 radars = 72 draws at p = 0.5: std 4.2, so 36 +- 21 is 5 sigma.
    assert 15 <= spiked.sum() <= 57
    np.testing.assert_allclose(ranges[outside], 0.12, atol=1e-3)


def test_radar_noise_burst():
    t, _, ranges = held_readings(faults(radar_noise_std=0.01))
    inside, outside = window(t)
    samples = ranges[inside][::10]
    # 72 draws of std 1 cm: the sample std lies within 0.6-1.4 cm (well beyond 4 sigma).
    assert 0.006 < np.std(samples - 0.12) < 0.014
    np.testing.assert_allclose(ranges[outside], 0.12, atol=1e-3)


def test_ft_bias_appears_only_inside_the_window():
    bias = [0.2, 0.0, -0.3, 5.0, 0.0, -2.0]
    t, wrench, _ = held_readings(faults(ft_bias=bias))
    inside, outside = window(t)
    np.testing.assert_allclose(wrench[inside], np.tile(bias, (inside.sum(), 1)), atol=0.05)
    np.testing.assert_allclose(wrench[outside], 0.0, atol=0.05)


def test_ft_dropout_gives_nan_at_the_probability_inside_the_window():
    t, wrench, _ = held_readings(faults(ft_dropout_probability=0.3))
    inside, outside = window(t)
    dropped = np.isnan(wrench[inside])
    assert np.all(dropped.all(axis=1) == dropped.any(axis=1))  # all six or none
    n = inside.sum()  # ~178 samples: mean 53, std 6.1; +-30 is ~5 sigma
    assert abs(dropped[:, 0].sum() - 0.3 * n) < 30
    assert not np.any(np.isnan(wrench[outside]))


def test_ft_saturation_clips_forces_and_torques():
    # A 500 N / 50 N m bias would read through; saturation at 100 N clips the forces to
    # 100 N and the torques to 100 x 0.1 = 10 N m, keeping the sign.
    bias = [50.0, 0.0, -50.0, 500.0, -500.0, 0.0]
    t, wrench, _ = held_readings(faults(ft_bias=bias, ft_saturation_N=100.0))
    inside, outside = window(t)
    expected = np.tile([10.0, 0.0, -10.0, 100.0, -100.0, 0.0], (inside.sum(), 1))
    np.testing.assert_allclose(wrench[inside], expected, atol=0.05)
    np.testing.assert_allclose(wrench[outside], 0.0, atol=0.05)


def test_ft_noise_burst_leaves_the_sensor_noise_as_it_was():
    base = [0.01] * 3 + [0.1] * 3
    burst = faults(ft_noise_std=[0.5] * 3 + [5.0] * 3)
    t, plain, _ = held_readings(Faults(), ft_noise=base)
    t2, noisy, _ = held_readings(burst, ft_noise=base)
    inside, outside = window(t)
    np.testing.assert_array_equal(t, t2)
    # Outside the window exactly the readings of the sensor without faults.
    np.testing.assert_array_equal(noisy[outside], plain[outside])
    extra = (noisy - plain)[inside]
    np.testing.assert_allclose(np.std(extra[:, 3:]), 5.0, rtol=0.15)
    np.testing.assert_allclose(np.std(extra[:, :3]), 0.5, rtol=0.15)


def test_ft_frozen_repeats_its_first_reading_in_the_window():
    # Noisy, so that a healthy reading changes every sample: inside the window every
    # reading is bit for bit the first one in it; outside, those of the sensor without it.
    noise = [0.01] * 3 + [0.1] * 3
    t, plain, _ = held_readings(Faults(), ft_noise=noise)
    _, frozen, _ = held_readings(faults(ft_frozen=True), ft_noise=noise)
    inside, outside = window(t)
    # The sample taken at the window's start: a logger publishes before the updates of its
    # time, so it logs it one sample later.
    first = np.searchsorted(t, START) + 1
    np.testing.assert_array_equal(frozen[inside], np.tile(plain[first], (inside.sum(), 1)))
    np.testing.assert_array_equal(frozen[outside], plain[outside])
    assert np.all(np.diff(plain[inside], axis=0) != 0.0)  # the healthy reading moves


def test_one_ft_component_frozen_repeats_while_the_others_stay_live():
    # f_x (component 4) repeats the window's first sample; the other five are the sensor's
    # without the fault, bit for bit.
    noise = [0.01] * 3 + [0.1] * 3
    t, plain, _ = held_readings(Faults(), ft_noise=noise)
    _, frozen, _ = held_readings(faults(ft_frozen_components=[4]), ft_noise=noise)
    inside, outside = window(t)
    first = np.searchsorted(t, START) + 1
    np.testing.assert_array_equal(frozen[inside, 3], np.full(inside.sum(), plain[first, 3]))
    np.testing.assert_array_equal(np.delete(frozen, 3, axis=1), np.delete(plain, 3, axis=1))
    np.testing.assert_array_equal(frozen[outside], plain[outside])


def rolling_arm_readings(fault):
    """(t, measured, true): the encoders' reading and the arm's true state, logged every
    1 ms for 0.4 s, of the held arm rolled by a 3 N m disc torque, with ``fault``."""
    builder = DiagramBuilder()
    world = add_held_arm(builder, Scenario(faults=fault), disc_torque=3.0)
    logs = [LogVectorOutput(world.GetOutputPort(name), builder, 1e-3)
            for name in ("measured_state", "arm_state")]
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant = world_plant(world)
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), Scenario().arm.q0)
    Simulator(diagram, context).AdvanceTo(0.4)
    t = logs[0].FindLog(context).sample_times()
    measured, true = (log.FindLog(context).data().T for log in logs)
    return t, measured, true


def test_encoders_frozen_repeat_their_first_reading_in_the_window():
    # A 3 N m disc torque rolls the held arm's joint 4 over the first second (the held arm
    # at rest would be a fixed point: its true state repeats too). Inside the window the
    # reading stays the true state of the window's first sample while the arm moves on;
    # outside it is the true state.
    t, measured, true = rolling_arm_readings(faults(encoders_frozen=True))
    inside, outside = window(t)
    # The state the encoders sample at the window's start, after the plant's step there: a
    # logger publishes before the updates of its time, so it logs it one sample later.
    first = np.searchsorted(t, START) + 1
    np.testing.assert_array_equal(measured[inside], np.tile(true[first], (inside.sum(), 1)))
    np.testing.assert_array_equal(measured[outside], true[outside])
    assert np.all(np.diff(true[inside], axis=0)[:, 3] != 0.0)  # joint 4 rolls on


def test_one_encoder_frozen_repeats_its_joint_while_the_others_stay_live():
    # Joint 4's q and v hold the window's first sample while it rolls on; the other joints
    # read their true state.
    t, measured, true = rolling_arm_readings(faults(encoders_frozen_joints=[4]))
    inside, outside = window(t)
    first = np.searchsorted(t, START) + 1
    joint = [3, 9]  # q_4 and v_4
    np.testing.assert_array_equal(measured[np.ix_(inside, joint)],
                                  np.tile(true[first, joint], (inside.sum(), 1)))
    np.testing.assert_array_equal(np.delete(measured, joint, axis=1),
                                  np.delete(true, joint, axis=1))
    np.testing.assert_array_equal(measured[outside], true[outside])


def test_same_seed_same_readings_other_seed_others():
    f = faults(radar_spike_m=0.05, radar_spike_probability=0.3, radar_noise_std=0.002,
               ft_noise_std=[0.5] * 6, ft_dropout_probability=0.2)
    a, b, c = (held_readings(f, seed=s, end=0.25) for s in (3, 3, 4))
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)  # NaN where NaN
    inside, _ = window(a[0])
    assert not np.array_equal(a[1][inside], c[1][inside], equal_nan=True)
    assert not np.array_equal(a[2][inside], c[2][inside])


# --- the scenario -----------------------------------------------------------------------


def test_default_faults_inject_nothing():
    f = load_scenario().faults
    assert f == Faults()
    assert (f.radars_dead, f.ft_dropout_probability, f.ft_saturation_N, f.impact_factor) \
        == ([], 0.0, 0.0, 1.0)
    assert (f.start_s, f.duration_s) == (2.5, 1.0)
    assert f.in_window(2.5) and f.in_window(3.49) and not f.in_window(3.5)


@pytest.mark.parametrize("text, names", [
    ("faults: {radars_dead: [0]}", ["faults.radars_dead", "[0]", "1, 2, 3, 4"]),
    ("faults: {radars_dead: [5, 1]}", ["faults.radars_dead", "[5, 1]"]),
    ("faults: {radars_dead: [2, 2]}", ["faults.radars_dead", "distinct"]),
    ("faults: {radars_dead: [1.5]}", ["faults.radars_dead[0]", "expected a whole number"]),
    ("faults: {start_s: -1.0}", ["faults.start_s", "-1.0", ">= 0"]),
    ("faults: {duration_s: -0.5}", ["faults.duration_s", "-0.5"]),
    ("faults: {radar_spike_probability: 1.5}",
     ["faults.radar_spike_probability", "1.5", "[0, 1]"]),
    ("faults: {radar_spike_m: 3.0}", ["faults.radar_spike_m", "3.0", "[-1, 1] m"]),
    ("faults: {radar_noise_std: -0.01}", ["faults.radar_noise_std", "non-negative"]),
    ("faults: {ft_bias: [0, 0, 5]}", ["faults.ft_bias", "6 finite"]),
    ("faults: {ft_noise_std: [0, 0, 0, -1, 0, 0]}", ["faults.ft_noise_std", "non-negative"]),
    ("faults: {ft_dropout_probability: -0.1}",
     ["faults.ft_dropout_probability", "-0.1", "probability"]),
    ("faults: {ft_saturation_N: -100.0}", ["faults.ft_saturation_N", "-100.0", "0 ="]),
    ("faults: {impact_factor: -1.0}", ["faults.impact_factor", "-1.0", "[0, 100]"]),
    ("faults: {radar_dead: [1]}", ["faults.radar_dead", "did you mean 'radars_dead'"]),
])
def test_bad_faults_name_the_field(text, names):
    with pytest.raises(ScenarioError) as error:
        load_scenario(text=text)
    for name in names:
        assert name in str(error.value)


def test_fault_overrides_merge_onto_the_base():
    base = Scenario(seed=7)
    assert apply_fault(base, "none") == base
    hole = apply_fault(base, "wall_hole")
    assert (hole.wall.feature, hole.wall.feature_y, hole.seed) == ("hole", 0.1, 7)
    assert hole.wall.surface_point == base.wall.surface_point
    dark = apply_fault(base, "approach_radars_1_2_dead").faults
    assert (dark.radars_dead, dark.start_s, dark.duration_s) == ([1, 2], 0.7, 1.0)
    for fault in FAULTS:  # every override is a valid scenario
        apply_fault(base, fault)


def test_a_fault_on_another_wall_merges_its_scenario_file_first():
    # The file's keys, then the override's, onto the base: the seed stays the base's.
    tilted = apply_fault(Scenario(seed=7), "tilted_approach_radars_2_3_dead")
    assert (tilted.wall.yaw_deg, tilted.faults.radars_dead, tilted.seed) == (10.0, [2, 3], 7)
    curved = apply_fault(Scenario(seed=7), "curved_sliding_radars_all_dead")
    assert (curved.wall.shape, curved.wall.radius, curved.controller.wall_curvature_max) \
        == ("cylinder", 1.0, 1.0)
    assert (curved.faults.start_s, curved.faults.radars_dead) == (2.5, [1, 2, 3, 4])


@pytest.mark.parametrize("kwargs, names", [
    (dict(base="tilted.yaml"), ["fault x", "base", "'tilted.yaml'", "no such file"]),
    (dict(snapshot_error_N=-1.0), ["fault x", "snapshot_error_N", "-1.0", ">= 0"]),
    (dict(snapshot_recovery_s=math.inf), ["fault x", "snapshot_recovery_s", "inf"]),
])
def test_bad_fault_names_the_field(kwargs, names):
    with pytest.raises(ScenarioError) as error:
        Fault(**{**dict(name="x", description="d", override="", snapshot_error_N=1.0,
                        snapshot_recovery_s=1.0), **kwargs})
    for name in names:
        assert name in str(error.value)


def test_each_fault_runs_past_its_recovery_deadline():
    # A sensor fault's window end + 1.0 s + HOLD_S: the sliding window's 3.5 s -> 5.0 s,
    # the approach window's 1.7 s -> 3.2 s.
    for fault in FAULTS:
        f = apply_fault(Scenario(), fault).faults
        if "start_s" in fault.override and not fault.safe_stop:  # a window to ride through
            assert fault.end_s == pytest.approx(
                f.start_s + f.duration_s + RECOVERY_DEADLINE_S + HOLD_S)
    assert FAULTS_BY_NAME["ft_noise"].end_s == pytest.approx(5.0)
    assert FAULTS_BY_NAME["approach_radar_spikes"].end_s == pytest.approx(3.2)


def test_each_sustained_fault_runs_into_the_hold():
    # Onset 2.5 s + detection + the longest release (126 N / 180 N/s = 0.7 s, or the stop
    # from 0.1 m/s, 0.5 m/s^2) + the 50 mm back-off (its jerk bound: (60 d / j)^(1/3) =
    # 1.063 s) + HOLD_S: ~5.1 s; the radars' detection is 0.18 m / 0.1 m/s = 1.8 s.
    sustained = [fault for fault in FAULTS if fault.safe_stop]
    assert {fault.safe_stop for fault in sustained} == {
        "ft_nonfinite", "ft_frozen", "encoders_frozen", "radars_dark"}
    for fault in sustained:
        f = apply_fault(Scenario(), fault).faults
        assert f.start_s == 2.5 and f.in_window(fault.end_s)  # to the end of the run
        detection = 1.8 if fault.safe_stop == "radars_dark" else 0.04
        assert 2.5 + detection + 0.7 + 1.063 + HOLD_S < fault.end_s \
            < 2.5 + detection + 1.1 + 1.063 + HOLD_S + 0.15


# --- the closed loop --------------------------------------------------------------------
# Each fault runs once, for its end_s, and every test below reads the same runs. Each test
# is in its fault's xdist group: with ``pytest -n 2 --dist loadgroup`` a fault's tests
# share one worker, and so one run.


def on(name, *values, marks=()):
    """pytest.param(name, *values) in the xdist group of the fault ``name``."""
    return pytest.param(name, *values, id="-".join(map(str, (name, *values))),
                        marks=[pytest.mark.xdist_group(name), *marks])


@pytest.fixture(scope="module")
def closed_loop():
    runs = {}

    def get(name):
        if name not in runs:
            runs[name] = run_fault(Scenario(), FAULTS_BY_NAME[name])
        return runs[name]
    return get


def _f_normal(run):
    return run.logs["contact_truth"][:, SIGNALS.index("f_normal")]


def _t_contact(run):
    touched = run.logs["contact_truth"][:, SIGNALS.index("in_contact")] > 0.5
    return run.t[np.argmax(touched)] if touched.any() else math.inf


def _met(requirement, run, fault):
    """Whether ``run`` meets ``requirement``, worked out here from the logs and the
    requirements' own numbers (grinding/analysis/faults.py's docstring), not by ``evaluate``."""
    s, t = run.scenario, run.t
    t_contact = _t_contact(run)
    if requirement == "completed":
        return run.failure is None and t[-1] == pytest.approx(fault.end_s, abs=1e-3)
    if requirement == "force_limit":  # 1.5 x 90 N after the 0.5 s impact window
        after = t > t_contact + 0.5
        return np.max(_f_normal(run)[after]) <= s.safety.force_limit_factor * s.task.force
    if requirement == "finite_actuation":
        return bool(np.all(np.isfinite(run.logs["actuation"])))
    if requirement == "force_recovery":
        onset, end = fault_window(run, t_contact)
        deadline = t_contact + 0.5 if end is None else end + 1.0
        error = np.abs(_f_normal(run) - run.logs["f_d"][:, 0])
        return t[-1] >= deadline + HOLD_S - 1e-9 and bool(np.all(error[t >= deadline] < 5.0))
    if requirement == "position_along_wall":
        e, x = run.logs["r_d"] - run.logs["p_tcp"], run.logs["x_tool"]
        along = np.linalg.norm(np.cross(e, x), axis=1)  # |e| sin(angle to the axis)
        return np.max(along[t >= t_contact]) <= 0.010
    if requirement == "no_safe_stop":
        return run.logs["safe_stop"][-1, 0] == 0
    if requirement in SAFE_STATE_CHECKS:
        return SAFE_STATE_CHECKS[requirement](run, fault)
    assert requirement == "joint_limits"
    limits = joint_limits(make_arm_model())
    lower, upper = (np.array(s.safety.joint_position_limits).T
                    if s.safety.joint_position_limits else (limits["lower"], limits["upper"]))
    q, v = run.logs["arm_state"][:, :6], run.logs["arm_state"][:, 6:]
    return bool(np.all((q >= lower) & (q <= upper))
                and np.all(np.abs(v) <= limits["velocity"])
                and np.all(np.abs(run.logs["actuation"]) < limits["effort"]))


@pytest.mark.parametrize("name, requirement", [
    on(fault.name, key) for fault in FAULTS for key in fault.requirements])
def test_fault_meets_the_requirement(closed_loop, name, requirement):
    # Every row meets every requirement: a miss is a failing test, with the requirement.
    fault = FAULTS_BY_NAME[name]
    run, metrics, row = closed_loop(name)
    met = _met(requirement, run, fault)
    assert row["requirements"][requirement] == met  # the table says what the logs say
    assert met, f"{fault.name} fails {requirement}: {fault.requirements[requirement]}"


@pytest.mark.parametrize("name", [on(fault.name) for fault in FAULTS if not fault.safe_stop])
def test_fault_regression_snapshot(closed_loop, name):
    # Not a requirement: the seed-0 behaviour plus ~30 %, to notice a change.
    fault = FAULTS_BY_NAME[name]
    run, metrics, row = closed_loop(name)
    assert row["force_error_max_from_onset_N"] <= fault.snapshot_error_N
    assert row["recovery_from_onset_s"] is not None
    assert row["recovery_from_onset_s"] <= fault.snapshot_recovery_s
    assert row["within_snapshot"]


@pytest.mark.parametrize("name, y_rim", [on("wall_edge", 0.1), on("wall_step_5mm", 0.1),
                                         on("wall_stiffness_x10", 0.1)])
def test_a_wall_feature_is_met_when_the_disc_rim_reaches_it(closed_loop, name, y_rim):
    # Sliding along +y at 0.1 m/s, the disc (radius 90 mm) reaches feature_y = 0.1 m when
    # its centre passes y = 0.01 m: within one 1 ms sample (0.1 mm) of it.
    run, metrics, row = closed_loop(name)
    i = np.searchsorted(run.t, row["t_fault_s"])
    y = run.logs["p_tcp"][i, 1] - run.scenario.wall.surface_point[1]
    assert y_rim - 0.090 < y <= y_rim - 0.090 + 2e-4
    assert row["t_fault_end_s"] == row["t_fault_s"]


@pytest.mark.xdist_group("wall_edge")
def test_at_the_wall_edge_the_slide_stops_with_the_disc_on_the_wall(closed_loop):
    # The leading radars (85 mm ahead of the centre) go dark 5 mm after the rim passes the
    # edge, are an edge after dark_samples x 10 ms (3 mm at 0.1 m/s), and the pull-back,
    # without its look ahead, would lag the plan's 0.1 m/s by 2 v / w = 2 v^2 / a_max =
    # 40 mm: the rim less than 48 mm past the edge, the disc never pivoting over it (tilt
    # within the project's 2 deg).
    run, metrics, row = closed_loop("wall_edge")
    s = run.scenario
    v, a = s.task.v_max, s.task.a_max
    dark = s.controller.edge_stop.dark_samples * s.sensors.radars.sample_period
    R, ahead = run.op.disc_radius, run.op.radar_yz[:, 0].max()
    overhang = run.logs["p_tcp"][:, 1] - s.wall.surface_point[1] + R - s.wall.feature_y
    assert overhang.max() <= (R - ahead) + dark * v + 2 * v**2 / a
    after = run.t >= row["t_fault_s"]
    assert np.degrees(contact_signal(run, "tilt")[after].max()) <= 2.0
    assert run.logs["p_tcp"][-1, 1] < s.wall.feature_y  # back on the wall at the end


@pytest.mark.xdist_group("wall_hole")
def test_the_hole_is_under_the_disc_from_the_first_contact(closed_loop):
    # The hole's square spans y 0.05-0.15 m, z -0.05-0.05 m: 0.05 m from the disc centre at
    # the start of the path, inside its 0.09 m radius.
    run, metrics, row = closed_loop("wall_hole")
    assert row["t_fault_s"] == pytest.approx(_t_contact(run))


@pytest.mark.xdist_group("ft_noise")
def test_a_run_too_short_does_not_show_the_recovery(closed_loop):
    run, metrics, row = closed_loop("ft_noise")
    n = np.searchsorted(run.t, 4.0)  # before the deadline, 3.5 + 1.0 s
    short = dc.replace(run, t=run.t[:n], logs={k: v[:n] for k, v in run.logs.items()})
    cut = evaluate(FAULTS_BY_NAME["ft_noise"], short, compute_metrics(short))
    assert cut["failed"] == ["force_recovery"] and not cut["meets_requirements"]


BLIND_APPROACHES = ["approach_radars_1_2_dead", "approach_radars_all_dead",
                    "tilted_approach_radars_2_3_dead", "curved_approach_radars_all_dead"]


@pytest.mark.parametrize("name", [on(name) for name in BLIND_APPROACHES])
def test_blind_approach_holds_then_makes_contact(closed_loop, name):
    run, metrics, row = closed_loop(name)
    f = run.scenario.faults
    t, paused = run.t, run.logs["pause"][:, 0] > 0.5
    # Paused from the first radar sample in the window (10 ms) to its end, and only then.
    assert np.all(paused[(t > f.start_s + MARGIN) & (t < f.start_s + f.duration_s - MARGIN)])
    assert not paused[(t < f.start_s) | (t > f.start_s + f.duration_s + MARGIN)].any()
    # While blind the tool never touches the wall, and stops within 1.5 mm of where the
    # pause found it (v / K_Dn = 0.7 mm from 0.1 m/s).
    assert np.max(_f_normal(run)[paused]) == 0.0
    p_tcp = run.logs["p_tcp"][paused]
    assert np.max(np.linalg.norm(p_tcp - p_tcp[0], axis=1)) < 1.5e-3
    # Then the plan resumes where it paused: contact after the window, as long after its end
    # as the fault-free contact is after its start (0.55 s on the flat wall and the column,
    # 0.74 s on the 10 deg wall, seed 0) plus 60 ms, ~8 of the 7 ms time constants in which
    # the tool takes up the plan's 0.1 m/s again; and the force ramps to F_final: within the
    # requirements' 5 N band (REQUIREMENTS["force_recovery"]) over the run's last 0.1 s,
    # which ends 0.7 s or more after the touch (2.46 s on the 10 deg wall), before the
    # paper's steady window (t_impact +
    # 1 s, where its 2 N applies).
    assert f.start_s + f.duration_s < metrics["t_contact_s"] < f.start_s + f.duration_s + 0.8
    late = t > t[-1] - 0.1
    assert np.all(run.logs["f_d"][late, 0] == run.scenario.task.force)
    np.testing.assert_allclose(_f_normal(run)[late], run.scenario.task.force, atol=5.0)


@pytest.mark.parametrize("name", [on("approach_radar_1_dead"), on("approach_radar_spikes"),
                                  on("approach_radar_noise")])
def test_three_returns_or_more_never_pause_the_approach(closed_loop, name):
    run, metrics, row = closed_loop(name)
    assert not (run.logs["pause"][:, 0] > 0.5).any()


@pytest.mark.parametrize("name, snapshot_deg", [
    # Regression snapshot (measured + 30 %; fault-free: 0.08 deg approaching, 0.03 deg
    # sliding on the column) beside the project's 2 deg bound on the tool's tilt
    # (tests/test_closed_loop.py).
    on("approach_radar_spikes", 0.30), on("approach_radar_noise", 0.62),
    on("curved_sliding_radar_spikes", 0.18), on("curved_sliding_radar_noise", 0.34)])
def test_spikes_and_noise_degrade_the_orientation_gracefully(closed_loop, name,
                                                             snapshot_deg):
    # A +50 mm spike on one radar tilts the fitted plane by atan(0.05 / 0.34) = 8.4 deg for
    # one 10 ms sample; the command's 0.2 rad/s limit lets it turn the axis 2 mrad.
    run, metrics, row = closed_loop(name)
    f = run.scenario.faults
    in_window = (run.t >= f.start_s) & (run.t < f.start_s + f.duration_s)
    tilt = np.degrees(np.max(run.logs["contact_truth"][in_window, SIGNALS.index("tilt")]))
    assert tilt < 2.0
    assert tilt < snapshot_deg


@pytest.mark.parametrize("name", [on("tilted_sliding_radars_all_dead"),
                                  on("curved_sliding_radars_all_dead")])
def test_blind_while_sliding_stays_on_the_wall_on_the_ft_alone(closed_loop, name):
    run, metrics, row = closed_loop(name)
    in_window = (run.t > 2.5 + MARGIN) & (run.t < 3.5 - MARGIN)
    assert np.all(np.isinf(run.logs["d_wall"][in_window]))
    assert np.all(run.logs["s_f"][in_window] == 1.0)
    assert not (run.logs["pause"][:, 0] > 0.5).any()  # in contact nothing pauses
    assert np.all(_f_normal(run)[in_window] > 80.0)


@pytest.mark.xdist_group("ft_dropout")
def test_ft_dropouts_never_reach_the_actuation(closed_loop):
    run, metrics, row = closed_loop("ft_dropout")
    in_window = (run.t >= 2.5) & (run.t < 3.5)
    dropped = np.isnan(run.logs["f_measured"][:, 0])
    assert dropped[in_window].mean() == pytest.approx(0.2, abs=0.06)  # 1000 draws, 5 sigma
    assert not dropped[~in_window].any()
    assert np.all(np.isfinite(run.logs["actuation"]))
    assert np.all(np.isfinite(run.logs["f_cmd"]))


# --- sustained faults: the safe state (SAFE_STOP_REQUIREMENTS), worked out from the logs
# and the scenario's numbers: control period h = 1 ms, F/T timeout 20 ms, frozen counts 40
# (F/T) and 10 (encoders), the radars 0.18 m / 0.1 m/s = 1.8 s dark in contact; release at
# 180 N/s; back-off 50 mm in max(1.875 d / v, sqrt(5.7735 d / a), (60 d / j)^(1/3)) =
# max(0.94, 0.76, 1.063) s; the ForceLimiter's highest command (1.5 - 0.1) x 90 = 126 N.

H = 1e-3
DETECTION_S = {"ft_nonfinite": 0.020, "ft_frozen": 0.040, "encoders_frozen": 0.010,
               "radars_dark": 1.8}
BACKOFF_M, BACKOFF_S, RATE = 0.05, (60 * 0.05 / 2.5) ** (1 / 3), 180.0
SUSTAINED = [fault.name for fault in FAULTS if fault.safe_stop]


def _t_trip(run):
    code, t = run.logs["safe_stop"][-1]
    return t if code else math.inf


def _held_window(run, fault):
    """From when the safe state holds (the back-off's end; encoders: 0.1 s after the trip,
    the drives' stop) to the end."""
    t, t_trip = run.t, _t_trip(run)
    if fault.safe_stop.startswith("encoders"):
        return t >= t_trip + 0.1
    s_f, s_v = run.logs["loop_command"][:, 10], run.logs["loop_command"][:, 11]
    back = (t >= t_trip) & (s_f == 0.0) & (s_v == 1.0)
    return t >= (t[np.argmax(back)] + BACKOFF_S if back.any() else math.inf)


def _true_tcp(run):
    model = make_arm_model()
    context, tcp = model.CreateDefaultContext(), model.GetFrameByName("tcp")
    p, v = [], []
    for x in run.logs["arm_state"]:
        model.SetPositionsAndVelocities(context, x)
        p.append(tcp.CalcPoseInWorld(context).translation())
        v.append(tcp.CalcSpatialVelocityInWorld(context).translational())
    return np.array(p), np.array(v)


def _backed_off(run, fault):
    held = _held_window(run, fault)
    if not held.any() or run.t[-1] < run.t[np.argmax(held)] + HOLD_S:
        return False
    p = _true_tcp(run)[0]
    if fault.safe_stop.startswith("encoders"):  # held where it stopped, within 1 mm
        p_trip = p[np.searchsorted(run.t, _t_trip(run))]
        return bool(np.all(np.linalg.norm(p[held] - p_trip, axis=1) <= 1e-3))
    gap = 1.5 - p[held, 0]  # the flat wall at x = 1.5 m, its normal +x
    return bool(np.all(np.abs(gap - BACKOFF_M) <= 1e-3))


def _held(run, fault):
    held = _held_window(run, fault)
    if not held.any() or run.t[-1] < run.t[np.argmax(held)] + HOLD_S:
        return False
    return bool(np.max(np.linalg.norm(_true_tcp(run)[1][held], axis=1)) < 1e-3)


SAFE_STATE_CHECKS = {
    "safe_stop": lambda run, fault: bool(
        run.logs["safe_stop"][-1, 0] != 0
        and CAUSES[int(run.logs["safe_stop"][-1, 0]) - 1] == fault.safe_stop
        and _t_trip(run) <= 2.5 + DETECTION_S[fault.safe_stop] + 2 * H + 1e-9),
    "force_released": lambda run, fault: bool(np.all(
        _f_normal(run)[run.t >= _t_trip(run) + 126.0 / RATE + 0.1] < 1.0)),
    "backed_off": _backed_off,
    "held": _held,
}


@pytest.mark.parametrize("name", [on(name) for name in SUSTAINED])
def test_sustained_fault_trips_after_its_detection_time(closed_loop, name):
    # The fault's first faulty sample reaches the supervisor one period after the onset
    # (it sees the step before); it trips at the sample that makes the spell longer than
    # the timeout (F/T NaN: the 21st) or completes the count (N repeats after the first
    # frozen sample: the (N + 1)-th). So exactly 2.5 s + detection + 1 ms.
    fault = FAULTS_BY_NAME[name]
    run, metrics, row = closed_loop(name)
    assert metrics["safe_stop"]["cause"] == fault.safe_stop
    assert _t_trip(run) == pytest.approx(2.5 + DETECTION_S[fault.safe_stop] + H, abs=1e-9)
    assert not metrics["completed"] and "safe stop" in metrics["failure"]
    assert run.failure is None and run.t[-1] == pytest.approx(fault.end_s)  # not a crash
    # Latched: the status never changes after the trip (logged from the next sample: a
    # logger publishes before the updates of its time).
    after = run.t > _t_trip(run)
    assert np.all(run.logs["safe_stop"][after] == run.logs["safe_stop"][-1])


@pytest.mark.parametrize("name", [on(name) for name in SUSTAINED if "encoders" not in name])
def test_safe_state_releases_the_force_then_backs_off_and_holds(closed_loop, name):
    run, metrics, row = closed_loop(name)
    t, t_trip = run.t, _t_trip(run)
    command = run.logs["loop_command"]  # as the law read it, logged one sample later
    k = np.searchsorted(t, t_trip)
    f_0 = command[k + 1, 9]
    T_ramp = f_0 / RATE
    # F_cmd ramps from its value at the trip to 0 at 180 N/s.
    ramp = (t > t_trip) & (t <= t_trip + H + T_ramp)
    np.testing.assert_allclose(command[ramp, 9], f_0 - RATE * (t[ramp] - H - t_trip),
                               atol=1e-6)
    assert f_0 > 80.0  # it was pressing when it tripped
    # The true force follows: the disc, pressed with k = 8e6 Pa/m x pi 0.09^2 = 2.0e5 N/m,
    # relaxes against the normal damping Lambda K_Dn (26 kg x 150 1/s) with tau = 20 ms;
    # with the ramp's lag, rate x tau = 3.6 N, it is below 1 N after tau ln 3.6 = 26 ms and
    # (Hunt-Crossley's damping slows it) surely within 5 tau = 0.1 s; then the back-off
    # lifts the disc off: no contact from the back-off's end on.
    assert np.all(_f_normal(run)[t >= t_trip + T_ramp + 0.1] < 1.0)
    held = _held_window(run, FAULTS_BY_NAME[name])
    in_contact = run.logs["contact_truth"][:, SIGNALS.index("in_contact")]
    assert not np.any(in_contact[held])
    # Backed off along the disc axis at the trip (the estimated normal): the true tcp
    # moves 50 mm along it from where the back-off started, and not sideways. The axis is
    # within the project's 2 deg of the wall normal (d (1 - cos 2 deg) = 0.03 mm) and the
    # hold's PD on the exact model has no steady error: 0.1 mm.
    p, v = _true_tcp(run)
    n = run.logs["x_tool"][k]
    start = np.argmax((t >= t_trip) & (command[:, 10] == 0.0))
    moved = p[held] - p[start]
    np.testing.assert_allclose(moved @ n, -BACKOFF_M, atol=1e-4)
    assert np.max(np.linalg.norm(moved - np.outer(moved @ n, n), axis=1)) < 1e-4
    gap = 1.5 - p[held, 0]
    np.testing.assert_allclose(gap, 1.5 - p[start, 0] + BACKOFF_M, atol=1e-4)
    # The back-off is smooth: the reference's speed and acceleration within the task's
    # 0.1 m/s and 0.5 m/s^2, no jump between samples beyond a_max h.
    back = (t >= t[start]) & (t <= t[start] + BACKOFF_S)
    speed = np.linalg.norm(command[back, 3:6], axis=1)
    assert speed.max() <= 0.1 + 1e-9 and speed.max() > 0.05
    assert np.max(np.linalg.norm(command[back, 6:9], axis=1)) <= 0.5 + 1e-9
    assert np.max(np.abs(np.diff(speed))) <= 0.5 * H + 1e-9
    # Held and damped: at rest within 10 um/s over the last 0.2 s (the PD's 30 1/s decay).
    assert np.max(np.linalg.norm(v[t >= t[-1] - 0.2], axis=1)) < 1e-5


@pytest.mark.xdist_group("encoders_frozen_sustained")
def test_encoder_trip_hands_the_arm_to_the_drives_safe_stop(closed_loop):
    # Without encoders the controller cannot hold the arm: the drives take over with their
    # own encoders (the true state here): tau = g(q) - H(q) v / T, T = 10 ms, worked out
    # here from the model; the limp tool loses the push within 0.1 s and stays within 1 mm.
    run, metrics, row = closed_loop("encoders_frozen_sustained")
    t, t_trip = run.t, _t_trip(run)
    model = make_arm_model()
    context = model.CreateDefaultContext()
    for k in np.searchsorted(t, [t_trip + 0.01, t_trip + 0.5, t[-1] - 0.01]):
        x = run.logs["arm_state"][k]
        model.SetPositionsAndVelocities(context, x)
        tau = -model.CalcGravityGeneralizedForces(context) \
            - model.CalcMassMatrix(context) @ x[6:] / 0.01
        np.testing.assert_allclose(run.logs["actuation"][k], tau, atol=1e-9)
    assert np.all(_f_normal(run)[t >= t_trip + 0.1] < 1.0)
    p, v = _true_tcp(run)
    assert np.max(np.linalg.norm(p[t >= t_trip] - p[np.searchsorted(t, t_trip)], axis=1)) \
        < 1e-3
    assert np.max(np.linalg.norm(v[t >= t_trip + 0.1], axis=1)) < 1e-3


@pytest.mark.xdist_group("ft_bias_x_5N_from_start")
def test_a_bias_from_the_start_is_tared_away(closed_loop):
    # The 5 N bias along x_S is in the reading from t = 0; the tare averages 100 samples in
    # free space (the radars see the wall beyond 40 mm + the 50 mm set-back), less the
    # tool's weight from the model: the offset is the bias (the noiseless sensor's
    # inertial compensation leaves ~1e-4 N), and the force is held as without it.
    run, metrics, row = closed_loop("ft_bias_x_5N_from_start")
    tare = run.logs["ft_tare"][-1]
    np.testing.assert_allclose(tare[:6], [0, 0, 0, 5.0, 0, 0], atol=1e-3)
    assert tare[6:] == pytest.approx([100, 1, 0])  # 100 samples, done, not refused
    steady = run.t > metrics["t_impact_s"] + 1.0
    np.testing.assert_allclose(_f_normal(run)[steady], 90.0, atol=2.0)


def _row(**values):
    base = dict(fault="x", meets_requirements=True, failed=[],
                normal_force_max_after_impact_N=93.6, normal_force_limit_N=135.0,
                actuation_nonfinite_samples=0, t_fault_end_s=3.5, force_back_in_band_s=3.5,
                force_recovery_deadline_s=4.5, position_error_along_wall_max_mm=0.5,
                joint_limits_reached=[], within_snapshot=True, peak_normal_force_N=93.6,
                force_error_max_from_onset_N=0.6, snapshot_error_N=2.0,
                recovery_from_onset_s=0.0, snapshot_recovery_s=0.5, t_fault_s=2.5,
                description="d")
    return {**base, **values}


def test_write_matrix(tmp_path):
    rows = [_row(), _row(fault="y", meets_requirements=False, failed=["force_recovery"],
                         force_back_in_band_s=None,
                         t_fault_end_s=None, within_snapshot=False,
                         force_error_max_from_onset_N=float("nan"), recovery_from_onset_s=None)]
    write_matrix(rows, tmp_path)
    table = (tmp_path / "faults.md").read_text()
    assert "1 of 2 faults meet the requirements" in table
    assert "| x | yes | none | 93.6 | 135 | 0 | 3.50 | 3.50 | 4.50 | 0.5 | none | - |" in table
    assert "| y | **no** | force_recovery | 93.6 | 135 | 0 | - | - | 4.50 | 0.5 | none | - |" \
        in table
    assert "| y | **no** | 93.6 | - | 2.0 | - | 0.50 | 2.50 | d |" in table  # the snapshot
    assert "Sustained faults" not in table
    sustained = dict(
        fault="z", meets_requirements=True, failed=[], expected_cause="ft_frozen",
        safe_stop={"cause": "ft_frozen", "t_s": 2.541}, trip_deadline_s=2.542,
        force_below_threshold_from_s=3.1, force_release_deadline_s=3.341, held_from_s=4.5,
        held_target="50 mm from the wall", held_distance_min_mm=50.17,
        held_distance_max_mm=50.18, held_speed_max_mm_s=0.2,
        normal_force_max_after_impact_N=90.5, actuation_nonfinite_samples=0,
        joint_limits_reached=[])
    write_matrix(rows + [sustained], tmp_path)
    table = (tmp_path / "faults.md").read_text()
    assert "2 of 3 faults meet the requirements" in table and "## Sustained faults" in table
    assert ("| z | yes | none | ft_frozen at 2.541 s | 2.542 | 3.100 | 3.341 | 4.500 | 50 mm "
            "from the wall | 50.17 | 50.18 | 0.200 | 90.5 | 0 | none |") in table
    assert table.count("| z |") == 1  # no snapshot for a sustained fault
    data = json.loads((tmp_path / "faults.json").read_text())
    assert data[1]["force_error_max_from_onset_N"] is None and data[0]["meets_requirements"]


def test_the_matrix_on_a_pool_gives_the_rows_one_process_gives(tmp_path):
    # Two short runs: the pool's rows, in the order asked, are the serial ones, and each
    # worker writes its run's logs.
    names = ["approach_radar_1_dead", "none"]
    serial = run_matrix(Scenario(), names, end_time=0.1)
    pooled = run_matrix(Scenario(), names, end_time=0.1, logs_dir=tmp_path, workers=2)
    assert [row["fault"] for row in pooled] == names
    assert json.dumps(pooled) == json.dumps(serial)
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"{n}.npz" for n in sorted(names)]


def test_run_matrix_rejects_unknown_faults():
    with pytest.raises(ScenarioError, match="radar_9_dead"):
        run_matrix(Scenario(), names=["radar_9_dead"])


@pytest.mark.parametrize("name, code", [on("none", 0), on("wall_step_5mm", 1)])
def test_cli_faults_writes_the_table(closed_loop, tmp_path, capsys, monkeypatch, name, code):
    from grinding.cli import main

    # The module's run stands in for the simulation: the command's table, files and exit
    # (0 only when every fault run meets the requirements; for code 1 its row is told it
    # missed the force recovery, as a row that misses it is).
    def run_fault(base, fault, end_time=None, progress=None):
        run, metrics, row = closed_loop(fault.name)
        if code:
            row = {**row, "meets_requirements": False, "failed": ["force_recovery"]}
        return run, metrics, row
    monkeypatch.setattr(grinding.analysis.faults, "run_fault", run_fault)
    out = tmp_path / "faults"
    assert main(["faults", "--only", name, "--out", str(out)]) == code
    (row,) = json.loads((out / "faults.json").read_text())
    assert row["fault"] == name and row["meets_requirements"] == (code == 0)
    table = (out / "faults.md").read_text()
    if code == 0:
        assert row["failed"] == [] and f"| {name} | yes | none |" in table
    else:
        assert row["failed"] == ["force_recovery"]
        assert f"| {name} | **no** | force_recovery |" in table
    assert main(["faults", "--only", "nosuch", "--out", str(out)]) == 2
    assert "unknown" in capsys.readouterr().err
