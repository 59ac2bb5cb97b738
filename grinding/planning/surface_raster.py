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

import dataclasses as dc

import numpy as np

from grinding.planning import raster
from grinding.planning.height_map import REACH, HeightMap, quadric_terms, weighted_fit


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
    # The load k cell^2 sum max(0, delta - q_i) is piecewise linear in the sink delta: with
    # the m nearest cells in contact (q sorted) delta = (F / (k cell^2) + sum_{i<m} q_i) / m,
    # the smallest m for which that delta does not reach the next cell's q_m.
    ordered = np.sort(q)
    m = np.arange(1, len(q) + 1)
    sinks = (force / (stiffness * cell * cell) + np.cumsum(ordered)) / m
    fits = sinks <= np.r_[ordered[1:], np.inf]
    delta = sinks[np.argmax(fits)]
    return x, y, stiffness * np.maximum(0.0, delta - q)


def across(x, y, p, *, omega: float, feed: float, preston_k: float, cell: float = 0.002):
    """(y_bins (m), depth (m)): one pass's Preston depth across it, d(y) above."""
    edges = np.arange(y.min() - cell / 2, y.max() + cell, cell)
    rate = preston_k * p * omega * np.hypot(x, y)  # m/s at each cell of the disc
    depth, _ = np.histogram(y, edges, weights=rate * cell / feed)
    return 0.5 * (edges[1:] + edges[:-1]), depth


def spacing(y, depth, target: float, coverage: float = 1.0, cell: float = 0.002) -> float:
    """m: the largest spacing s (in steps of ``cell``, from the smallest up) at which the
    depths of passes s apart (``across``'s profile, summed over every pass that reaches)
    reach ``target`` over at least the share ``coverage`` of the width between two
    passes (1: everywhere; sampled at a quarter of ``cell``)."""
    reach = np.max(np.abs(y))
    best = 0.0
    for s in np.arange(cell, 2 * reach + cell, cell):
        between = np.arange(0.0, s, cell / 4)
        k = np.arange(-int(np.ceil(reach / s)) - 1, int(np.ceil(reach / s)) + 2)
        total = np.sum(np.interp(between[None, :] - s * k[:, None], y, depth,
                                 left=0.0, right=0.0), axis=0)
        if np.mean(total >= target) < coverage:
            break
        best = s
    return best


def edge_depth(overhang: float, *, force: float, radius: float, omega: float, feed: float,
               preston_k: float) -> float:
    """m: Preston's depth (as ``across``) on the line of a straight outside edge that a pass
    along it leaves when the flat disc hangs ``overhang`` (m, in [0, radius)) over it, the
    force spread evenly over the part still on the wall (a flat pad on a flat face). With
    a = R - overhang the disc's centre behind the edge and c = sqrt(R^2 - a^2) the half
    chord on it: d = k_p p omega / v * (c R + a^2 ln((c + R) / a)) (the integral of
    sqrt(x^2 + a^2) over the chord), p = F / (pi R^2 - R^2 acos(a / R) + a c)."""
    a = radius - overhang
    c = np.sqrt(radius**2 - a * a)
    supported = np.pi * radius**2 - radius**2 * np.arccos(a / radius) + a * c
    chord = c * radius + a * a * np.log((c + radius) / a)
    return preston_k * force / supported * omega / feed * chord


def deepest_offset(radius: float) -> float:
    """m: where beside its centre line one pass of a flat disc of ``radius``, pressed
    evenly on a flat wall, cuts deepest: the chord at a from the centre gets
    c R + a^2 ln((c + R) / a) (``edge_depth``'s integral, c = sqrt(R^2 - a^2)), whose
    derivative vanishes where ln((c + R) / a) = R / c: a = 0.552 R (bisected to 1e-9 R)."""
    lo, hi = 1e-6 * radius, radius * (1.0 - 1e-6)
    while hi - lo > 1e-9 * radius:  # ln((c + R) / a) - R / c falls through zero once
        a = 0.5 * (lo + hi)
        c = np.sqrt(radius**2 - a * a)
        lo, hi = (a, hi) if np.log((c + radius) / a) > radius / c else (lo, a)
    return 0.5 * (lo + hi)


