"""The controller's removal estimate: Preston's law over the predicted patch, by hand."""

import numpy as np
import pytest

from grinding.planning.coverage import area_coordinates, below_target, cells_in_area, deposit
from grinding.planning.height_map import Grid
from grinding.scenario import Area
from grinding.planning.surface_raster import patch

R, F, K = 0.09, 90.0, 8e6
AREA = Area(origin=[1.5, -0.15, 1.32], along=[0.0, 0.3, 0.0], across=[0.0, 0.0, -0.18])
R_WT = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])  # axis along +x_W


def grid(cell=0.005):
    return Grid.around(AREA, [1.0, 0.0, 0.0], cell, margin=0.1)


def test_a_disc_spinning_in_place_wears_k_p_p_omega_r_per_second():
    g = grid()
    depth = np.zeros(g.shape)
    centre = g.point(0.2, 0.2, 0.0)
    omega, k_p, T = 600.0, 1e-12, 0.5
    disc = patch((0.0, 0.0, 0.0), F, K, R, cell=0.001)  # five patch cells a map cell
    for _ in range(50):
        deposit(g, depth, p_WT=centre, R_WT=R_WT, v_WT=np.zeros(3), omega=omega,
                patch=disc, preston_k=k_p, dt=T / 50, cell=0.001)
    A, B = g.centres()
    r = np.hypot(A - 0.2, B - 0.2)
    ring = (r > 0.03) & (r < 0.08)
    # Uniform pressure F / (pi R^2): depth k_p p omega r T at radius r (a 5 mm cell's
    # mean of omega r: within 2 % on the ring 30-80 mm).
    expected = k_p * F / (np.pi * R**2) * omega * r[ring] * T
    np.testing.assert_allclose(depth[ring], expected, rtol=0.02)
    # The volume is Preston's over the disc: k_p p omega (2/3 pi R^3) T.
    volume = np.sum(depth) * g.cell**2
    assert volume == pytest.approx(k_p * F / (np.pi * R**2) * omega * 2 / 3 * np.pi * R**3 * T,
                                   rel=0.01)


def test_cells_below_target_are_those_of_the_area_short_of_it():
    depth = np.array([[0.5e-3, 1.2e-3], [0.9e-3, 2e-3]])
    area = np.array([[True, True], [False, True]])
    np.testing.assert_array_equal(below_target(depth, 1e-3, area),
                                  [[True, False], [False, False]])


def test_the_area_s_cells_on_a_grid_round_it():
    # 0.3 x 0.18 m in 10 mm cells, a 0.2 m margin round the area: the centres 5 mm in from
    # the area's edges, 30 x 18 of them; the first inside at a = b = 5 mm.
    g = Grid.around(AREA, [1.0, 0.0, 0.0], 0.01, margin=0.2)
    args = (g.corner_W, g.u_W, g.v_W, g.cell, g.shape, AREA)
    assert cells_in_area(*args).sum() == 30 * 18
    a, b = area_coordinates(*args)
    assert a[20, 20] == pytest.approx(0.005) and b[20, 20] == pytest.approx(0.005)
    # A grid turned in the area's plane (u along the area's across): the same cells.
    turned = (g.corner_W, g.v_W, g.u_W, g.cell, g.shape[::-1], AREA)
    assert cells_in_area(*turned).sum() == 30 * 18
