"""The scan pass: a raster at stand-off that sweeps the radars over every point a disc of the
area's plan could press, before the plan is made on what they saw (scan, then plan).

Every point the planner asks about is the footprint of a disc on a pass: the area and the
passes' overlap past its ends, widened by a disc radius R all round (the region
``scan_region``). The radars ride at fixed offsets from the tcp, so each pass of the tcp along
``area.along`` draws one line of returns per distinct offset across it; the passes are placed
so that the lines lie at most ``max_gap`` apart across the whole region (``scan_lines``). A
quadric fitted to the lines under a disc needs three of them to give its curvature across
the passes: with lines ``max_gap`` = 2 R / 3 apart every disc covers at least three.
Along the passes each line is drawn from one end of the region to the other by the radars
on it, whatever their offset along.

Waypoints (tcp, W): the start, the first scan pass's start at the start's own stand-off from
the area's plane, then the passes' ends and the step-overs at that stand-off, alternating
in direction; the trajectory source stops at each (rest to rest).
"""

from __future__ import annotations

import numpy as np

from grinding.planning import raster
from grinding.scenario import ScenarioError, Task


def scan_region(task: Task, radius: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """((a_lo, a_hi), (b_lo, b_hi)), m along and across the area from its origin: every
    point under a disc of ``radius`` centred on a pass of the plan."""
    length = np.linalg.norm(task.area.along)
    width = np.linalg.norm(task.area.across)
    return ((-task.overlap - radius, length + task.overlap + radius),
            (-radius, width + radius))


def scan_lines(offsets_v, lo: float, hi: float, max_gap: float) -> np.ndarray:
    """m across the area: the fewest evenly spread pass positions b_j whose lines
    b_j + c (c in ``offsets_v``, the radars' offsets across, m) run from ``lo`` to ``hi``
    with no gap wider than ``max_gap`` between neighbours in it: the passes from lo - min c
    to hi - max c (the tool over the region), spread as little further out on both sides
    as needed where the region is narrower than the radars' span (its middle would lie
    between their lines)."""
    c = np.unique(np.round(np.asarray(offsets_v, float), 9))
    spread = c.max() - c.min()
    most = int(np.ceil((hi - lo + spread) / max_gap)) + 2  # a line every gap: enough
    for extra in np.arange(0.0, spread + max_gap, max_gap / 8):  # the tool off it least
        for count in range(1, most + 1):
            first, last = lo - c.min() - extra, hi - c.max() + extra
            if last < first:
                first = last = 0.5 * (first + last)
            b = np.linspace(first, last, count)
            lines = np.add.outer(b, c).ravel()
            inside = np.sort(np.r_[lo, hi, lines[(lines > lo) & (lines < hi)]])
            if (lines.min() <= lo + 1e-12 and lines.max() >= hi - 1e-12
                    and np.max(np.diff(inside)) <= max_gap + 1e-12):
                return b
    raise ValueError(f"scan_lines: no raster of the radars' offsets {c.tolist()} m leaves "
                     f"gaps of at most {max_gap} m")


def scan_path(task: Task, start, radar_uv, radius: float) -> np.ndarray:
    """Waypoints (N x 3, m in W) of the scan from the tcp's ``start``: the radars' offsets
    (``radar_uv``, k x 2, m along and across the area, from the tcp) swept over the
    ``scan_region`` at the start's stand-off from the area's plane, lines at most 2
    ``radius`` / 3 apart (``scan_lines``)."""
    start = np.asarray(start, float)
    n = raster.normal(task.area, start)
    o = np.asarray(task.area.origin, float)
    stand_off = np.dot(n, o - start)
    if stand_off <= 1e-3:
        raise ScenarioError(f"task.area.origin = {task.area.origin!r}: the area's plane must "
                            f"lie in front of the tool's start {start.round(3).tolist()}")
    u, v = raster.axes(task.area)
    (a_lo, a_hi), (b_lo, b_hi) = scan_region(task, radius)
    uv = np.asarray(radar_uv, float)
    # Each line (an offset across) is drawn along by its radars: from a_lo by the one
    # furthest back to a_hi by the one furthest ahead; the tcp runs what the worst line needs.
    lines = [uv[np.isclose(uv[:, 1], c, atol=1e-9), 0] for c in uv[:, 1]]
    a_first = max(a_lo - along.min() for along in lines)
    a_last = min(a_hi - along.max() for along in lines)
    if a_last <= a_first:
        a_first = a_last = 0.5 * (a_first + a_last)
    points = [start]
    plane = o - stand_off * n
    for k, b in enumerate(scan_lines(uv[:, 1], b_lo, b_hi, 2 * radius / 3)):
        ends = (a_first, a_last) if k % 2 == 0 else (a_last, a_first)
        points += [plane + a * u + b * v for a in ends]
    points = np.array(points)
    keep = np.r_[True, np.linalg.norm(np.diff(points, axis=0), axis=1) > 1e-9]
    return points[keep]