def edge_overhang(target: float, **process) -> float:
    """m: the least overhang past a straight outside edge at which a pass along it removes
    ``target`` (m) on the edge's line (``edge_depth``, ``process`` its keywords), within
    0.1 mm; at most half the disc's radius (the force's centre then 15 mm behind the
    disc's, the wrist still holding it flat). With the disc's rim on the edge that line
    gets nothing; on the flat wall the 1 mm target asks 16 mm."""
    radius = process["radius"]
    lo, hi = 0.0, radius / 2
    if edge_depth(hi, **process) <= target:
        return hi
    while hi - lo > 1e-4:  # the depth grows with the overhang: bisect
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if edge_depth(mid, **process) < target else (lo, mid)
    return hi


@dc.dataclass(frozen=True)
class SurfacePlan:
    """The plan made on the map, as the trajectory runs it: ``legs``, each a polyline of
    targets (k x 3, m in W, k >= 2) with the disc's unit normal at each (k x 3, W), run one
    after the other, each from rest to rest along its polyline (the trajectory source
    interpolates the targets' offsets from the leg's chord along ``offset_W``, the map's
    normal); the first is the approach from stand-off, then the passes and the
    step-overs between them. No legs: not made yet. ``round``: 0 the raster, k the k-th
    round of re-passes (``grinding.planning.repass``), run after the rounds before it;
    ``final``: no round follows (False: the trajectory waits at the legs' end for the
    next). ``within``: (lo, hi), m across the area from its origin, where a pass's centre
    line may lie (the disc kept on the wall seen, ``plan``); ``span``: (first, last), m
    along it, where a pass may run (short of a rise past the area's ends). ``force`` (N):
    the force the legs are run at (at most the task's: ``ForceSchedule``); None: the
    task's (the raster)."""

    legs: tuple = ()
    offset_W: np.ndarray = dc.field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    round: int = 0
    final: bool = True
    within: tuple = (-np.inf, np.inf)
    span: tuple = (-np.inf, np.inf)
    force: float | None = None

    def __deepcopy__(self, memo):
        return self  # not changed once made: a context's copy may share it


def pass_offsets_on_map(footprints, lo: float, hi: float, widest: float) -> np.ndarray:
    """m across the area: passes evenly spread from ``lo`` to ``hi``, as far apart as the
    narrowest spacing any of their points asks (``footprints(b)``: the spacings, m, of the
    points of a pass at b; 0 where none reaches the target: left to the re-passes), at most
    ``widest``; one pass halfway where hi <= lo."""
    if hi <= lo:
        return np.array([0.5 * (lo + hi)])
    s = widest
    for _ in range(5):  # closer passes see other points: until they ask no closer
        offsets = lo + raster.pass_offsets(hi - lo, s)
        asked = [w for b in offsets for w in footprints(b) if w > 0]
        if not asked or min(asked) >= s - 1e-9:
            return offsets
        s = min(asked)
    return lo + raster.pass_offsets(hi - lo, s)


def wall_end(height_map: HeightMap, footprint, a0: float, b0: float, along, b: float,
             outward: float, radius: float, reach: float = REACH) -> float:
    """m: how far beyond the pass at ``b`` (m across the area from its origin, at (``a0``,
    ``b0``) on the grid), towards ``outward`` (+1: growing b, -1), the wall the disc can
    press ends, assumed straight along the pass: halfway between the farthest cell seen on
    the face under the disc at any of the pass's points ``along`` (m) and the nearest
    beyond it, seen more than ``reach`` behind that face (a window's frame past its
    reveal) or crossed by beams that returned nothing (past a column's edge); inf where no
    cell under the disc lies beyond. The fit at each point is ``footprint``'s."""
    g = height_map.grid
    heights = height_map.heights()
    A, B = height_map.places()
    seen = np.isfinite(heights)
    missed = ~seen & (height_map.misses > 0)
    on_face, behind = [], []
    for a in along:
        fit = footprint(a, b)
        if fit is None:
            continue
        h0, n, (k_aa, k_ab, k_bb), _ = fit
        slope = _slope(g, n)
        da, db = A - (a0 + a), B - (b0 + b)
        disc = da**2 + db**2 <= radius**2
        behind.append(outward * db[disc & missed])
        under = seen & disc
        da, db = da[under], db[under]
        face = (h0 + slope[0] * da + slope[1] * db
                + 0.5 * (k_aa * da * da + 2 * k_ab * da * db + k_bb * db * db))
        out = outward * db
        far = heights[under] - face > reach
        on_face.append(out[~far])
        behind.append(out[far])
    behind = np.concatenate(behind or [[]])
    return _halfway(on_face, behind[behind >= 0.0], none_on_face=None)


