"""Re-passes: legs over the area's cells still short of the target depth, planned on the
height map from the controller's own removal estimate (``grinding.planning.coverage``).

The short cells (``coverage.below_target``) are gathered into bands across the area (along
v), each at most ``band`` wide; each band gets one pass along u with the disc centred on
it (or as near it as the disc stays on the wall seen: the raster's ``SurfacePlan.within``),
from a disc's radius before its first short cell to a radius past its last (a point
under the pass is worn by the whole disc's crossing), within the raster's ends (the
area and ``task.overlap``). The bands run one after the other, from the one nearest the
tcp, each from its end nearest to where the disc is; on-surface step-overs join them. The
tcp is on the surface the map saw (``surface_raster.on_surface``: the footprint's height
and normal) pushed ``task.approach_depth`` into it, as the raster's.
"""

from __future__ import annotations

import numpy as np

from grinding.planning.coverage import below_target, cells_in_area
from grinding.planning.height_map import HeightMap
from grinding.planning.surface_raster import across, footprints, on_surface, patch

GIVE_UP = 0.1
"""A cell a round's pass aimed at that deepened by less than this share of the target
depth is given up: the disc cannot reach it. A round's force asks its passes for this
much more than the short cells lack."""


def legs_time(legs, v_max: float) -> float:
    """s: the legs' polylines' length at ``v_max`` (m/s): the time they take, less the
    starts and stops."""
    return sum(float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))
               for points, _ in legs) / v_max


def bands(short: np.ndarray, centres_b: np.ndarray, width: float) -> list[np.ndarray]:
    """The short cells (mask) split into bands across: from the lowest b up, each band the
    short cells within ``width`` (m) of its first one's b; masks in order of b."""
    out, rest = [], short.copy()
    while rest.any():
        b_first = centres_b[rest].min()
        band = rest & (centres_b <= b_first + width + 1e-9)
        out.append(band)
        rest &= ~band
    return out


def plan_round(height_map: HeightMap, depth: np.ndarray, task, *, radius: float,
               process: dict, start_W, time_left_s: float, skip=None,
               within=(-np.inf, np.inf), span=None, step: float = 0.02) -> tuple:
    """(legs, aimed, force): the legs (as ``SurfacePlan.legs``) of one round of re-passes
    over the cells of ``task.area`` whose estimated ``depth`` (the map's grid, m) is short of
    ``task.target_depth`` (but those of the mask ``skip``), from the tcp at ``start_W``
    (m, W): bands of a disc's ``radius`` across (one pass removes near its full depth
    within half a radius either side of its centre line: 0.955 to 1.14 of it on the flat
    wall, ``surface_raster``), as many of them as their legs' time at ``task.v_max``
    (``legs_time``) fits into ``time_left_s`` (s); and the mask of the short cells of the
    bands planned. A pass's centre line lies ``within`` (lo, hi) (m across the area from
    its origin) and runs within ``span`` (m along it: the raster's, ``SurfacePlan.span``;
    None: ``task.overlap`` past its ends). Points every ``step`` m. No legs: none is short,
    or no band fits. ``force`` (N): the round's (``round_force``, ``process`` the pad's
    ``stiffness``, the spindle's ``omega`` and ``preston_k``); the task's with no legs."""
    g = height_map.grid
    inside = cells_in_area(g.corner_W, g.u_W, g.v_W, g.cell, g.shape, task.area)
    short = below_target(depth, task.target_depth, inside)
    if skip is not None:
        short &= ~skip
    aimed = np.zeros_like(short)
    if not short.any():
        return (), aimed, task.force
    o = np.asarray(task.area.origin, float) - g.corner_W
    a0, b0 = o @ g.u_W, o @ g.v_W
    length = np.linalg.norm(task.area.along)
    span = (-task.overlap, length + task.overlap) if span is None else span
    footprint = footprints(height_map, a0, b0, radius)
    A, B = g.centres()
    A, B = A - a0, B - b0
    here = g.coordinates(start_W)
    a, b = float(here[0][0]) - a0, float(here[1][0]) - b0
    order = bands(short, B, radius)
    if abs(B[order[-1]].mean() - b) < abs(B[order[0]].mean() - b):
        order = order[::-1]
    push = task.approach_depth * g.n_W
    legs, used, lines = [], 0.0, []
    for band in order:
        b_c = float(np.clip(0.5 * (B[band].min() + B[band].max()), *within))
        ends = np.clip([A[band].min() - radius, A[band].max() + radius], *span)
        if abs(ends[1] - a) < abs(ends[0] - a):
            ends = ends[::-1]
        new = [_line(g, footprint, a0, b0, (a, b), (ends[0], b_c), step, push),
               _line(g, footprint, a0, b0, (ends[0], b_c), (ends[1], b_c), step, push)]
        new = [leg for leg in new if leg is not None]
        t = legs_time(new, task.v_max)
        if used + t > time_left_s:
            break
        legs += new
        used += t
        aimed |= band
        lines.append((A[band], B[band] - b_c, depth[band], b_c))
        a, b = ends[1], b_c
    if not legs:
        return (), aimed, task.force
    return tuple(legs), aimed, round_force(lines, footprint, task, radius=radius, **process)


def round_force(lines, footprint, task, *, radius: float, stiffness: float, omega: float,
                preston_k: float) -> float:
    """N: the least force, in [``task.repass_force_min``, ``task.force``], at which a pass
    along each of ``lines`` ((a, y, depth, b): its short cells' a along the area and y
    across from its centre line b, m, and their estimated depth, m) gives every cell the
    target less its depth, plus ``GIVE_UP`` of the target: the pass's Preston depth at y
    (``across`` at ``task.v_max``) from the patch at that force (``patch``) on the surface
    under the disc at each cell's a (``footprint``; the flat pad where the map saw too
    little). Preston's depth grows about in proportion to the force (exactly on a flat
    wall), so the force is scaled by the largest ratio of the depth asked to the depth
    given until no cell asks more (at most five times)."""
    force_min = min(task.repass_force_min, task.force)
    asked = [task.target_depth * (1.0 + GIVE_UP) - d for _, _, d, _ in lines]

    def ratio(force):
        worst = 0.0
        for (a, y, _, b), need in zip(lines, asked):
            for a_k in np.unique(np.round(a, 3)):
                seen = footprint(a_k, b)
                kappa = (0.0, 0.0, 0.0) if seen is None else seen[2]
                bins, given = across(*patch(kappa, force, stiffness, radius), omega=omega,
                                     feed=task.v_max, preston_k=preston_k)
                at = np.isclose(np.round(a, 3), a_k)
                worst = max(worst, float(np.max(need[at] / np.maximum(
                    np.interp(y[at], bins, given, left=0.0, right=0.0), 1e-12))))
        return worst

    force = task.force
    for _ in range(5):
        scaled = float(np.clip(force * ratio(force), force_min, task.force))
        if abs(scaled - force) <= 1e-3 * task.force:
            break
        force = scaled
    return force


def _line(g, footprint, a0, b0, start, end, step, push):
    """The leg on the surface from (a, b) ``start`` to ``end`` (m from the area's origin),
    points every ``step`` at most; None where they are less than a millimetre apart."""
    start, end = np.asarray(start, float), np.asarray(end, float)
    distance = np.linalg.norm(end - start)
    if distance < 1e-3:
        return None
    s = np.linspace(0.0, 1.0, int(np.ceil(distance / step)) + 1)
    points, normals = on_surface(g, footprint, a0, b0, start + np.outer(s, end - start))
    return points + push, normals
