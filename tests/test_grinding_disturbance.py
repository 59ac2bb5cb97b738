"""Tests for GrindingDisturbance (eqs. 22-24, corrected)."""

import numpy as np
import pytest

from pydrake.systems.analysis import Simulator

from grinding.systems.paper.grinding_disturbance import GrindingDisturbance

# Hand-worked inputs: v = (0.0002, 0.03, -0.04) m/s -> v_norm = 0.0002, v_tan = 0.05 m/s;
# a = (5, 0.6, 0.8) m/s^2 -> a_tan = 1.0 m/s^2.
V = [0.0002, 0.03, -0.04]
A = [5.0, 0.6, 0.8]
QUIET = dict(n=0.0, delta=0.0, max_torque=1e9)  # noise, impacts and the stall cap off
AREA = 0.02  # m^2, contact area input


def _fix(system, context, v, a, f, area=AREA):
    system.GetInputPort("v_tool").FixValue(context, np.asarray(v, dtype=float))
    system.GetInputPort("a_tool").FixValue(context, np.asarray(a, dtype=float))
    system.GetInputPort("f_norm").FixValue(context, [float(f)])
    system.GetInputPort("contact_area").FixValue(context, [float(area)])


def _torque(system, v, a, f, area=AREA):
    context = system.CreateDefaultContext()
    _fix(system, context, v, a, f, area)
    return system.GetOutputPort("torque").Eval(context)[0]


def _simulate(system, v, a, f, t_end=1.0, dt=2.5e-4):
    """Simulator on the system alone with fixed inputs; torque sampled every dt."""
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    _fix(system, context, v, a, f)
    times = np.arange(0.0, t_end + 0.5 * dt, dt)
    torques = []
    for t in times:
        simulator.AdvanceTo(t)
        torques.append(system.GetOutputPort("torque").Eval(context)[0])
    return times, np.array(torques), simulator


def test_ports():
    system = GrindingDisturbance()
    assert [system.get_input_port(i).get_name() for i in range(4)] == [
        "v_tool",
        "a_tool",
        "f_norm",
        "contact_area",
    ]
    assert system.GetInputPort("v_tool").size() == 3
    assert system.GetInputPort("a_tool").size() == 3
    assert system.GetInputPort("f_norm").size() == 1
    assert system.GetOutputPort("torque").size() == 1
    for i in range(4):
        assert system.HasDirectFeedthrough(i, 0)


def test_deterministic_torque_by_hand():
    system = GrindingDisturbance(**QUIET)  # defaults below written out
    # MRR_tan = v_tan d b = 0.05 * 1e-3 * 0.18 = 9e-6 m^3/s
    # MRR_norm = v_norm A_contact = 0.0002 * 0.02 (input) = 4e-6 m^3/s
    # omega_overload = beta mu (R1 F/2 + R2 F/2 + R3 m a_tan)
    #                = 40 * 0.5 * (0.04 * 45 + 0.09 * 45 + 0.065 * 4 * 1) = 20 * 6.11 = 122.2 rad/s
    # tau = U (MRR_tan + MRR_norm) / (omega_0 - omega_overload) = 1e8 * 1.3e-5 / 537.8
    # = 2.417 N m, within the grip mu (R1 F/2 + R2 F/2) = 0.5 * 5.85 = 2.925 N m.
    np.testing.assert_allclose(_torque(system, V, A, 90.0), 1300.0 / 537.8, rtol=1e-12)
    np.testing.assert_allclose(system.process_torque(V, A, 90.0, AREA), 1300.0 / 537.8,
                               rtol=1e-12)


def test_only_plunging_grinds_and_area_scales_it():
    system = GrindingDisturbance(**QUIET)
    # Moving away from the wall (v_x = -0.0002): MRR_norm = 0, only MRR_tan = 9e-6 m^3/s:
    # tau = 1e8 * 9e-6 / 537.8 = 900 / 537.8.
    np.testing.assert_allclose(_torque(system, [-0.0002, 0.03, -0.04], A, 90.0),
                               900.0 / 537.8, rtol=1e-12)
    # A grazing touch, 1 cm^2 of contact: MRR_norm = 0.0002 * 1e-4 = 2e-8 m^3/s:
    # tau = 1e8 * (9e-6 + 2e-8) / 537.8 = 902 / 537.8.
    np.testing.assert_allclose(_torque(system, V, A, 90.0, area=1e-4), 902.0 / 537.8,
                               rtol=1e-12)