def _halfway(on_face, beyond, none_on_face) -> float:
    """m: halfway between the farthest of ``on_face`` (arrays of distances, m) short of the
    nearest of ``beyond`` and that nearest; inf with nothing beyond. With no face cell short
    of it: halfway to ``none_on_face`` (m), or the nearest itself (None)."""
    if not beyond.size:
        return np.inf
    nearest = beyond.min()
    on_face = np.concatenate(on_face)
    on_face = on_face[on_face < nearest]
    far = on_face.max() if on_face.size else (nearest if none_on_face is None
                                               else none_on_face)
    return 0.5 * (nearest + far)


SIGMAS = 5.0
"""How many of a cell's height standard deviations the map's noise may put it off the
surface: a rise is what stands further out."""


def area_surface(height_map: HeightMap, a0: float, b0: float, length: float,
                 width: float) -> tuple:
    """(curvatures (k_aa, k_ab, k_bb), 1/m; relief, m): one quadric fitted to the cells seen
    inside the area (at (``a0``, ``b0``) on the grid, ``length`` along and ``width``
    across, weighted by their information, as ``HeightMap.footprint``'s), and the area's
    own relief about it beyond the map's noise: the highest cell in front of it less
    ``SIGMAS`` of its standard deviation, plus the deepest behind it less as many (0 on a
    plane or a dome, on a wavy wall its crests and troughs). With fewer than six cells
    seen: no curvature, an infinite relief."""
    A, B = height_map.places()
    heights = height_map.heights()
    a, b = A - a0, B - b0
    inside = np.isfinite(heights) & (a >= 0) & (a <= length) & (b >= 0) & (b <= width)
    if np.count_nonzero(inside) < 6:
        return (0.0, 0.0, 0.0), np.inf
    x, y, h = a[inside], b[inside], heights[inside]
    X = quadric_terms(x, y)
    c = weighted_fit(X, h, height_map.information[inside])
    residual = h - X @ c
    noise = SIGMAS * height_map.std()[inside]
    return tuple(c[3:]), max(0.0, float(np.max(residual - noise) - np.min(residual + noise)))


