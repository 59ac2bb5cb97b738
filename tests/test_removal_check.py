"""The removal estimate against the truth, cell by cell, by hand."""

import numpy as np
import pytest

from grinding.analysis.removal_check import estimate_metrics, truth_on_estimate_cells
from grinding.scenario import Area

AREA = Area(origin=[1.5, 0.0, 1.0], along=[0.0, 0.04, 0.0], across=[0.0, 0.0, -0.02])
U, V = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, -1.0])


def removal(truth, estimate):
    # The truth on 5 mm cells from 10 mm before the area's origin along u and v, the
    # estimate on 10 mm cells from the same corner: each estimate cell holds 2 x 2 truth
    # cells; the area spans estimate cells 1-4 along u (centres 5-35 mm) and 1-2 across.
    corner = np.asarray(AREA.origin) - 0.01 * (U + V)
    return dict(depth=truth, cell=0.005, corner_W=corner, u_W=U, v_W=V, target_depth=1e-3,
                estimate_depth=estimate, estimate_corner_W=corner, estimate_cell=0.01)


def test_the_truth_is_averaged_over_each_estimate_cell():
    truth = np.arange(12 * 8, dtype=float).reshape(12, 8) * 1e-5
    m = removal(truth, np.zeros((6, 4)))
    on = truth_on_estimate_cells(m)
    # Estimate cell (1, 2): truth cells (2..3, 4..5): 1e-5 x mean(20, 21, 28, 29) = 24.5e-5.
    assert on[1, 2] == pytest.approx(24.5e-5)
    assert on.shape == (6, 4) and np.all(np.isfinite(on))


def test_errors_and_misjudged_cells_over_the_area():
    truth = np.full((12, 8), 1.2e-3)
    estimate = np.full((6, 4), 1.1e-3)  # 0.1 mm short everywhere
    estimate[2, 1] = 0.9e-3  # in the area: judged short of 1 mm, truly past it
    estimate[0, 0] = 5e-3  # beside the area: not counted
    out = estimate_metrics(removal(truth, estimate), AREA)
    # The area's cells: centres 5, 15, 25, 35 mm along (a <= 40 mm) by 5, 15 across: 8.
    assert out["estimate_cells"] == 8
    assert out["estimate_error_max_abs_mm"] == pytest.approx(0.3)
    assert out["estimate_error_mean_abs_mm"] == pytest.approx((7 * 0.1 + 0.3) / 8)
    assert out["estimate_bias_mm"] == pytest.approx(-(7 * 0.1 + 0.3) / 8)
    assert out["estimate_coverage"] == pytest.approx(7 / 8)
    assert out["estimate_misjudged_cells"] == pytest.approx(1 / 8)
