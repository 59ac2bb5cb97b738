"""HeightMap: heights with their uncertainty over an area, and the surface under a disc."""

import numpy as np
import pytest

from grinding.planning.height_map import Grid, HeightMap
from grinding.scenario import Area

AREA = Area(origin=[1.5, -0.15, 1.32], along=[0.0, 0.3, 0.0], across=[0.0, 0.0, -0.18])
N = np.array([1.0, 0.0, 0.0])  # into the wall


def grid(cell=0.01):
    return Grid.around(AREA, N, cell, margin=0.1)


def test_points_average_in_their_cell_weighted_by_their_noise():
    m = HeightMap.empty(grid())
    # Two points in the cell at the area's origin: 2 mm (sigma 1 mm) and 5 mm (sigma 2 mm)
    # into the wall: the height (2/1 + 5/4) / (1/1 + 1/4) = 2.6 mm, sd 1/sqrt(1.25) mm.
    p = np.array([[1.502, -0.149, 1.319], [1.505, -0.149, 1.319]])
    assert m.add(p, np.array([1e-3, 2e-3])) == 2
    assert m.add([[1.5, 5.0, 1.3]], 1e-3) == 0  # off the grid: left out
    i, j = 10, 10  # the margin, 0.1 m, in 1 cm cells
    assert m.heights()[i, j] == pytest.approx(2.6e-3)
    assert m.std()[i, j] == pytest.approx(1e-3 / np.sqrt(1.25))
    assert np.isnan(m.heights()[0, 0]) and np.count_nonzero(m.information) == 1


def test_the_footprint_of_a_tilted_plane_and_of_a_dome():
    g = grid(0.005)
    A, B = g.centres()
    for surface, normal, curvature in (
            # h = 0.1 a: the normal turns from n by atan(0.1) towards -u.
            (0.1 * A, (N - 0.1 * g.u_W) / np.sqrt(1.01), (0.0, 0.0, 0.0)),
            # A dome of radius 1.5 m about (0.25, 0.19), convex towards the arm.
            (((A - 0.25) ** 2 + (B - 0.19) ** 2) / 3.0, N, (1 / 1.5, 0.0, 1 / 1.5))):
        m = HeightMap.empty(g)
        m.add(g.point(A.ravel(), B.ravel(), surface.ravel()), 1e-4)
        h, n, kappa, seen = m.footprint(0.25, 0.19, 0.09)
        np.testing.assert_allclose(n, normal, atol=1e-9)
        np.testing.assert_allclose(kappa, curvature, atol=1e-9)
        assert seen == 1.0
    assert HeightMap.empty(g).footprint(0.25, 0.19, 0.09) is None  # nothing seen