def test_torque_at_most_the_contacts_grip():
    system = GrindingDisturbance(**QUIET)
    # The touch: 1.3 N, closing at 0.8 mm/s over the whole 180 mm disc (0.0254 m^2), no
    # sliding: U v_norm A / omega = 1e8 * 0.0008 * 0.0254 / (660 - 20 * 0.065 * 1.3)
    # = 2032 / 658.31 = 3.09 N m, but the contact grips with at most
    # mu (R1 F/2 + R2 F/2) = 0.5 * 0.065 * 1.3 = 0.04225 N m.
    assert _torque(system, [0.0008, 0.0, 0.0], [0.0] * 3, 1.3, area=0.0254) == \
        pytest.approx(0.04225, rel=1e-12)
    # Plunging ten times faster at 90 N: 1e8 * (9e-6 + 4e-5) / 537.8 = 9.11 N m, held to
    # the grip 0.5 * 5.85 = 2.925 N m.
    assert _torque(system, [0.002, 0.03, -0.04], A, 90.0) == pytest.approx(2.925, rel=1e-12)


def test_torque_capped_at_stall_torque():
    system = GrindingDisturbance(n=0.0, delta=0.0, max_torque=8.0)
    # 400 N: omega = 660 - 20 * (0.065 * 400 + 0.26) = 134.8 rad/s, tau = 1300 / 134.8 =
    # 9.64 N m, within the grip (0.5 * 0.065 * 400 = 13 N m) but above the 8 N m stall.
    assert _torque(system, V, A, 400.0) == pytest.approx(8.0)


def test_deterministic_torque_custom_parameters():
    system = GrindingDisturbance(
        U=2e7, omega_0=800.0, beta=10.0, mu=0.4, R1=0.02, R2=0.1, R3=0.05, m=2.0,
        d=5e-4, b=0.1, **QUIET,
    )
    # Tangential sliding only, 20 N: MRR_tan = 0.05 * 5e-4 * 0.1 = 2.5e-6, MRR_norm = 0;
    # omega_overload = 10 * 0.4 * (0.02 * 10 + 0.1 * 10 + 0.05 * 2 * 1.0) = 4 * 1.3 = 5.2;
    # tau = 2e7 * 2.5e-6 / 794.8 = 50 / 794.8.
    np.testing.assert_allclose(
        _torque(system, [0.0, 0.05, 0.0], [0.0, 0.0, 1.0], 20.0, area=0.01), 50.0 / 794.8,
        rtol=1e-12
    )


def test_stall_clamp():
    system = GrindingDisturbance(**QUIET)
    # F = 1000 N: omega_overload = 20 * (0.13 * 500 + 0.26) = 1305.2 > omega_0 = 660, so the
    # speed is clamped to 0.05 * 660 = 33 rad/s; sliding only: tau = 900 / 33 (the grip:
    # 32.5 N m).
    np.testing.assert_allclose(_torque(system, [-0.0002, 0.03, -0.04], A, 1000.0),
                               900.0 / 33.0, rtol=1e-12)


def test_from_cut_thickness():
    # K1 = 1e5 J/m^2, t = 1 mm -> U = 1e8 J/m^3, the default.
    a = GrindingDisturbance.from_cut_thickness(1e5, 1e-3, **QUIET)
    np.testing.assert_allclose(_torque(a, V, A, 90.0), 1300.0 / 537.8, rtol=1e-12)
    with pytest.raises(ValueError, match="t must"):
        GrindingDisturbance.from_cut_thickness(1e5, 0.0)


@pytest.mark.parametrize("force", [0.0, -15.0])
def test_zero_without_contact(force):
    # Even with loud noise and frequent impacts nothing is ground, so the torque is 0.
    system = GrindingDisturbance(n=1.0, delta=5.0, impact_rate=50.0)
    assert _torque(system, V, A, force) == 0.0
    _, torques, simulator = _simulate(system, V, A, force, t_end=0.3)
    np.testing.assert_array_equal(torques, 0.0)
    assert system.impact_count(simulator.get_context()) > 0  # the impacts did arrive


