"""The controller's removal estimate (``grinding.systems.planning.removal_estimate``)
against the ground truth (``grinding.plant.removal_map``), cell by cell."""

import numpy as np

from grinding.planning.coverage import cells_in_area


def truth_on_estimate_cells(removal: dict) -> np.ndarray:
    """m: the true depth averaged over each cell of the estimate's grid, from the truth's
    cells whose centres lie in it (NaN where none does); ``removal`` as
    ``simulate.Run.removal`` with the estimate (``estimate_depth``, ``estimate_corner_W``,
    ``estimate_cell``; both grids along the same u_W, v_W)."""
    depth, cell = removal["depth"], removal["cell"]
    shape, size = removal["estimate_depth"].shape, removal["estimate_cell"]
    i, j = np.meshgrid(np.arange(depth.shape[0]) + 0.5, np.arange(depth.shape[1]) + 0.5,
                       indexing="ij")
    offset = removal["corner_W"] - removal["estimate_corner_W"]
    a = offset @ removal["u_W"] + cell * i
    b = offset @ removal["v_W"] + cell * j
    I, J = np.floor(a / size).astype(int), np.floor(b / size).astype(int)
    inside = (I >= 0) & (I < shape[0]) & (J >= 0) & (J < shape[1])
    sums, counts = np.zeros(shape), np.zeros(shape)
    np.add.at(sums, (I[inside], J[inside]), depth[inside])
    np.add.at(counts, (I[inside], J[inside]), 1.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(counts > 0, sums / counts, np.nan)


def estimate_metrics(removal: dict, area) -> dict:
    """The estimate's error e = estimate - truth (mm) over the area's cells of the
    estimate's grid: mean |e|, max |e|, its mean (the bias), and the share of cells the
    estimate judges otherwise than the truth (at the target depth or not): the cells a
    re-pass would miss or visit for nothing."""
    truth = truth_on_estimate_cells(removal)
    cells = cells_in_area(removal["estimate_corner_W"], removal["u_W"], removal["v_W"],
                          removal["estimate_cell"], removal["estimate_depth"].shape,
                          area) & np.isfinite(truth)
    estimate, truth = removal["estimate_depth"][cells], truth[cells]
    e = 1e3 * (estimate - truth)
    target = removal["target_depth"]
    return {
        "estimate_cells": int(cells.sum()),
        "estimate_error_mean_abs_mm": float(np.mean(np.abs(e))),
        "estimate_error_max_abs_mm": float(np.max(np.abs(e))),
        "estimate_bias_mm": float(np.mean(e)),
        "estimate_coverage": float(np.mean(estimate >= target)),
        "estimate_misjudged_cells": float(np.mean((estimate >= target) != (truth >= target))),
    }
