"""The paper's path with the sensors of real parts (grinding/scenarios/realistic_sensors.yaml):
the estimators hold the noiseless results' bounds.

One run to 3.5 s (the approach, the touch at ~1.23 s, the force ramp, 1.3 s of the steady
window from t_impact + 1 s, the first 0.13 m of sliding), shared by the tests. Bounds are
the project's realistic-sensor targets: force error max <= 1.0 N, RMS <= 0.3 N, centre of
pressure <= 5 mm, impact overshoot <= 1 N, tool tilt <= 0.5 deg.
"""

from pathlib import Path

import numpy as np
import pytest

from grinding.analysis.metrics import compute_metrics, windows
from grinding.plant.contact_monitor import SIGNALS
from grinding.model.robot import disc_radius
from grinding.scenario import load_scenario
from grinding.simulate import simulate

SCENARIO = Path(__file__).resolve().parents[1] / "grinding" / "scenarios" / "realistic_sensors.yaml"


@pytest.fixture(scope="module")
def run():
    run = simulate(load_scenario(SCENARIO), end_time=3.5)
    assert run.failure is None, run.failure
    return run


@pytest.fixture(scope="module")
def metrics(run):
    return compute_metrics(run)


def test_the_issues_bounds_hold(metrics):
    assert metrics["steady_window_s"] >= 1.0
    assert metrics["force_error_max_N"] <= 1.0
    assert metrics["force_error_rms_N"] <= 0.3
    assert metrics["cop_offset_max_mm"] <= 5.0
    assert metrics["impact_force_overshoot_N"] <= 1.0
    assert metrics["tool_tilt_error_max_deg"] <= 0.5


def test_the_force_estimate_is_nearer_the_truth_than_the_reading(run):
    # In contact the estimate fuses the reading with the motion into the wall: its error
    # from the true normal force is below the F/T's own (0.0625 N noise, 0.25 N rounding).
    steady = windows(run)["steady"]
    truth = run.logs["contact_truth"][steady, SIGNALS.index("f_normal")]
    estimate = run.logs["f_estimate"][steady, 0]
    reading = run.logs["f_measured"][steady, 0]
    assert np.std(estimate - truth) < 0.9 * np.std(reading - truth)
    assert np.all(np.isfinite(estimate))
    # The stiffness estimate found the wall: the scenario's pressure stiffness over the
    # disc's face (8e6 Pa/m over the 180 mm disc: 2.0e5 N/m).
    k = run.logs["contact_stiffness"][steady, 0]
    face = np.pi * disc_radius()**2
    np.testing.assert_allclose(k, run.scenario.contact.pressure_stiffness * face, rtol=0.15)


def test_the_wall_estimate_is_steady(run):
    # Sliding on the flat wall the radars read with 1 mm of noise each 10 ms; eq. (9)'s
    # D_wall from the estimate moves by less than a fifth of that from one period to the next
    # (the raw smallest of four ranges jumps by ~1 mm every sample).
    steady = windows(run)["steady"]
    d_wall = run.logs["d_wall"][steady, 0]
    assert np.max(np.abs(np.diff(d_wall))) < 0.2e-3
