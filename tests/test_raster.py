"""The area planner: passes, step-overs and the approach, worked out by hand."""

import numpy as np
import pytest

from grinding.planning import raster
from grinding.diagram import make_trajectory
from grinding.scenario import Area, Scenario, ScenarioError, Task

START = np.array([1.43, 0.0, 1.2])
"""The tcp at arm.q0."""


def test_pass_offsets_spread_evenly_at_most_the_spacing_apart():
    np.testing.assert_allclose(raster.pass_offsets(0.18, 0.09), [0.0, 0.09, 0.18])
    np.testing.assert_allclose(raster.pass_offsets(0.2, 0.09), [0.0, 0.2 / 3, 0.4 / 3, 0.2])
    np.testing.assert_allclose(raster.pass_offsets(0.05, 0.09), [0.0, 0.05])


def test_the_raster_approaches_the_first_pass_and_stays_on_the_wall():
    task = Task(area=Area(origin=[1.5, -0.15, 1.32], along=[0, 0.3, 0], across=[0, 0, -0.18]),
                pass_spacing=0.09, overlap=0.02, approach_depth=0.02, dwell_s=[0.7])
    points, dwell = raster.path(task, START)
    x = 1.52  # the plane x = 1.5, its normal +x (away from the start), pushed in 2 cm
    expected = [START,
                [1.43, -0.17, 1.32],  # facing the first pass's start, at the start's 7 cm
                [x, -0.17, 1.32],  # the approach: the first pass starts 2 cm past y = -0.15
                [x, 0.17, 1.32],
                [x, 0.17, 1.23],  # the step-over, on the wall
                [x, -0.17, 1.23],
                [x, -0.17, 1.14],
                [x, 0.17, 1.14]]
    np.testing.assert_allclose(points, expected, atol=1e-12)
    assert dwell == [0.0, 0.7, 0.0, 0.0, 0.0, 0.0, 0.0]


def test_a_tilted_area_pushes_in_along_its_own_normal():
    # An area on a plane yawed 30 degrees: along = (−sin, cos, 0) 0.2 m, across −z.
    yaw = np.radians(30.0)
    n = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    along = 0.2 * np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    origin = START + 0.1 * n + 0.25 * along
    task = Task(area=Area(origin=origin.tolist(), along=along.tolist(), across=[0, 0, -0.1]),
                approach_depth=0.03, pass_spacing=0.1)
    points, _ = raster.path(task, START)
    np.testing.assert_allclose(raster.normal(task.area, START), n, atol=1e-12)
    on_wall = points[2:]
    np.testing.assert_allclose((on_wall - origin) @ n, 0.03, atol=1e-12)
    # The facing point keeps the start's own 0.1 m stand-off from the plane.
    assert (points[1] - origin) @ n == pytest.approx(-0.1)


def test_no_facing_point_when_the_first_pass_starts_straight_ahead():
    task = Task(area=Area(origin=[1.5, 0.0, 1.2], along=[0, 0.2, 0], across=[0, 0, -0.09]))
    points, dwell = raster.path(task, START)
    np.testing.assert_allclose(points[:3], [START, [1.52, 0.0, 1.2], [1.52, 0.2, 1.2]])
    assert len(dwell) == len(points) - 1 and dwell[0] == task.dwell_s[0]


def test_the_trajectory_follows_the_raster():
    scenario = Scenario(task=Task(area=Area(), planner="plane"))
    trajectory = make_trajectory(scenario)
    points, _ = raster.path(scenario.task, START)
    for t, point in zip(trajectory.arrival_times(), points):
        np.testing.assert_allclose(trajectory.evaluate(t)[0], point, atol=1e-9)


def test_an_area_whose_plane_passes_through_the_tool_is_refused():
    task = Task(area=Area(origin=[1.43, -0.1, 1.3], along=[0, 0.2, 0], across=[0, 0, -0.1]))
    with pytest.raises(ScenarioError, match="task.area.origin"):
        raster.path(task, START)