def wall_rise(height_map: HeightMap, a0: float, b0: float, line, outward, radius: float,
              curvature, relief: float, reach: float = REACH) -> float:
    """m: how far beyond a line of the disc's centres (``line``: (a, b) pairs, m along and
    across the area from its origin, at (``a0``, ``b0``) on the grid), towards ``outward``
    (a unit (along, across) direction), the wall rises towards the arm (the fillet and side
    wall of an inside corner, a pipe's bedding), assumed straight along the line: halfway
    between the farthest cell of a disc's outer half that stands within an allowance of
    the surface its inner half sees and the nearest beyond it that stands further in
    front; inf where those cells are fewer than a disc's radius of the line holds (a wall
    rising along it shows in a cell every cell's width: the inside corner's fillet in 47-71
    cells of 10 mm; a few cells off are the map's noise). A disc whose rim reaches such a
    cell lands and bears on it instead of the face, and cuts into it.

    The surface the inner half sees: a plane fitted to that half with the area's
    ``curvature`` (k_aa, k_ab, k_bb, 1/m: ``area_surface``'s) added, extrapolated (the
    curvature fitted to the half disc alone amplifies the map's noise tenfold at the rim).
    The allowance: the area's ``relief`` (m) twice, once for the surface's own departures
    from its quadric, once for what a plane fitted to half a disc of it carries over the
    disc's radius (on the wavy wall a relief of 9.5 mm, such a plane 6-11 mm off at the
    rim), and ``SIGMAS`` of the cell's standard deviation. The inner halves must hold no
    rise of their own (a line's discs stay clear of a rise beside it). Cells more than
    ``reach`` behind the nearest (a window's frame: ``wall_end``'s) are left out."""
    heights = height_map.heights()
    allowances = 2.0 * relief + SIGMAS * height_map.std()
    A, B = height_map.places()
    seen = np.isfinite(heights)
    on_face, rising, risen = [], [], set()
    for a, b in line:
        da, db = A - (a0 + a), B - (b0 + b)
        disc = seen & (da**2 + db**2 <= (radius + height_map.grid.cell / 2) ** 2)
        h, w, allowance = heights[disc], height_map.information[disc], allowances[disc]
        out = (outward[0] * da + outward[1] * db)[disc]
        inner = out <= 0.0
        if np.count_nonzero(inner) < 6:
            continue
        inner &= h <= np.percentile(h[inner], 10) + reach  # not a frame behind
        surface = quadric_terms(da[disc], db[disc])
        curved = surface[:, 3:] @ np.asarray(curvature)
        plane = weighted_fit(surface[inner, :3], h[inner] - curved[inner], w[inner])
        front = surface[:, :3] @ plane + curved - h  # m, towards the arm
        outer = out > 0.0
        up = outer & (front > allowance)
        on_face.append(out[outer & ~up & (front >= -reach)])
        rising.append(out[up])
        risen.update(np.flatnonzero(disc)[up].tolist())
    if len(risen) * height_map.grid.cell < radius:
        return np.inf
    return _halfway(on_face, np.concatenate(rising), none_on_face=0.0)


def kept_off_rises(height_map: HeightMap, origin, task, *, radius: float, deepest: float,
                   step: float) -> tuple:
    """(along, (lo, hi), span): the passes' points along the area (m, every ``step`` from
    ``task.overlap`` before it to as far past it), the band across it where their centres
    may lie and the span along it where they may run (m from the area's origin, at
    ``origin`` on the grid), with the disc kept off where the wall rises out of the area's
    own relief (``area_surface``, ``wall_rise``: the rim would land and bear on it): the
    passes end short of a rise past the area's ends; the outermost move in from one beside
    the area, to ``deepest`` (m) from its edge or further if the rise asks (the one pass
    that cuts the edge's line then lies where one pass cuts deepest beside its centre
    line)."""
    a0, b0 = origin
    length, width = np.linalg.norm(task.area.along), np.linalg.norm(task.area.across)
    curvature, relief = area_surface(height_map, a0, b0, length, width)

    def rise(points, outward):
        return wall_rise(height_map, a0, b0, points, outward, radius, curvature, relief)

    def beside(along):
        lo = -rise([(a, 0.0) for a in along], (0.0, -1.0)) + radius
        hi = width + rise([(a, width) for a in along], (0.0, 1.0)) - radius
        return (max(lo, deepest) if lo > 0.0 else 0.0,
                min(hi, width - deepest) if hi < width else width)

    along = np.arange(-task.overlap, length + task.overlap + step / 2, step)
    clear = beside(along)
    ends_line = np.arange(clear[0], clear[1] + step / 2, step)
    span = (-min(task.overlap, rise([(0.0, b) for b in ends_line], (-1.0, 0.0)) - radius),
            length + min(task.overlap,
                         rise([(length, b) for b in ends_line], (1.0, 0.0)) - radius))
    if span[0] > along[0] + 1e-9 or span[1] < along[-1] - 1e-9:  # cut short by a rise
        along = np.unique(np.r_[span[0], along[(along > span[0]) & (along < span[1])],
                                span[1]])
        clear = beside(along)  # a disc by the rise past an end may have seen it beside
    return along, clear, span


