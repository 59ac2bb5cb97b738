"""ForceLimiter: the ceiling, the reflex and its recovery against hand numbers.

f_limit = 135 N, margin = 10 N: f_trip = 125 N; K_r = 0.5, K_ri = 50 1/s, h = 1 ms,
recovery 180 N/s, max_pull 90 N.
"""

import math

import numpy as np
import pytest

from grinding.systems.safety.force_limiter import ForceLimiter

H = 1e-3


@pytest.fixture
def limiter():
    system = ForceLimiter(f_limit=135.0, margin=10.0, K_r=0.5, K_ri=50.0, recovery_rate=180.0,
                          max_pull=90.0, control_period_s=H)
    return system, system.CreateDefaultContext()


def _out(system, context, f_cmd, force):
    system.GetInputPort("f_cmd").FixValue(context, [f_cmd])
    system.GetInputPort("normal_force_measured").FixValue(context, [force])
    return (system.GetOutputPort("f_cmd").Eval(context)[0],
            system.GetOutputPort("active").Eval(context).tolist())


def _z(context):
    """N: the reflex's integral z, the block's one discrete state."""
    return context.get_discrete_state(0).GetAtIndex(0)


def _update(system, context, f_cmd, force):
    _out(system, context, f_cmd, force)
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    return _z(context)


def test_below_the_trip_level_only_the_ceiling_acts(limiter):
    system, context = limiter
    assert system.f_trip == 125.0
    assert _out(system, context, 100.0, 90.0) == (100.0, [0.0, 0.0])
    assert _out(system, context, 130.0, 90.0) == (125.0, [1.0, 0.0])  # the ceiling
    assert _update(system, context, 130.0, 90.0) == 0.0  # z stays at 0


def test_reflex_lowers_the_command_and_integrates(limiter):
    system, context = limiter
    # e = 145 - 125 = 20 N: ceiling = 125 - 0.5 * 20 - 0 = 115 N
    assert _out(system, context, 100.0, 145.0) == (100.0, [0.0, 1.0])
    assert _out(system, context, 120.0, 145.0) == (115.0, [1.0, 1.0])
    for k in range(1, 11):  # z grows by h K_ri e = 1 N per period
        assert _update(system, context, 120.0, 145.0) == pytest.approx(k)
    assert _out(system, context, 120.0, 145.0)[0] == pytest.approx(105.0)


def test_reflex_reverses_at_most_max_pull(limiter):
    system, context = limiter
    # e = 275 N: 125 - 137.5 = -12.5 N, the tool pulls away from the wall
    assert _out(system, context, 90.0, 400.0)[0] == pytest.approx(-12.5)
    for _ in range(200):
        _update(system, context, 90.0, 400.0)
    # z is clamped at f_trip + max_pull = 215 N, the output at -max_pull
    assert _z(context) == pytest.approx(215.0)
    assert _out(system, context, 90.0, 400.0)[0] == -90.0
    # it never raises a command: the force loop's own retreat at an impact passes
    assert _out(system, context, -964.0, 637.0) == (-964.0, [0.0, 1.0])


def test_recovery_is_a_ramp_at_the_recovery_rate(limiter):
    system, context = limiter
    for _ in range(10):
        _update(system, context, 120.0, 145.0)  # z = 10 N
    # Back below: e = 90 - 125 = -35 N would drop z by 1.75 N per period; the rate
    # limit allows 180 N/s * 1 ms = 0.18 N.
    z = [_update(system, context, 120.0, 90.0) for _ in range(3)]
    np.testing.assert_allclose(z, [9.82, 9.64, 9.46])
    f, active = _out(system, context, 120.0, 90.0)
    assert f == pytest.approx(125.0 - 9.46) and active == [1.0, 1.0]
    # 9.46 / 0.18 = 52.6 periods later z is 0 and the limiter is idle again
    for _ in range(53):
        _update(system, context, 120.0, 90.0)
    assert _out(system, context, 120.0, 90.0) == (120.0, [0.0, 0.0])


def test_missing_sample_holds_the_backoff(limiter):
    system, context = limiter
    for _ in range(5):
        _update(system, context, 120.0, 145.0)  # z = 5 N
    assert _update(system, context, 120.0, math.nan) == pytest.approx(5.0)
    assert _out(system, context, 130.0, math.nan) == (pytest.approx(120.0), [1.0, 1.0])


def test_settles_on_a_stiff_wall_after_a_spike(limiter):
    """A wall that returns the command within a sample, F[k+1] = F_cmd[k]: the reflex
    loop has gain K_r + K_ri h / 2 = 0.525 < 1; it backs off in one period, then the force
    ramps back at the recovery rate and settles at f_trip, never above it."""
    system, context = limiter
    force, history = 300.0, []
    for _ in range(150):
        f_cmd, _ = _out(system, context, 200.0, force)  # the force loop asks for 200 N
        _update(system, context, 200.0, force)
        force = f_cmd
        history.append(force)
    # first period by hand: 125 - 0.5 (300 - 125) - 0 = 37.5 N
    assert history[0] == pytest.approx(37.5)
    # then 125 - z with z = h K_ri 175 = 8.75 N, falling by 0.18 N per period
    np.testing.assert_allclose(history[1:4], [116.25, 116.43, 116.61])
    assert max(history) <= 125.0
    assert history[-1] == pytest.approx(125.0, abs=0.1)


@pytest.mark.parametrize("kwargs, name", [
    (dict(f_limit=0.0, margin=0.0), "f_limit"),
    (dict(f_limit=100.0, margin=100.0), "margin"),
    (dict(f_limit=100.0, margin=5.0, K_r=0.99), r"K_r \+ K_ri"),
    (dict(f_limit=100.0, margin=5.0, recovery_rate=0.0), "recovery_rate"),
    (dict(f_limit=100.0, margin=5.0, max_pull=-1.0), "max_pull"),
])
def test_bad_arguments_name_the_argument(kwargs, name):
    with pytest.raises(ValueError, match=name):
        ForceLimiter(**kwargs)
