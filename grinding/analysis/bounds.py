"""The bounds a run of the paper's task is held to, each with its source.

``PAPER_BOUNDS`` are the paper's own figures (Mohy El Dine et al. 2017, Sec. III);
``PROJECT_TARGETS`` are this project's, where the paper shows a figure but gives no number.
A metric is within its bound when its value is at most the bound. ``judge`` gives, for a
run's metrics, each bound with its source and the verdict; metrics.json carries it as
``bounds``.
"""

from __future__ import annotations

import math

PAPER_BOUNDS = {
    "impact_force_overshoot_N": (
        5.0, "Mohy El Dine et al. 2017, Sec. III and Fig. 11b: 'negligible impact force' with "
             "the smooth transition; 5 N is the project's reading of 'negligible'"),
    "force_error_max_N": (
        2.0, "Mohy El Dine et al. 2017, Sec. III and Fig. 12b: the force 'is maintained along "
             "the path with an error less than 2 N'"),
    "position_error_contact_max_mm": (
        5.0, "Mohy El Dine et al. 2017, Sec. III and Fig. 8: position errors limited 'to 0 mm "
             "before and 5 mm after contact'"),
}
"""metric: (bound, source), the paper's."""
PROJECT_TARGETS = {
    "position_error_free_max_mm": (
        1.0, "Fig. 8 shows 0 mm before contact; 1 mm is the project's tolerance on it"),
    "cop_offset_max_mm": (
        10.0, "Fig. 15 shows the centre of pressure 'near the disc centre'; 10 mm is the "
              "project's target"),
    "tool_tilt_error_max_deg": (
        2.0, "the disc flat on the wall (Sec. II-D, the tool normal to the surface); 2 deg "
             "is the project's target"),
}
"""metric: (bound, source), the project's."""
BOUNDS = {**PAPER_BOUNDS, **PROJECT_TARGETS}


def judge(metrics: dict) -> dict:
    """{metric: {"value", "bound", "source", "within"}} for each of ``BOUNDS``; ``within``
    is None where the run gives no value (a run that never touched has no contact error)."""
    judged = {}
    for name, (bound, source) in BOUNDS.items():
        value = metrics.get(name)
        known = isinstance(value, (int, float)) and math.isfinite(value)
        judged[name] = {"value": value if known else None, "bound": bound, "source": source,
                        "within": bool(value <= bound) if known else None}
    return judged


def within_all(metrics: dict, bounds: dict = BOUNDS) -> bool:
    """Whether every metric of ``bounds`` has a value within its bound."""
    return all(isinstance(metrics.get(k), (int, float)) and math.isfinite(metrics[k])
               and metrics[k] <= bound for k, (bound, _) in bounds.items())
