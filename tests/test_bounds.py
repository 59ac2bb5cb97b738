"""The bounds a run is held to (grinding/analysis/bounds.py): each with its source, judged
value <= bound, no verdict where a run gives no value."""

import math

from grinding.analysis.bounds import BOUNDS, PAPER_BOUNDS, PROJECT_TARGETS, judge, within_all


def test_the_papers_figures_and_the_projects_targets():
    assert {k: b for k, (b, _) in PAPER_BOUNDS.items()} == {
        "impact_force_overshoot_N": 5.0, "force_error_max_N": 2.0,
        "position_error_contact_max_mm": 5.0}
    assert {k: b for k, (b, _) in PROJECT_TARGETS.items()} == {
        "position_error_free_max_mm": 1.0, "cop_offset_max_mm": 10.0,
        "tool_tilt_error_max_deg": 2.0}
    assert all("Mohy El Dine" in source for _, source in PAPER_BOUNDS.values())
    assert all("project's" in source for _, source in PROJECT_TARGETS.values())


def test_judge_is_value_at_most_the_bound_and_none_without_a_value():
    metrics = {"impact_force_overshoot_N": 5.0, "force_error_max_N": 2.01,
               "position_error_contact_max_mm": math.nan, "position_error_free_max_mm": 0.2,
               "cop_offset_max_mm": None}
    judged = judge(metrics)
    assert set(judged) == set(BOUNDS)
    assert judged["impact_force_overshoot_N"] == {
        "value": 5.0, "bound": 5.0, "source": PAPER_BOUNDS["impact_force_overshoot_N"][1],
        "within": True}  # at the bound is within
    assert judged["force_error_max_N"]["within"] is False
    assert judged["position_error_free_max_mm"]["within"] is True
    for missing in ("position_error_contact_max_mm", "cop_offset_max_mm",
                    "tool_tilt_error_max_deg"):  # NaN, None, absent
        assert judged[missing]["value"] is None and judged[missing]["within"] is None


def test_within_all_needs_every_value():
    inside = {k: b for k, (b, _) in BOUNDS.items()}
    assert within_all(inside)
    assert not within_all({**inside, "tool_tilt_error_max_deg": 2.5})
    assert not within_all({**inside, "cop_offset_max_mm": math.nan})
    assert within_all({k: inside[k] for k in PAPER_BOUNDS}, PAPER_BOUNDS)
    assert not within_all({k: inside[k] for k in PAPER_BOUNDS})  # the targets missing
