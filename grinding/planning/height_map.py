"""A surface as seen: heights over a task's area, each with its uncertainty.

The map is a grid of square cells on the area's plane (``task.area``: origin, along u,
across v, the normal n into the wall). A cell holds what the measurements that fell in it
say about the surface's height there, along n from the plane (m, positive into the wall),
in information form: I = sum 1 / sigma_k^2 and eta = sum h_k / sigma_k^2, so the height is
eta / I and its standard deviation 1 / sqrt(I) (NaN where nothing fell). Points come from
the radars' returns (range noise sigma) or from the disc's face in contact.

``footprint`` fits the plane (and the curvature) of the surface under a disc from the cells
under it, weighted by their information: what a flat disc pressed there can follow, and
what ``grinding.planning.surface_raster`` plans the disc's normal and the passes' spacing from.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np


@dc.dataclass(frozen=True)
class Grid:
    """Cells of ``cell`` m on the plane through ``origin_W`` spanned by ``u_W``, ``v_W``
    (unit, perpendicular; ``n_W`` = u x v or its opposite, into the wall): cell (i, j)
    spans [i, i + 1) x [j, j + 1) cells from ``corner_W`` (the grid's first corner)."""

    corner_W: np.ndarray
    u_W: np.ndarray
    v_W: np.ndarray
    n_W: np.ndarray
    cell: float
    shape: tuple[int, int]

    @classmethod
    def around(cls, area, n_W, cell: float, margin: float) -> "Grid":
        """The grid over ``area`` (``grinding.scenario.Area``) and ``margin`` m around it."""
        u = np.asarray(area.along, float) / np.linalg.norm(area.along)
        v = np.asarray(area.across, float) / np.linalg.norm(area.across)
        size = np.array([np.linalg.norm(area.along), np.linalg.norm(area.across)]) + 2 * margin
        corner = np.asarray(area.origin, float) - margin * (u + v)
        return cls(corner, u, v, np.asarray(n_W, float), cell,
                   tuple(int(k) for k in np.ceil(size / cell)))

    def coordinates(self, p_W) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(a, b, h) of points (k, 3) in W: along u and v from the corner, and the height
        along n, m."""
        d = np.atleast_2d(p_W) - self.corner_W
        return d @ self.u_W, d @ self.v_W, d @ self.n_W

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        """(a, b) of every cell's centre, m (shape x shape)."""
        i, j = np.meshgrid(np.arange(self.shape[0]) + 0.5, np.arange(self.shape[1]) + 0.5,
                           indexing="ij")
        return self.cell * i, self.cell * j

    def point(self, a, b, h) -> np.ndarray:
        """The point (m, W) at (a, b) on the grid, h along n."""
        return (self.corner_W + np.multiply.outer(a, self.u_W) + np.multiply.outer(b, self.v_W)
                + np.multiply.outer(h, self.n_W))


@dc.dataclass
class HeightMap:
    """The information I (1/m^2) and eta (1/m) of each cell of ``grid`` (arrays of its
    shape)."""

    grid: Grid
    information: np.ndarray
    eta: np.ndarray

    @classmethod
    def empty(cls, grid: Grid) -> "HeightMap":
        return cls(grid, np.zeros(grid.shape), np.zeros(grid.shape))

    def add(self, p_W, sigma) -> int:
        """Takes in points (k, 3, m in W) of the surface, each of standard deviation
        ``sigma`` (m, scalar or k) along n; points outside the grid are left out. Returns
        how many were taken in."""
        a, b, h = self.grid.coordinates(p_W)
        i, j = np.floor(a / self.grid.cell).astype(int), np.floor(b / self.grid.cell).astype(int)
        inside = (i >= 0) & (i < self.grid.shape[0]) & (j >= 0) & (j < self.grid.shape[1])
        w = np.broadcast_to(1.0 / np.square(sigma), h.shape)[inside]
        np.add.at(self.information, (i[inside], j[inside]), w)
        np.add.at(self.eta, (i[inside], j[inside]), w * h[inside])
        return int(np.count_nonzero(inside))

    def heights(self) -> np.ndarray:
        """m along n from the plane, NaN where nothing was seen."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.information > 0, self.eta / self.information, np.nan)

    def std(self) -> np.ndarray:
        """m, the heights' standard deviation, NaN where nothing was seen."""
        with np.errstate(divide="ignore"):
            return np.where(self.information > 0, 1.0 / np.sqrt(self.information), np.nan)

    def footprint(self, a: float, b: float, radius: float):
        """The surface under a disc of ``radius`` centred at (a, b) on the grid, from the
        cells seen whose centre lies under it, weighted by their information: a quadric
        h = c0 + c1 da + c2 db + (k_aa da^2 + 2 k_ab da db + k_bb db^2) / 2 fitted to
        them. Returns (height (m), unit normal into the wall (W), curvatures
        (k_aa, k_ab, k_bb) (1/m, positive where the surface bulges towards the arm: it
        recedes from the disc's plane away from the centre), the
        fraction of the footprint's cells seen), or None with fewer than six cells seen."""
        A, B = self.grid.centres()
        da, db = A - a, B - b
        under = (da**2 + db**2 <= radius**2)
        seen = under & (self.information > 0)
        if np.count_nonzero(seen) < 6:
            return None
        x, y, w = da[seen], db[seen], self.information[seen]
        X = np.c_[np.ones_like(x), x, y, 0.5 * x * x, x * y, 0.5 * y * y]
        sw = np.sqrt(w)
        c, *_ = np.linalg.lstsq(X * sw[:, None], self.heights()[seen] * sw, rcond=None)
        g = self.grid
        n = g.n_W - c[1] * g.u_W - c[2] * g.v_W  # h grows into the wall along n
        # A bulge towards the arm: the surface recedes (h grows) away from the centre.
        return (float(c[0]), n / np.linalg.norm(n), (c[3], c[4], c[5]),
                float(np.count_nonzero(seen) / np.count_nonzero(under)))
