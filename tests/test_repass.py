"""Re-passes planned over the cells the removal estimate finds short."""

import numpy as np
import pytest

from grinding.planning.repass import legs_time, plan_round
from grinding.scenario import Task
from test_surface_raster import AREA, K, R, k_p, scanned

TASK = Task(area=AREA, overlap=0.09, pass_spacing=0.09)
ROUND = dict(radius=R, process=dict(stiffness=K, omega=600.0, preston_k=k_p(TASK)))
"""plan_round's disc and process: the flat disc's calibration of test_surface_raster."""
ORIGIN = np.asarray(AREA.origin)
U, V = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, -1.0])  # along, across the area
PUSH = np.array([TASK.approach_depth, 0.0, 0.0])  # into the flat wall at x = 1.5 m


def depth_short_where(grid, boxes):
    """m: the target depth on every cell but those whose centre (a, b from the area's
    origin, m) falls in one of ``boxes`` ((a_lo, a_hi, b_lo, b_hi)): none there."""
    A, B = grid.centres()
    A, B = A - 0.2, B - 0.2  # scanned's grid: a 0.2 m margin round the area
    depth = np.full(grid.shape, TASK.target_depth)
    for a_lo, a_hi, b_lo, b_hi in boxes:
        depth[(A > a_lo) & (A < a_hi) & (B > b_lo) & (B < b_hi)] = 0.0
    return depth


def test_one_band_one_pass_centred_on_it_a_radius_beyond_its_ends():
    flat = scanned(lambda a, b: 0.0 * a)
    # Short: the cells centred at a = 105..145 mm, b = 55..75 mm. The pass at b = 65 mm
    # (the band's middle), from 105 - 90 = 15 mm to 145 + 90 = 235 mm; from the tcp at
    # the area's origin the near end (15 mm) first: a step-over of
    # sqrt(15^2 + 65^2) = 66.7 mm in 4 steps of at most 20 mm, then the 220 mm pass.
    depth = depth_short_where(flat.grid, [(0.1, 0.15, 0.05, 0.08)])
    legs, aimed, _ = plan_round(flat, depth, TASK, **ROUND, start_W=ORIGIN, time_left_s=10.0)
    assert len(legs) == 2
    np.testing.assert_array_equal(aimed, depth == 0.0)  # the 5 x 3 cells
    assert aimed.sum() == 15
    (over, n_over), (line, n_line) = legs
    np.testing.assert_allclose(over[[0, -1]], [ORIGIN + PUSH,
                                               ORIGIN + 0.015 * U + 0.065 * V + PUSH],
                               atol=1e-6)
    assert len(over) == 5
    np.testing.assert_allclose(line[[0, -1]], [ORIGIN + 0.015 * U + 0.065 * V + PUSH,
                                               ORIGIN + 0.235 * U + 0.065 * V + PUSH],
                               atol=1e-6)
    np.testing.assert_allclose(np.diff(line, axis=0)[:, 1], 0.22 / (len(line) - 1))
    assert np.diff(line, axis=0)[:, 1].max() <= 0.02 + 1e-12
    np.testing.assert_allclose(np.r_[n_over, n_line], np.tile([1.0, 0.0, 0.0], (
        len(over) + len(line), 1)), atol=1e-6)  # the flat wall's normal
    # 66.7 + 220 mm at 0.1 m/s.
    assert legs_time(legs, TASK.v_max) == pytest.approx((np.hypot(0.015, 0.065) + 0.22) / 0.1,
                                                        rel=1e-6)


def test_bands_from_the_nearest_as_many_as_the_time_left_allows():
    flat = scanned(lambda a, b: 0.0 * a)
    # Two short stripes the whole length, at b = 5..15 mm and 165..175 mm: 150 mm apart,
    # more than a band's 90 mm, so two bands. From the tcp at (a, b) = (0, 180 mm) the
    # near one first (b = 170 mm, its ends a radius beyond the first and last cells'
    # centres at 5 and 295 mm: -85 and 385 mm; the near end -85 mm first). Its legs:
    # sqrt(85^2 + 10^2) = 85.6 mm and 470 mm, 5.56 s at 0.1 m/s; the second band's (a
    # 160 mm step-over and 470 mm, 6.3 s) does not fit in 10 s: one band.
    depth = depth_short_where(flat.grid, [(0.0, 0.3, 0.0, 0.02), (0.0, 0.3, 0.16, 0.18)])
    start = ORIGIN + 0.18 * V
    legs, aimed, _ = plan_round(flat, depth, TASK, **ROUND, start_W=start, time_left_s=10.0)
    assert len(legs) == 2
    A, B = flat.grid.centres()
    np.testing.assert_array_equal(aimed, (depth == 0.0) & (B - 0.2 > 0.16))  # 30 cells
    np.testing.assert_allclose(legs[1][0][[0, -1]], [ORIGIN - 0.085 * U + 0.17 * V + PUSH,
                                                     ORIGIN + 0.385 * U + 0.17 * V + PUSH],
                               atol=1e-6)
    assert legs_time(legs, TASK.v_max) == pytest.approx((np.hypot(0.085, 0.01) + 0.47) / 0.1,
                                                        rel=1e-6)
    both, _, _ = plan_round(flat, depth, TASK, **ROUND, start_W=start, time_left_s=20.0)
    assert len(both) == 4  # then the far band, from the end the first one left at (385 mm)
    np.testing.assert_allclose(both[3][0][[0, -1]], [ORIGIN + 0.385 * U + 0.01 * V + PUSH,
                                                     ORIGIN - 0.085 * U + 0.01 * V + PUSH],
                               atol=1e-6)
    assert plan_round(flat, depth, TASK, **ROUND, start_W=start, time_left_s=5.0)[0] == ()
    # The near stripe given up (a round's pass wore nothing there): the far one alone,
    # from (0, 180 mm) to its near end (-85, 10 mm), then along it.
    far, _, _ = plan_round(flat, depth, TASK, **ROUND, start_W=start, time_left_s=20.0,
                        skip=(B - 0.2 > 0.16))
    assert len(far) == 2
    np.testing.assert_allclose(far[1][0][[0, -1]], [ORIGIN - 0.085 * U + 0.01 * V + PUSH,
                                                    ORIGIN + 0.385 * U + 0.01 * V + PUSH],
                               atol=1e-6)