def test_noise_bounded_and_held():
    n, h = 0.3, 1e-3
    system = GrindingDisturbance(n=n, delta=0.0, sample_period_s=h, seed=3)
    base = system.process_torque(V, A, 90.0, AREA)
    times, torques, _ = _simulate(system, V, A, 90.0, t_end=1.0, dt=h / 4)
    noise = torques - base
    assert np.max(np.abs(noise)) <= n
    # Uniform on [-n, n]: standard deviation n / sqrt(3) ~ 0.577 n; over ~1000 draws the
    # sample value lies within a few percent of that, 0.5 n and 0.65 n are loose bounds.
    assert 0.5 * n < np.std(noise) < 0.65 * n
    # Held over each sample period: the four samples at t_k + h/4, ..., t_k + h (the update at
    # t_k + h is handled at the start of the next step) are equal.
    inside = noise[1:].reshape(-1, 4)
    np.testing.assert_array_equal(inside, inside[:, :1].repeat(4, axis=1))


def test_repeatable_with_seed():
    kwargs = dict(n=0.2, delta=3.0, impact_rate=10.0, impact_duration=0.02)
    _, first, _ = _simulate(GrindingDisturbance(seed=42, **kwargs), V, A, 90.0)
    _, second, _ = _simulate(GrindingDisturbance(seed=42, **kwargs), V, A, 90.0)
    _, other, _ = _simulate(GrindingDisturbance(seed=43, **kwargs), V, A, 90.0)
    np.testing.assert_array_equal(first, second)
    assert not np.array_equal(first, other)
    assert np.max(np.abs(first - other)) > 0.1


def test_impact_count_matches_rate():
    # Long run: rate 50/s for 20 s (coarse 10 ms sampling to keep it fast). The count is
    # Poisson with mean and variance rate * T = 1000 (sum of independent per-period Poisson
    # draws), so +-5 sigma = +-158 fails for fewer than 1 seed in a million.
    rate, t_end = 50.0, 20.0
    system = GrindingDisturbance(impact_rate=rate, sample_period_s=0.01, seed=11)
    simulator = Simulator(system)
    _fix(system, simulator.get_mutable_context(), V, A, 90.0)
    simulator.AdvanceTo(t_end - 1e-9)  # updates at 0, 0.01, ..., 19.99 cover [0, 20)
    expected = rate * t_end
    assert abs(system.impact_count(simulator.get_context()) - expected) < 5 * np.sqrt(expected)


def test_impact_is_half_sine():
    """The torque at each sample time inside a pulse is delta sin(pi (t - t_i) / T_i):
    the plant reads the torque at its steps, the control period's sample times."""
    delta, duration, h = 2.5, 0.01, 1e-3
    system = GrindingDisturbance(U=0.0, n=0.0, delta=delta, impact_rate=5.0,
                                 impact_duration=duration, seed=5, sample_period_s=h)
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    _fix(system, context, V, A, 90.0)
    torque, pulses = {}, {}
    for k in range(1, 2001):
        simulator.AdvanceTo(k * h)
        torque[k] = system.GetOutputPort("torque").Eval(context)[0]
        for start, amplitude in zip(*system.impact_pulses(context)):
            if np.isfinite(start):
                pulses[start] = amplitude
    assert pulses, "seed 5 gives impacts within 2 s"
    # A pulse alone (no other within one duration of it): the samples it covers.
    starts = sorted(pulses)
    alone = [t for i, t in enumerate(starts)
             if all(abs(t - other) > duration for other in starts[:i] + starts[i + 1:])]
    t_i = alone[0]
    inside = [k for k in torque if 0.0 <= k * h - t_i <= duration]
    assert len(inside) == 10 and abs(pulses[t_i]) == delta
    for k in inside:
        np.testing.assert_allclose(
            torque[k], pulses[t_i] * np.sin(np.pi * (k * h - t_i) / duration), atol=1e-12)
    assert torque[inside[0] - 1] == 0.0 and torque[inside[-1] + 1] == 0.0


@pytest.mark.parametrize(
    "name, value",
    [
        ("U", -1.0),
        ("omega_0", 0.0),
        ("beta", np.nan),
        ("mu", -0.1),
        ("R1", -0.01),
        ("R3", np.inf),
        ("m", "heavy"),
        ("max_torque", 0.0),
        ("n", -0.1),
        ("delta", -1.0),
        ("impact_rate", -2.0),
        ("impact_duration", 0.0),
        ("seed", -1),
        ("seed", 1.5),
        ("sample_period_s", 0.0),
        ("min_speed_fraction", 0.0),
        ("min_speed_fraction", 1.5),
    ],
)
def test_bad_arguments(name, value):
    with pytest.raises(ValueError, match=rf"^{name} must .*{value!r}"):
        GrindingDisturbance(**{name: value})