def plan(height_map: HeightMap, task, *, radius: float, stiffness: float, omega: float,
         preston_k: float, radar_uv, stand_off: float, overhang: float = 0.0,
         step: float = 0.02) -> SurfacePlan:
    """The passes over ``task.area`` on the map, as a ``SurfacePlan``: every ``step`` along
    u from ``task.overlap`` before the area to as far past it, the tcp on the surface under
    the disc (the footprint's height) pushed ``task.approach_depth`` into it along the map's
    normal, the disc's normal from the footprint where it spans the disc; passes spread
    evenly from edge to edge (``pass_offsets_on_map``: the spacing the predicted patch asks
    for ``task.coverage_target`` of the area at ``task.target_depth``, ``spacing``, where
    the map saw the disc's whole footprint, ``HeightMap.footprint``'s eight sectors), the
    outermost moved in where the wall ends beside them (``wall_end``) so that the disc
    hangs at most ``overhang`` (m, ``edge_overhang``) over its end, and where it rises
    beside them out of the area's relief (``area_surface``, ``wall_rise``) so that the
    rim stops short of the rise (past the area's ends the passes end short of it), run as a
    boustrophedon with the step-overs on the surface between them; the approach from
    ``stand_off`` (m) along the first point's normal, at the corner of the raster where at
    least three radars (``radar_uv``, k x 2, m along and across from the tcp) see the
    surface near the disc (``sees_wall``; none past the wall's end); at the first corner
    if none does. A point where the map saw too little keeps the previous point's height
    and normal. ``within`` and ``span`` of the plan: where the passes' centre lines may
    lie and run."""
    g = height_map.grid
    o = np.asarray(task.area.origin, float) - g.corner_W
    a0, b0 = o @ g.u_W, o @ g.v_W
    length, width = np.linalg.norm(task.area.along), np.linalg.norm(task.area.across)
    # A pass moved in from the area's edge by a rise is the only one to cut that edge's
    # line: it lies where one pass cuts deepest beside its centre line (0.552 R on the
    # flat wall: the spin cuts fastest near the rim), or further in if the rise asks.
    along, clear, span = kept_off_rises(height_map, (a0, b0), task, radius=radius,
                                        deepest=deepest_offset(radius), step=step)
    footprint = footprints(height_map, a0, b0, radius)

    def asked(b):
        out = []
        for a in along:
            seen = footprint(a, b)
            if seen is not None and seen[3] == 1.0:
                x, y, p = patch(seen[2], task.force, stiffness, radius)
                out.append(spacing(*across(x, y, p, omega=omega, feed=task.v_max,
                                           preston_k=preston_k), task.target_depth,
                                   task.coverage_target))
        return out

    # m across: where the wall ends beside the area (inf: not near it)
    wall_ends = (-wall_end(height_map, footprint, a0, b0, along, 0.0, -1.0, radius),
                 width + wall_end(height_map, footprint, a0, b0, along, width, 1.0, radius))
    keep_on = radius - overhang  # m: the nearest the centre comes to the wall's end
    lo = max(clear[0], wall_ends[0] + keep_on)
    hi = min(clear[1], wall_ends[1] - keep_on)
    offsets = pass_offsets_on_map(asked, lo, hi, task.pass_spacing)
    corner = _approach_corner(height_map, footprint, (a0, b0), along, offsets, radar_uv,
                              radius, wall_ends)
    bs = offsets if corner[1] == 0 else offsets[::-1]
    ends = along if corner[0] == 0 else along[::-1]
    lines = [on_surface(g, footprint, a0, b0,
                        [(a, b) for a in (ends if k % 2 == 0 else ends[::-1])])
             for k, b in enumerate(bs)]
    push = task.approach_depth * g.n_W
    legs = []
    first, n_first = lines[0][0][0], lines[0][1][0]
    legs.append((np.array([first - stand_off * n_first, first + push]),
                 np.array([n_first, n_first])))
    for k, (points, normals) in enumerate(lines):
        if k > 0:
            a_turn = ends[-1] if k % 2 == 1 else ends[0]
            across_b = np.arange(bs[k - 1], bs[k], np.sign(bs[k] - bs[k - 1]) * step)
            turn = on_surface(g, footprint, a0, b0,
                              [(a_turn, b) for b in np.r_[across_b, bs[k]]])
            legs.append((turn[0] + push, turn[1]))
        legs.append((points + push, normals))
    return SurfacePlan(tuple(legs), g.n_W.copy(), within=(lo, hi), span=span)


