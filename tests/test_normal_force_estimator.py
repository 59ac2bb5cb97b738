"""NormalForceEstimator: the normal contact force from the F/T reading and the tool's motion,
with the contact's stiffness estimated online."""

import math

import numpy as np
import pytest
from pydrake.common.value import AbstractValue

from grinding.model.arm_state import ArmState
from grinding.model.estimation import estimator_gain, force_loop_gain
from grinding.scenario import Controller
from grinding.systems.estimation.normal_force_estimator import NormalForceEstimator

H = 1e-3


def tool(v_n, x=0.0):
    """An ArmState of the tool axis x_W at x (m) moving into the wall (+x_W) at v_n (m/s)."""
    z6, z3 = np.zeros(6), np.zeros(3)
    return ArmState(z6, z6, H=np.eye(6), Cv=z6.copy(), tau_g=z6.copy(), R_WT=np.eye(3),
                    p_WT=np.array([x, 0.0, 0.0]), v_WT=np.array([v_n, 0.02, 0.0]),
                    J_WT=np.zeros((3, 6)),
                    Jdot_v_WT=z3.copy(), R_WS=np.eye(3), J_WS=np.zeros((6, 6)),
                    R_WP=np.eye(3))


class Rig:
    def __init__(self, **kwargs):
        self.block = NormalForceEstimator(control_period_s=H, **kwargs)
        self.context = self.block.CreateDefaultContext()

    def step(self, reading, v_n, normal=(1.0, 0.0, 0.0), x=0.0):
        """Feeds this period's reading (N, pushing on the wall), speed and position; returns
        the outputs at this period, then runs the update."""
        block, context = self.block, self.context
        block.GetInputPort("wrench").FixValue(context, np.array([0, 0, 0, -reading, 0, 0.0]))
        block.GetInputPort("normal").FixValue(context, np.asarray(normal, float))
        block.GetInputPort("arm_state").FixValue(context, AbstractValue.Make(tool(v_n, x)))
        out = (block.GetOutputPort("f_normal").Eval(context)[0],
               block.GetOutputPort("stiffness").Eval(context)[0])
        context.SetDiscreteState(block.EvalUniquePeriodicDiscreteUpdate(context))
        return out


def test_gain_solves_the_scalar_riccati_equation():
    r, sigma_v, k = 0.1, 6e-4, 2e5
    L = estimator_gain(r, sigma_v, k, H)
    q = (k * H * sigma_v)**2
    p = L * r * r / (1 - L)  # L = p / (p + r^2)
    assert p == pytest.approx(p * r * r / (p + r * r) + q, rel=1e-12)
    assert estimator_gain(0.0, sigma_v, k, H) == 1.0
    # With exact motion the only process noise is the model's: the gain is the floor, the
    # 50 Hz low-pass's step 1 - exp(-2 pi 50 h) = 0.2696.
    a = 1 - math.exp(-2 * math.pi * 50 * H)
    assert estimator_gain(r, 0.0, k, H, min_gain=a) == pytest.approx(a, rel=1e-12)
    assert estimator_gain(r, sigma_v, k, H, min_gain=a) > L


def test_loop_gain_by_hand_and_against_the_frequency_response():
    # rho <= 1: |G| <= 1 everywhere, the loop gain is K_PF; rho = 1.5, L = 0.2: the peak at
    # the Nyquist rate (0.2 + 2 0.8 1.5) / 1.8 = 1.4444, times 0.8 = 1.1556.
    assert force_loop_gain(0.8, 0.2, 1.0) == pytest.approx(0.8)
    assert force_loop_gain(0.8, 0.2, 1.5) == pytest.approx(0.8 * 2.6 / 1.8)
    w = np.linspace(0.0, math.pi, 2001)
    for L, rho in [(0.2, 0.5), (0.2, 1.0), (0.7, 1.3), (0.05, 2.0)]:
        z1 = np.exp(-1j * w)
        G = (L + (1 - L) * rho * (1 - z1)) / (1 - (1 - L) * z1)
        assert force_loop_gain(1.0, L, rho) == pytest.approx(max(1.0, np.abs(G).max()),
                                                             rel=1e-6)


def test_an_ideal_sensor_passes_through_and_a_drop_holds():
    rig = Rig()
    assert rig.step(12.5, 0.0)[0] == 12.5
    assert rig.step(math.nan, 0.0)[0] == 12.5  # a dropped sample: the last estimate


