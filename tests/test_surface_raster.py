"""The planner on a height map: the patch a disc will have, the passes' spacing from it,
and the passes on the surface with the disc's normal from it."""

import numpy as np
import pytest

from grinding.planning.height_map import Grid, HeightMap
from grinding.scenario import Area, Task
from grinding.planning.surface_raster import across, patch, plan, spacing

R, F, K = 0.09, 90.0, 8e6  # the disc's radius (m), the force (N), the pad (Pa/m)


def test_the_patch_on_a_flat_wall_and_on_a_dome():
    x, y, p = patch((0.0, 0.0, 0.0), F, K, R)
    np.testing.assert_allclose(p, F / (np.sum(p > 0) * 0.002**2))  # uniform, F / area
    # A dome of radius 1.5 m: p = k (delta - r^2 / (2 R_s)), F = pi k a^4 / (4 R_s).
    x, y, p = patch((1 / 1.5, 0.0, 1 / 1.5), F, K, R)
    a = (4 * 1.5 * F / (np.pi * K)) ** 0.25  # 68.1 mm
    assert np.hypot(x, y)[p > 0].max() == pytest.approx(a, abs=0.002)
    assert np.sum(p) * 0.002**2 == pytest.approx(F, rel=1e-6)


def test_one_pass_removes_3d_over_pi_under_its_centre():
    # k_p p = 3 v d / (pi omega R^2) (preston_coefficient's calibration: MRR = v d 2R), so
    # the centre line gets k_p p omega R^2 / v = 3 d / pi; the profile integrates to d 2R.
    omega, v, d = 600.0, 0.1, 1e-3
    x, y, p = patch((0.0, 0.0, 0.0), F, K, R)
    k_p = 3 * v * d / (np.pi * omega * R**2) / p[0]
    yb, depth = across(x, y, p, omega=omega, feed=v, preston_k=k_p)
    assert np.interp(0.0, yb, depth) == pytest.approx(3 * d / np.pi, rel=0.02)
    assert np.sum(depth) * 0.002 == pytest.approx(2 * R * d, rel=0.02)


def test_spacing_is_the_widest_at_which_neighbours_reach_the_target():
    # A triangle profile 2 mm deep at its centre, 100 mm wide: between two passes s apart
    # (50 <= s < 100 mm) the two sum to 2 (1 - y / 50) + 2 (1 - (s - y) / 50) = 4 - s / 25
    # mm: the target 1 mm is reached up to s = 75 mm. For 3 mm three passes must overlap
    # (s < 50 mm): there the sum is 6 - 3 s / 25 - ..., checked by brute force.
    y = np.arange(-0.05, 0.0501, 0.001)
    depth = 2e-3 * (1 - np.abs(y) / 0.05)
    assert spacing(y, depth, 1e-3) == pytest.approx(0.075, abs=0.002)

    def worst(s):
        between = np.arange(0.0, s, 0.0005)
        return min(sum(np.interp(b - k * s, y, depth, left=0, right=0) for k in range(-4, 6))
                   for b in between)
    s = spacing(y, depth, 3e-3)
    assert worst(s) >= 3e-3 - 1e-9 and worst(s + 0.004) < 3e-3


def test_on_the_flat_wall_the_one_pass_profile_and_the_spacing_it_asks():
    # One pass: 3 d / pi under its centre line, (3 / pi)(c sqrt(c^2 + a^2) + a^2 / 2
    # ln((c + 1) / (1 - c))) d = 1.141 d at a = R / 2 (c = sqrt(1 - a^2), R = 1), 0 at R.
    omega, v, d = 600.0, 0.1, 1e-3
    x, y, p = patch((0.0, 0.0, 0.0), F, K, R)
    k_p = 3 * v * d / (np.pi * omega * R**2) / p[0]
    yb, depth = across(x, y, p, omega=omega, feed=v, preston_k=k_p)
    c, a = np.sqrt(0.75), 0.5
    half = 3 / np.pi * (c + a * a / 2 * np.log((c + 1) / (1 - c))) * d
    assert np.interp(R / 2, yb, depth) == pytest.approx(half, rel=0.02)
    # Passes R apart leave the edge lines at 3 d / pi < d: the target asks them closer.
    s = spacing(yb, depth, d)
    assert 0.5 * R < s < R


def test_the_passes_follow_the_dome_with_its_normal_and_run_closer():
    area = Area(origin=[1.5, -0.15, 1.32], along=[0.0, 0.3, 0.0], across=[0.0, 0.0, -0.18])
    task = Task(area=area, overlap=0.0, pass_spacing=0.09)
    g = Grid.around(area, [1.0, 0.0, 0.0], 0.005, margin=0.12)
    A, B = g.centres()
    centre = np.asarray(area.origin) + 0.15 * np.array([0, 1, 0]) + 0.09 * np.array([0, 0, -1])
    rs = 1.5
    m = HeightMap.empty(g)
    P = g.point(A.ravel(), B.ravel(), 0.0)
    d = P - centre
    m.add(P + ((d[:, 1] ** 2 + d[:, 2] ** 2) / (2 * rs))[:, None] * [1.0, 0, 0], 1e-4)
    # k_p of the flat disc's calibration (3 v d / (pi omega R^2) / p): one pass on the
    # dome's 68 mm patch asks passes 66 mm apart (the flat wall's 88).
    k_p = 3 * task.v_max * task.target_depth / (np.pi * 600.0 * R**2) / (F / (np.pi * R**2))
    passes = plan(m, task, radius=R, stiffness=K, omega=600.0, preston_k=k_p)
    for points, normals in passes:
        q = points - centre
        np.testing.assert_allclose(q[:, 0], (q[:, 1] ** 2 + q[:, 2] ** 2) / (2 * rs),
                                   atol=2e-4)  # on the dome (a quadric fits it exactly)
        expected = np.c_[np.full(len(q), rs), -q[:, 1], -q[:, 2]]
        expected /= np.linalg.norm(expected, axis=1, keepdims=True)
        np.testing.assert_allclose(normals, expected, atol=2e-3)
    down = np.array([0.0, 0.0, -1.0])
    offsets = [(points[0] - passes[0][0][0]) @ down for points, _ in passes]
    assert offsets[1] == pytest.approx(0.066, abs=0.004)
    assert offsets[-1] == pytest.approx(0.18, abs=1e-9) and len(passes) == 4
