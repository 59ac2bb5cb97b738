"""The area planner on a surface as seen (``grinding.planning.height_map.HeightMap``): passes
whose spacing comes from the contact patch the disc will have there, and the disc's normal
from the surface under it.

The patch: a flat disc of ``radius`` on a pad of pressure stiffness k (Pa per m of sink)
pressed with F on a surface of curvatures kappa (under the disc, from the map's
``footprint``) carries p(x, y) = k max(0, delta - q(x, y)), q = (k_uu x^2 + 2 k_uv x y +
k_vv y^2) / 2, with the sink delta such that the integral of p over the disc is F
(``patch``): on a flat wall p = F / (pi R^2) over the whole disc; on a convex dome of
radius R_s a patch of radius (4 R_s F / (pi k))^(1/4); on a concave one the rim presses
hardest.

The spacing: a pass along u at feed v removes, at y across it, Preston's depth
d(y) = k_p / v * integral p(x, y) omega sqrt(x^2 + y^2) dx (the disc's spin dominates the
feed: ``grinding.plant.removal_map.preston_coefficient``); the passes lie at most the
spacing s apart for which the sum of neighbouring passes' d reaches the target depth
everywhere between them (``spacing``). A patch that shrinks (a convex wall) narrows the
passes. On the flat wall one pass removes 3 d / pi = 0.955 d under its centre line and
1.14 d at R / 2 beside it (d eq. 24's depth of cut): passes R apart leave 0.955 d on the
area's edge lines, which is why the target needs them closer.
"""

from __future__ import annotations

import numpy as np

from grinding.planning.height_map import HeightMap


def patch(kappa, force: float, stiffness: float, radius: float, cell: float = 0.002):
    """(x, y, p): cell centres (m) over the disc and the pressure there (Pa), for the
    curvatures ``kappa`` = (k_uu, k_uv, k_vv) (1/m, positive convex), ``force`` (N) and the
    pad's ``stiffness`` (Pa/m)."""
    s = np.arange(-radius + cell / 2, radius, cell)
    X, Y = np.meshgrid(s, s, indexing="ij")
    on = X**2 + Y**2 <= radius**2
    x, y = X[on], Y[on]
    k_uu, k_uv, k_vv = kappa
    q = 0.5 * (k_uu * x * x + 2 * k_uv * x * y + k_vv * y * y)
    area = cell * cell

    def load(delta):
        return stiffness * np.sum(np.maximum(0.0, delta - q)) * area

    lo, hi = q.min(), q.min() + 1.0  # a metre of sink carries far more than any force
    for _ in range(100):  # the load grows with the sink: bisect
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if load(mid) < force else (lo, mid)
    return x, y, stiffness * np.maximum(0.0, 0.5 * (lo + hi) - q)


def across(x, y, p, *, omega: float, feed: float, preston_k: float, cell: float = 0.002):
    """(y_bins (m), depth (m)): one pass's Preston depth across it, d(y) above."""
    edges = np.arange(y.min() - cell / 2, y.max() + cell, cell)
    rate = preston_k * p * omega * np.hypot(x, y)  # m/s at each cell of the disc
    depth, _ = np.histogram(y, edges, weights=rate * cell / feed)
    return 0.5 * (edges[1:] + edges[:-1]), depth


def spacing(y, depth, target: float, cell: float = 0.002) -> float:
    """m: the largest spacing s (in steps of ``cell``, from the smallest up) at which the
    depths of passes s apart (``across``'s profile, summed over every pass that reaches)
    reach ``target`` everywhere between two passes."""
    reach = np.max(np.abs(y))
    best = 0.0
    for s in np.arange(cell, 2 * reach + cell, cell):
        between = np.arange(0.0, s + cell / 2, cell)
        k = np.arange(-int(np.ceil(reach / s)) - 1, int(np.ceil(reach / s)) + 2)
        total = np.sum(np.interp(between[None, :] - s * k[:, None], y, depth,
                                 left=0.0, right=0.0), axis=0)
        if np.min(total) < target:
            break
        best = s
    return best


def plan(height_map: HeightMap, task, *, radius: float, stiffness: float, omega: float,
         preston_k: float, step: float = 0.02):
    """The passes over ``task.area`` on the map: a list of (points (k, 3), normals (k, 3)),
    m and unit vectors in W, the tcp on the surface under the disc and the disc's normal
    there, every ``step`` along u from ``task.overlap`` before the area to as far past
    it, in the order run (a boustrophedon). The first pass runs on the area's edge b = 0;
    each next one the spacing (``spacing``) of the worst point of the pass before it
    further, at most ``task.pass_spacing`` (also where no spacing reaches the target: the
    re-passes of the closed-loop coverage take it), until one runs on the far edge. A point where
    the map saw too little keeps the previous point's height and normal."""
    g = height_map.grid
    u, v = g.u_W, g.v_W
    o = np.asarray(task.area.origin, float) - g.corner_W
    a0, b0 = o @ u, o @ v
    length, width = np.linalg.norm(task.area.along), np.linalg.norm(task.area.across)
    along = np.arange(-task.overlap, length + task.overlap + step / 2, step)
    passes, b = [], 0.0
    while True:
        points, normals, widths = [], [], []
        h, n = 0.0, g.n_W
        for a in along:
            seen = height_map.footprint(a0 + a, b0 + b, radius)
            if seen is not None:
                h, n, kappa, _ = seen
                x, y, p = patch(kappa, task.force, stiffness, radius)
                widths.append(spacing(*across(x, y, p, omega=omega, feed=task.v_max,
                                              preston_k=preston_k), task.target_depth))
            points.append(g.point(a0 + a, b0 + b, h))
            normals.append(n)
        order = slice(None) if len(passes) % 2 == 0 else slice(None, None, -1)
        passes.append((np.array(points)[order], np.array(normals)[order]))
        if b >= width - 1e-9:
            return passes
        s = min(widths, default=0.0) or task.pass_spacing  # 0: left to the re-passes
        b = min(width, b + min(s, task.pass_spacing))