def test_out_of_contact_the_estimate_follows_the_sensor_at_once():
    rig = Rig(force_std=0.1, speed_std=6e-4)
    for _ in range(5):
        rig.step(0.0, 0.0)
    f, _ = rig.step(0.8, 0.0)  # touching: 0.8 N below the 1 N contact force
    assert f == pytest.approx(0.8, abs=0.01)


def press(k, seed=11, sigma=0.1, sigma_v=6e-4, sigma_x=2e-6):
    """A wall of stiffness k (N/m): the tool presses in at a 180 N/s ramp (eq. 14's) for
    0.5 s, then holds 1 s. The F/T reads with sigma (N), the speed with sigma_v (m/s), the
    position with sigma_x (m: a 20-bit count at ~1.3 m). Returns the last stiffness
    estimate and, holding, the estimate's and the reading's errors (N)."""
    rng = np.random.default_rng(seed)
    rig = Rig(force_std=sigma, speed_std=sigma_v)
    x, errors, raw, v = 0.0, [], [], 180.0 / k
    for step in range(1500):
        speed = v if step < 500 else 0.0
        x += speed * H
        f_true = 2.0 + k * x
        reading = f_true + sigma * rng.standard_normal()
        f, k_hat = rig.step(reading, speed + sigma_v * rng.standard_normal(),
                            x=x + sigma_x * rng.standard_normal())
        if step > 700:
            errors.append(f - f_true)
            raw.append(reading - f_true)
    return k_hat, np.array(errors), np.array(raw)


def test_the_secants_find_the_stiffness():
    # Four 20 N secants: on the nominal wall 100 um each (2.8 um of error), on a 5 x wall
    # 20 um (14 %): within 3 % and 10 %.
    assert press(2e5)[0] == pytest.approx(2e5, rel=0.03)
    assert press(1e6)[0] == pytest.approx(1e6, rel=0.1)


def test_pressed_on_the_wall_the_estimate_has_the_kalman_error():
    # Holding on the nominal wall the estimate's error variance is L R (the scalar filter's
    # posterior), L = estimator_gain(0.1, 6e-4, 2e5, h) = 0.70: 0.084 N against the
    # sensor's 0.1 N; on a 5 x wall the motion predicts 5 x worse, L ~ 0.97: the reading.
    k_hat, errors, raw = press(2e5)
    L = estimator_gain(0.1, 6e-4, k_hat, H)
    assert np.std(errors) == pytest.approx(math.sqrt(L) * 0.1, rel=0.15)
    assert np.std(errors) < 0.9 * np.std(raw) and abs(np.mean(errors)) < 0.02
    assert estimator_gain(0.1, 6e-4, 1e6, H) > 0.95


def test_a_hole_under_the_disc_restarts_at_the_reading():
    rig = Rig(force_std=0.1, speed_std=6e-4)
    for _ in range(200):
        rig.step(90.0, 0.0)
    f, _ = rig.step(0.0, 0.0)  # the wall is gone: 900 sigma
    assert f == pytest.approx(0.0, abs=1e-9)


def test_never_nan_on_dropped_samples():
    rig = Rig(force_std=0.1, speed_std=6e-4)
    for k in range(100):
        f, k_hat = rig.step(math.nan if k % 3 else 50.0, 1e-4)
        assert math.isfinite(f) and math.isfinite(k_hat)
    assert k_hat == Controller.design_contact_stiffness or math.isfinite(k_hat)


def test_bad_arguments_name_themselves():
    with pytest.raises(ValueError, match="force_std"):
        NormalForceEstimator(force_std=-1.0)
    with pytest.raises(ValueError, match="secant_force"):
        NormalForceEstimator(secant_force=0.0)


def test_the_scenario_refuses_a_force_gain_the_estimator_would_destabilize():
    # With the realistic sensors' encoders, a secant's three-sigma overestimate on a ~6e5 N/m
    # wall lifts the loop gain 2 % above K_PF: 0.8 passes (0.82), 0.99 does not (1.02).
    from pathlib import Path

    from grinding.model.operating_point import checked
    from grinding.scenario import ScenarioError, load_scenario

    text = (Path(__file__).parents[1] / "grinding" / "scenarios"
            / "realistic_sensors.yaml").read_text()
    checked(load_scenario(text=text))
    with pytest.raises(ScenarioError, match="controller.K_PF = 0.99.*force estimator"):
        checked(load_scenario(text=text + "\ncontroller: {K_PF: 0.99}\n"))
