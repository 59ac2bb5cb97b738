"""The scan pass: its lines across the area and its waypoints at stand-off, by hand."""

import numpy as np
import pytest

from grinding.planning.scan import scan_lines, scan_path, scan_region
from grinding.scenario import Area, ScenarioError, Task

R = 0.09
UV = np.array([[-0.085, 0.085], [0.085, 0.085], [0.085, -0.085], [-0.085, -0.085]])
"""The project tool's radars from the tcp along and across an area along +y, across -z."""
START = np.array([1.43, 0.0, 1.2])
TASK = Task(area=Area(origin=[1.5, -0.15, 1.32], along=[0.0, 0.3, 0.0],
                      across=[0.0, 0.0, -0.18]), overlap=0.09)


def test_the_lines_leave_no_gap_wider_than_asked():
    # Offsets -85 and +85 mm across, lines wanted from -90 to 270 mm at most 60 mm apart:
    # passes from -5 to 185 mm; four leave 63.4 mm gaps, five 47.5 mm at most.
    b = scan_lines(UV[:, 1], -0.09, 0.27, 0.06)
    np.testing.assert_allclose(b, np.linspace(-0.005, 0.185, 5), atol=1e-12)
    lines = np.sort(np.add.outer(b, [-0.085, 0.085]).ravel())
    assert lines[0] == pytest.approx(-0.09) and lines[-1] == pytest.approx(0.27)
    assert np.diff(lines).max() == pytest.approx(0.0475)
    four = np.sort(np.add.outer(np.linspace(-0.005, 0.185, 4), [-0.085, 0.085]).ravel())
    assert np.diff(four).max() > 0.06


def test_the_scan_sweeps_every_footprint_of_the_plan_at_the_starts_stand_off():
    # The region: 0.3 m + 2 x (overlap + R) = 0.66 m along (from -0.18), 0.18 + 2 R across.
    (a_lo, a_hi), (b_lo, b_hi) = scan_region(TASK, R)
    assert (a_lo, a_hi, b_lo, b_hi) == pytest.approx((-0.18, 0.48, -0.09, 0.27))
    points = scan_path(TASK, START, UV, R)
    np.testing.assert_allclose(points[0], START)
    plane = points[1:]
    np.testing.assert_allclose(plane[:, 0], 1.43)  # the start's 70 mm off the plane x = 1.5
    # Each pass: the radars 85 mm behind and ahead draw [a_lo, a_hi] from a_lo + 85 mm to
    # a_hi - 85 mm (y = -0.15 + a); across, -z from 1.32 m, the five passes' lines.
    y = plane[:, 1] + 0.15
    np.testing.assert_allclose(sorted(set(np.round(y, 9))), [a_lo + 0.085, a_hi - 0.085])
    b = np.unique(np.round(1.32 - plane[:, 2], 9))
    np.testing.assert_allclose(b, np.linspace(-0.005, 0.185, 5), atol=1e-9)
    # A boustrophedon: each pass along y at one height, the step-over across only, the
    # next pass back the other way.
    assert len(plane) == 10
    np.testing.assert_allclose(plane[1::2, 2], plane[0::2, 2])
    np.testing.assert_allclose(plane[2::2, 1], plane[1:-1:2, 1])
    directions = np.sign(plane[1::2, 1] - plane[0::2, 1])
    np.testing.assert_array_equal(directions, [1, -1, 1, -1, 1])

def test_an_area_behind_the_tool_is_refused():
    task = Task(area=Area(origin=[1.43, -0.1, 1.3], along=[0, 0.2, 0], across=[0, 0, -0.1]))
    with pytest.raises(ScenarioError, match="task.area.origin"):
        scan_path(task, START, UV, R)


def test_an_area_narrower_than_the_radars_span_spreads_its_passes_out():
    # Lines wanted from -90 to 130 mm: passes from -5 to 45 mm would leave the middle
    # (-5 .. 45 mm) between the two offsets' lines; three passes 55 mm apart from -35 mm
    # close it.
    b = scan_lines(UV[:, 1], -0.09, 0.13, 0.06)
    lines = np.sort(np.add.outer(b, [-0.085, 0.085]).ravel())
    inside = np.r_[-0.09, lines[(lines > -0.09) & (lines < 0.13)], 0.13]
    assert len(b) == 3 and np.diff(inside).max() <= 0.06 + 1e-12
    assert lines[0] <= -0.09 and lines[-1] >= 0.13