def footprints(height_map: HeightMap, a0: float, b0: float, radius: float):
    """``footprint(a, b)``: ``HeightMap.footprint`` of a disc of ``radius`` at (a, b) m
    from the area's origin (at (``a0``, ``b0``) on the grid), each fitted once."""
    cache = {}

    def footprint(a, b):
        key = (round(a, 9), round(b, 9))
        if key not in cache:
            cache[key] = height_map.footprint(a0 + a, b0 + b, radius)
        return cache[key]

    return footprint


def on_surface(g, footprint, a0, b0, ab):
    """(points (k, 3), normals (k, 3)): the footprints' heights and normals at the points
    ``ab`` ((a, b) pairs, m from the area's origin), in order; where the map saw too
    little, the previous point's (the first: on the plane, the map's normal). The normal
    only from a footprint that spans the disc: a disc over an edge stands on the face
    behind it, and the fit's slope at its centre is the edge's round."""
    h, n = 0.0, g.n_W
    points, normals = [], []
    for a, b in ab:
        seen = footprint(a, b)
        if seen is not None:
            h, n = seen[0], seen[1] if seen[3] == 1.0 else n
        points.append(g.point(a0 + a, b0 + b, h))
        normals.append(n)
    return np.array(points), np.array(normals)


def sees_wall(height_map: HeightMap, fit, a: float, b: float, radar_uv, radius: float,
              reach: float = REACH) -> int:
    """How many of the radars (``radar_uv``, k x 2, m from the tcp at (a, b) on the grid)
    look at the surface: a cell the map saw within ``radius`` / 3 of the radar's spot
    (half the scan's gap between lines, ``grinding.planning.scan``) within ``reach`` (m) of
    the surface ``fit`` (the footprint's height and normal at (a, b)) extends to there."""
    g = height_map.grid
    h0, n = fit[0], fit[1]
    slope = _slope(g, n)
    heights = height_map.heights()
    A, B = g.centres()
    count = 0
    for du, dv in np.asarray(radar_uv, float):
        near = ((A - a - du) ** 2 + (B - b - dv) ** 2 <= (radius / 3) ** 2) & np.isfinite(heights)
        expected = h0 + slope[0] * (A[near] - a) + slope[1] * (B[near] - b)
        count += bool(np.any(np.abs(heights[near] - expected) <= reach))
    return count


def _slope(g, n) -> np.ndarray:
    """(dh/da, dh/db): the slope of the surface whose unit normal into the wall is ``n``
    (W), along the grid ``g``'s u and v."""
    return -np.array([n @ g.u_W, n @ g.v_W]) / (n @ g.n_W)


def _approach_corner(height_map, footprint, origin, along, offsets, radar_uv, radius,
                     ends=(-np.inf, np.inf)):
    """(which end along: 0 first, 1 last; which edge across: 0 first, 1 last) of the
    raster's first point: the first corner where three radars see the wall (a radar whose
    spot lies past the wall's ``ends``, m across the area, sees none)."""
    a0, b0 = origin
    uv = np.asarray(radar_uv, float)
    for corner in ((0, 0), (1, 0), (0, 1), (1, 1)):
        a, b = along[-corner[0]], offsets[-corner[1]]
        fit = footprint(a, b)
        on = uv[(b + uv[:, 1] >= ends[0]) & (b + uv[:, 1] <= ends[1])]
        if fit is not None and sees_wall(height_map, fit, a0 + a, b0 + b, on, radius) >= 3:
            return corner
    return (0, 0)
