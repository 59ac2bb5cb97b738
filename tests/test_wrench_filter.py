"""WrenchFilter: a first-order low-pass on the F/T wrench, by hand."""

import math

import numpy as np
import pytest

from grinding.systems.estimation.wrench_filter import WrenchFilter


def _step(system, context, wrench):
    system.GetInputPort("wrench").FixValue(context, np.asarray(wrench, float))
    y = system.GetOutputPort("wrench_filtered").Eval(context).copy()
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    return y


def test_step_response_is_the_exact_first_order_lag():
    # 50 Hz at 1 kHz: a = 1 - exp(-0.1 pi) = 0.26960; after k samples of a 90 N step the
    # output is 90 (1 - (1 - a)^k), the continuous lag 90 (1 - exp(-2 pi 50 t)) at t = k h.
    system = WrenchFilter(50.0, 1e-3)
    assert system.smoothing == pytest.approx(0.26960, abs=1e-5)
    context = system.CreateDefaultContext()
    step = [0, 0, 0, -90.0, 0, 0]
    outputs = [_step(system, context, step)[3] for _ in range(10)]
    for k, y in enumerate(outputs, start=1):
        assert y == pytest.approx(-90.0 * (1 - math.exp(-2 * math.pi * 50 * k * 1e-3)),
                                  rel=1e-12)


def test_white_noise_keeps_the_predicted_fraction():
    # Var(y) / Var(u) = a / (2 - a) = 0.1558 for a white input: std 5 N -> 1.97 N.
    system = WrenchFilter(50.0, 1e-3)
    context = system.CreateDefaultContext()
    rng = np.random.default_rng(0)
    y = np.array([_step(system, context, 5.0 * rng.standard_normal(6)) for _ in range(20000)])
    assert np.std(y[100:]) == pytest.approx(5.0 * math.sqrt(0.26960 / (2 - 0.26960)), rel=0.03)


def test_a_dropped_sample_passes_as_nan_and_the_state_holds():
    system = WrenchFilter(50.0, 1e-3)
    context = system.CreateDefaultContext()
    first = _step(system, context, np.full(6, 10.0))
    assert np.all(np.isnan(_step(system, context, [np.nan, 0, 0, 0, 0, 0])))
    # Resumes from the value before the gap: y = x + a (10 - x) with x = 10 a.
    a = system.smoothing
    np.testing.assert_allclose(first, 10.0 * a)
    np.testing.assert_allclose(_step(system, context, np.full(6, 10.0)), 10 * a + a * (10 - 10 * a))


@pytest.mark.parametrize("cutoff, period", [(0.0, 1e-3), (500.0, 1e-3), (math.nan, 1e-3),
                                            (50.0, 0.0)])
def test_bad_arguments_are_named(cutoff, period):
    with pytest.raises(ValueError, match="cutoff_hz|control_period_s"):
        WrenchFilter(cutoff, period)
