"""The paper's controller on a second arm, the KUKA KR 16-2 (roll-bend-roll wrist), in
closed loop, shortened as tests/test_closed_loop.py: the paper's bounds on the flat, the
10 degree and the curved wall, with the gains derived from this arm's model.

Bounds (as tests/test_closed_loop.py, sources in the README): impact overshoot <= 5 N
(Sec. III, Fig. 11b, "negligible"; 5 N is the project's reading), force error <= 2 N
(Fig. 12b, "an error less than 2 N"), contact position error <= 5 mm (Fig. 8), centre of
pressure <= 10 mm and tool tilt <= 2 deg (the project's targets, Fig. 15's "near the disc
centre"). One run per wall, shared by the module's tests.
"""

from pathlib import Path

import pytest

from grinding.analysis.faults import Fault, apply_fault
from grinding.analysis.metrics import compute_metrics
from grinding.scenario import load_scenario
from grinding.simulate import simulate
from rigs import assert_papers_bounds

SCENARIOS = Path(__file__).resolve().parents[1] / "grinding" / "scenarios"
WALLS = {"flat": ("", 4.5), "tilted": ("tilted_wall.yaml", 5.5),
         "curved": ("curved_wall.yaml", 5.5)}
"""wall: (its file of scenarios/, merged onto the KUKA's scenario; s simulated)."""
_RUNS = {}


def _run(wall):
    if wall not in _RUNS:
        base, end = WALLS[wall]
        scenario = load_scenario(SCENARIOS / "kuka_kr16_2_paper.yaml")
        if base:
            scenario = apply_fault(scenario, Fault(wall, wall, "", 0.0, 0.0, base=base))
        run = simulate(scenario, end_time=end)
        _RUNS[wall] = (run, compute_metrics(run))
    return _RUNS[wall]


@pytest.mark.parametrize("wall", [
    pytest.param(w, marks=pytest.mark.xdist_group(f"kuka {w}")) for w in WALLS])
def test_the_papers_bounds_on_the_kuka(wall):  # each wall its own group: its own run
    run, m = _run(wall)
    assert run.failure is None
    assert m["steady_window_s"] >= 1.0
    assert_papers_bounds(m)
    assert not any(m["limits"][k] for k in ("normal_force_limit_tripped",
                                            "joint_torque_limit_tripped",
                                            "joint_velocity_limit_tripped",
                                            "joint_position_limit_tripped"))
