"""The controller's own estimate of what the disc removed: Preston's law from what it
measures (the normal force, the tool's pose and motion from the encoders, the spindle
speed it commands) and the contact patch it predicts (``grinding.planning.surface_raster.patch`` on
the surface it has seen), never the ground truth (``grinding.plant.removal_map``, which
checks it).

Over a period dt the disc, spinning at omega about its axis x_T and moving at v, wears the
wall under each point r of its patch by k_p p(r) |omega x_T x r + v| dt (m); the patch's
points are spread onto the map's cells by area (``deposit``). ``below_target`` gives the
cells the re-passes must visit.
"""

from __future__ import annotations

import numpy as np

from grinding.planning.height_map import Grid


def deposit(grid: Grid, depth: np.ndarray, *, p_WT, R_WT, v_WT, omega: float, patch,
            preston_k: float, dt: float, cell: float = 0.002) -> None:
    """Adds to ``depth`` (the grid's shape, m) one period's removal: the disc's tcp at
    ``p_WT`` (m, W), its frame ``R_WT`` (x the axis), moving at ``v_WT`` (m/s),
    ``patch`` = (x, y, p) (``surface_raster.patch``: m along y_T, z_T; Pa) of cells of
    ``cell`` m. Each patch cell's volume goes to the map cell under its centre: the map's
    cell should be a whole number of patch cells (or many), else the count of patch cells
    per map cell alternates (2 mm into 5 mm: 2 or 3, a 40 % ripple)."""
    x, y, p = patch
    on = p > 0
    r_W = np.outer(x[on], R_WT[:, 1]) + np.outer(y[on], R_WT[:, 2])
    speed = np.linalg.norm(np.cross(omega * R_WT[:, 0], r_W) + v_WT, axis=1)
    volume = preston_k * p[on] * speed * dt * cell * cell  # m^3 from each patch cell
    a, b, _ = grid.coordinates(p_WT + r_W)
    i = np.floor(a / grid.cell).astype(int)
    j = np.floor(b / grid.cell).astype(int)
    inside = (i >= 0) & (i < grid.shape[0]) & (j >= 0) & (j < grid.shape[1])
    np.add.at(depth, (i[inside], j[inside]), volume[inside] / grid.cell**2)


def below_target(depth: np.ndarray, target: float, area_mask: np.ndarray) -> np.ndarray:
    """Mask of the area's cells whose estimated depth is short of ``target`` (m)."""
    return area_mask & (depth < target)


def area_coordinates(corner_W, u_W, v_W, cell: float, shape, area) -> tuple:
    """(a, b), m: the centre of each cell of a grid (``shape`` cells of ``cell`` m from
    ``corner_W`` along ``u_W``, ``v_W``) along and across ``area`` (``scenario.Area``) from
    its origin; the area is 0 <= a <= |along|, 0 <= b <= |across|."""
    i, j = np.meshgrid(np.arange(shape[0]) + 0.5, np.arange(shape[1]) + 0.5, indexing="ij")
    c = (np.asarray(corner_W, float) - np.asarray(area.origin, float))[None, None, :] \
        + cell * (i[..., None] * np.asarray(u_W, float) + j[..., None] * np.asarray(v_W, float))
    along, across = (np.asarray(e, float) for e in (area.along, area.across))
    return c @ (along / np.linalg.norm(along)), c @ (across / np.linalg.norm(across))


def cells_in_area(corner_W, u_W, v_W, cell: float, shape, area) -> np.ndarray:
    """Mask of the grid's cells (``area_coordinates``' arguments) whose centre lies in
    ``area``."""
    a, b = area_coordinates(corner_W, u_W, v_W, cell, shape, area)
    return ((a >= 0) & (a <= np.linalg.norm(area.along))
            & (b >= 0) & (b <= np.linalg.norm(area.across)))
