"""The area planner: a raster of passes over ``task.area``, as waypoints for the trajectory.

The planner knows only the nominal plane the area lies on (its belief); the controller
follows the true surface by force and radars. Passes run along ``area.along``; their
centre lines are spread evenly from one edge of the area to the other, at most
``task.pass_spacing`` apart, so the disc's centre runs over both edges and its rim grinds a
disc radius beyond them. Each pass runs ``task.overlap`` past both ends of the area, and
passes alternate in direction (a boustrophedon), stepping over along ``area.across``
with the tool on the wall.

Waypoints (tcp, W): the start; in free space, the point facing the first pass's start at
the start's own stand-off from the plane; the approach, the first pass's start pushed
``task.approach_depth`` behind the plane (the dwell ``task.dwell_s[0]`` is held there, for
the force to ramp up, eq. 14); then the passes' ends and the step-overs, all pushed in
alike. The trajectory source stops at each waypoint (jerk-limited, rest to rest).
"""

from __future__ import annotations

import numpy as np

from grinding.scenario import Area, ScenarioError, Task


def axes(area: Area) -> tuple[np.ndarray, np.ndarray]:
    """(u, v): unit vectors along the passes and across them, in W."""
    return (np.asarray(area.along, float) / np.linalg.norm(area.along),
            np.asarray(area.across, float) / np.linalg.norm(area.across))


def normal(area: Area, start) -> np.ndarray:
    """The plane's unit normal pointing away from ``start`` (the tcp's start, m in W):
    into the wall."""
    n = np.cross(*axes(area))
    return n if np.dot(n, np.asarray(area.origin) - np.asarray(start)) >= 0 else -n


def pass_offsets(width: float, pass_spacing: float) -> np.ndarray:
    """m across the area (0 .. width) of the passes' centre lines: the fewest passes whose
    spacing is at most ``pass_spacing``, the first and last on the edges."""
    count = int(np.ceil(width / pass_spacing - 1e-9)) + 1
    return np.linspace(0.0, width, count)


def passes(area: Area, pass_spacing: float, overlap: float) -> np.ndarray:
    """(passes, 2, 3): each pass's start and end on the plane, m in W, in the order run."""
    o = np.asarray(area.origin, float)
    length = np.linalg.norm(area.along)
    u, v = axes(area)
    ends = (-overlap, length + overlap)
    out = []
    for k, w in enumerate(pass_offsets(np.linalg.norm(area.across), pass_spacing)):
        a, b = ends if k % 2 == 0 else ends[::-1]
        out.append([o + a * u + w * v, o + b * u + w * v])
    return np.array(out)


def path(task: Task, start) -> tuple[np.ndarray, list[float]]:
    """(waypoints, dwell_s) of ``task`` from the tcp's ``start`` (m in W): the waypoints
    including the start (N x 3) and the N - 1 dwells at waypoints 1..N-1 (s): the task's
    own waypoints without an area, its raster with one."""
    start = np.asarray(start, float)
    if task.area is None:
        return np.vstack([start, task.waypoints]), list(task.dwell_s)
    n = normal(task.area, start)
    lines = passes(task.area, task.pass_spacing, task.overlap)
    stand_off = np.dot(n, lines[0, 0] - start)
    if stand_off <= 1e-3:
        raise ScenarioError(f"task.area.origin = {task.area.origin!r}: the area's plane must "
                            f"lie in front of the tool's start {start.round(3).tolist()}")
    facing = lines[0, 0] - stand_off * n
    push = task.approach_depth * n
    points = [start]
    dwell = []
    if np.linalg.norm(facing - start) > 1e-9:
        points.append(facing)
        dwell.append(0.0)
    points.append(lines[0, 0] + push)
    dwell.append(task.dwell_s[0])
    for k, (a, b) in enumerate(lines):
        if k > 0:
            points.append(a + push)  # the step-over, on the wall
            dwell.append(0.0)
        points.append(b + push)
        dwell.append(0.0)
    return np.array(points), dwell
