"""The paper's scenario in closed loop, shortened: the bounds of the paper's Section III.

Smooth transition to 4.5 s: the approach, first contact (~1.4 s), the force ramp of
eq. (14) and the start of sliding along the wall with the grinding disturbance on.
Direct switching to 2.0 s: the impact. The tilted (10 degrees) and curved (1 m column)
walls to 5.5 s, where the radars and the wrist must turn the tool to the wall. Bounds
from the paper (Figs. 8, 11, 12, 15) and the project's targets.
"""

import dataclasses as dc
import sys
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from grinding.diagram import build_diagram, read_log
from grinding.analysis.metrics import compute_metrics
from grinding.plant.contact_monitor import SIGNALS
from grinding.plant.world import world_plant
from grinding.scenario import Scenario, load_scenario
from grinding.simulate import simulate
from rigs import assert_papers_bounds

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "grinding" / "scenarios"


@pytest.fixture(scope="module")
def smooth():
    run = simulate(Scenario(), end_time=4.5)
    assert run.failure is None
    return compute_metrics(run)


def test_smooth_transition_touches_at_about_1_4_s(smooth):
    assert 1.2 <= smooth["t_contact_s"] <= 1.7


def test_smooth_transition_has_negligible_impact(smooth):
    assert smooth["impact_force_overshoot_N"] <= 5.0


def test_force_held_within_2_N_while_grinding(smooth):
    assert smooth["steady_window_s"] >= 1.0
    assert smooth["force_error_max_N"] <= 2.0


def test_position_errors(smooth):
    assert smooth["position_error_free_max_mm"] <= 1.0
    assert smooth["position_error_contact_max_mm"] <= 5.0


def test_force_centred_on_the_disc(smooth):
    assert smooth["cop_offset_max_mm"] <= 10.0
    assert smooth["tool_tilt_error_max_deg"] <= 2.0


@pytest.fixture(scope="module")
def shortened():
    """Metrics of the shortened runs, each simulated once: "direct" (the flat wall, direct
    switching, to 2.0 s), "tilted_wall" and "curved_wall" (smooth, to 5.5 s)."""
    cache = {}

    def get(name):
        if name not in cache:
            if name == "direct":
                scenario = Scenario()
                scenario = dc.replace(scenario, controller=dc.replace(
                    scenario.controller, transition="direct"))
                run = simulate(scenario, end_time=2.0)
            else:
                run = simulate(load_scenario(SCENARIOS / f"{name}.yaml"), end_time=5.5)
            assert run.failure is None
            cache[name] = compute_metrics(run)
        return cache[name]
    return get


def test_direct_switching_impact_is_large(shortened):
    assert shortened("direct")["impact_force_overshoot_N"] >= 50.0


@pytest.mark.parametrize("name", ["tilted_wall", "curved_wall"])
def test_smooth_bounds_on_tilted_and_curved_walls(shortened, name):
    m = shortened(name)
    assert m["steady_window_s"] >= 2.0
    assert_papers_bounds(m)


def test_readme_results_table_contact_and_impact(smooth, shortened):
    # The rows of the README's results table that these shortened runs already hold (the
    # contact and its 0.5 s impact window), within one unit of the digit the README
    # prints; scripts/check_readme.py checks every row against full runs.
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        import check_readme
    finally:
        sys.path.remove(str(ROOT / "scripts"))
    rows = {row: check_readme.ROWS[row] for row in ("t_contact (s)", "impact overshoot (N)")}
    metrics = {"smooth, flat": smooth, "direct, flat": shortened("direct"),
               "smooth, 10 deg": shortened("tilted_wall"),
               "smooth, 1 m column": shortened("curved_wall")}
    results = check_readme.check(check_readme.readme_table(), metrics, rows)
    assert len(results) == 8
    assert all(ok for *_, ok in results), [r for r in results if not r[-1]]


DETERMINISM_END_S = 1.45
"""s: past the smooth transition's first contact (~1.25 s) and into the force ramp, so the
blocks' contact states (seek, t_impact, the ramp, the latched S_f) have acted."""


def _start(built, q0):
    """A Simulator on a new context of ``built.diagram``, the arm at ``q0``."""
    simulator = Simulator(built.diagram, built.diagram.CreateDefaultContext())
    plant = world_plant(built.world)
    plant.SetPositions(plant.GetMyMutableContextFromRoot(simulator.get_mutable_context()), q0)
    simulator.Initialize()
    return simulator


def _logs(built, simulator) -> dict:
    return read_log(built.logger, built.signals, simulator.get_context())[1]


def test_two_contexts_of_one_diagram_interleaved_equal_two_separate_runs():
    # Two starts (the second 0.01 rad further round joint 1), advanced alternately on one
    # diagram in steps of 7 and 3 ms, must log bit for bit what each gives alone on its own
    # diagram: any state kept on a system (self) instead of its context would mix them.
    scenario = Scenario()
    starts = [np.array(scenario.arm.q0), np.array(scenario.arm.q0) + [0.01, 0, 0, 0, 0, 0]]
    alone = []
    for q0 in starts:
        built = build_diagram(scenario)
        simulator = _start(built, q0)
        simulator.AdvanceTo(DETERMINISM_END_S)
        alone.append(_logs(built, simulator))
    built = build_diagram(scenario)
    simulators = [_start(built, q0) for q0 in starts]
    times = [0.0, 0.0]
    while min(times) < DETERMINISM_END_S:
        for i, step in enumerate((0.007, 0.003)):
            times[i] = min(DETERMINISM_END_S, times[i] + step)
            simulators[i].AdvanceTo(times[i])
    for i, simulator in enumerate(simulators):
        together = _logs(built, simulator)
        for name, data in alone[i].items():
            np.testing.assert_array_equal(together[name], data, err_msg=name)
    # The two starts differ, and both reached the wall: the comparison is not vacuous.
    touch = [np.flatnonzero(logs["contact_truth"][:, SIGNALS.index("in_contact")] > 0.5)
             for logs in alone]
    assert all(t.size for t in touch) and touch[0][0] != touch[1][0]
    assert not np.array_equal(alone[0]["arm_state"], alone[1]["arm_state"])


def test_limits_reported(smooth):
    limits = smooth["limits"]
    assert limits["normal_force_limit_N"] == pytest.approx(135.0)
    assert limits["normal_force_max_after_impact_N"] < 135.0
    assert not any(limits[k] for k in ("normal_force_limit_tripped",
                                       "joint_torque_limit_tripped",
                                       "joint_velocity_limit_tripped",
                                       "joint_position_limit_tripped"))
    # far from every limit the safety layer is the identity: nothing acted
    assert all(action == {"first_s": None, "duration_s": 0.0}
               for action in limits["safety_actions"].values())