def test_nothing_short_no_legs():
    flat = scanned(lambda a, b: 0.0 * a)
    depth = depth_short_where(flat.grid, [(0.31, 0.4, 0.0, 0.18)])  # short only outside
    assert plan_round(flat, depth, TASK, **ROUND, start_W=ORIGIN, time_left_s=100.0)[0] == ()


def test_a_pass_stays_within_the_raster_s_ends():
    # With no overlap the raster runs from a = 0 to 300 mm: a short stripe at the far end
    # (cells at 255..295 mm, b = 85..95 mm) gets its pass from 255 - 90 = 165 mm to 300 mm
    # (not 385), at b = 90 mm, its near end first from the tcp at (300 mm, 90 mm).
    flat = scanned(lambda a, b: 0.0 * a)
    depth = depth_short_where(flat.grid, [(0.25, 0.3, 0.08, 0.1)])
    task = Task(area=AREA, overlap=0.0, pass_spacing=0.09)
    start = ORIGIN + 0.3 * U + 0.09 * V
    legs, aimed, _ = plan_round(flat, depth, task, **ROUND, start_W=start,
                                time_left_s=10.0)
    assert len(legs) == 1  # starts where the tcp is: no step-over
    np.testing.assert_allclose(legs[0][0][[0, -1]], [start + PUSH,
                                                     ORIGIN + 0.165 * U + 0.09 * V + PUSH],
                               atol=1e-6)


def test_a_pass_stays_within_the_raster_s_span_short_of_a_rise():
    # The raster's passes run from a = 40 mm (a wall rising before the area's start), not
    # the overlap before it: the re-pass of a stripe at the start (cells at 5..45 mm)
    # starts there too, not at 5 - 90 mm, and ends a radius past the stripe.
    flat = scanned(lambda a, b: 0.0 * a)
    depth = depth_short_where(flat.grid, [(0.0, 0.05, 0.08, 0.1)])
    legs, _, _ = plan_round(flat, depth, TASK, **ROUND, start_W=ORIGIN, time_left_s=10.0,
                            span=(0.04, 0.39))
    ends = (legs[-1][0][[0, -1]] - ORIGIN) @ U
    np.testing.assert_allclose(sorted(ends), [0.04, 0.045 + R], atol=1e-6)


def test_a_pass_stays_where_the_disc_stays_on_the_wall():
    # The short stripe along the area's first edge (b = 5..15 mm), but the disc kept on
    # the wall seen with its centre at b >= 70 mm (the raster's ``within``, by a reveal):
    # the pass runs there, not on the stripe.
    flat = scanned(lambda a, b: 0.0 * a)
    depth = depth_short_where(flat.grid, [(0.0, 0.3, 0.0, 0.02)])
    legs, aimed, _ = plan_round(flat, depth, TASK, **ROUND, start_W=ORIGIN,
                                time_left_s=20.0, within=(0.07, 0.18))
    np.testing.assert_array_equal(aimed, depth == 0.0)
    line = legs[-1][0]
    np.testing.assert_allclose((line - ORIGIN) @ V, 0.07, atol=1e-9)


@pytest.mark.parametrize("short_by, force", [
    (1.0, 90.0),  # nothing removed: more than a whole pass asks (1.1 / 0.955 x 90 N): 90 N
    (0.5, 0.6 / (3 / np.pi) * 90.0),  # 0.5 mm and a tenth more: 56.5 N
    (0.05, 20.0),  # 0.15 mm asks 14.1 N: the least, task.repass_force_min
])
def test_a_round_runs_at_the_force_its_short_cells_ask(short_by, force):
    # The flat disc's calibration: a pass at 90 N removes 3 d / pi = 0.955 mm under its
    # centre line, and Preston's depth is in proportion to the force on a flat wall. Short
    # cells 5 x 3 with the band's middle row on the pass's centre line, each asking what it
    # lacks and a tenth of the 1 mm target more.
    flat = scanned(lambda a, b: 0.0 * a)
    depth = depth_short_where(flat.grid, [(0.1, 0.15, 0.05, 0.08)])
    depth[depth == 0.0] = TASK.target_depth - 1e-3 * short_by
    _, aimed, asked = plan_round(flat, depth, TASK, **ROUND, start_W=ORIGIN, time_left_s=10.0)
    assert aimed.sum() == 15
    assert asked == pytest.approx(force, rel=0.01)
    # No leg planned (no time for one): the task's force.
    assert plan_round(flat, depth, TASK, **ROUND, start_W=ORIGIN, time_left_s=0.1)[2] == 90.0
