"""The removal map: Preston's law against hand-worked integrals, the raster's coverage
against geometry, and what `grinding run` writes for an area task."""

import json

import numpy as np
import pytest

from rigs import pressed_world

from grinding import cli
from grinding.planning import raster
from grinding.diagram import make_trajectory
from grinding.analysis.metrics import in_area, removal_metrics
from grinding.plant.removal_map import (Grid, preston_coefficient, preston_rates,
                                        rasterize)
from grinding.model.operating_point import operating_point
from grinding.scenario import Area, Scenario, Task, Wall
from grinding.simulate import Run

F, V, OMEGA, R, D_CUT = 90.0, 0.1, 660.0, 0.09, 1e-3
"""The paper's operating point: 90 N, 0.1 m/s feed, 6300 rpm, a 180 mm disc, 1 mm cut."""
K_P = 3 * V * D_CUT / (F * OMEGA)
"""1/Pa, by hand: MRR = v d 2R = 1.8e-5 m^3/s (eq. 24) equals k_p p integral(omega r dA)
= k_p (F / (pi R^2)) omega (2/3) pi R^3 = k_p F omega 2R / 3, so k_p = 3 v d / (F omega)
= 5.05e-9 1/Pa."""


def test_preston_coefficient_removes_eq_24s_mrr():
    # The feed adds 2e-6 to the disc's relative speed integral at 0.1 m/s.
    assert preston_coefficient(F, V, OMEGA, R, D_CUT) == pytest.approx(K_P, rel=1e-5)


def test_rasterize_samples_each_cell_centre_once_and_interpolates():
    # A 10 x 10 cell square as two triangles whose shared diagonal passes through ten
    # cell centres; the values are a linear field, so interpolation is exact.
    grid = Grid(np.zeros(3), np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]), 0.005,
                (20, 20))
    p_W = np.array([[0.0, 0.0, 0.0], [0.0, 0.05, 0.0], [0.0, 0.05, 0.05], [0.0, 0.0, 0.05]])
    values = 2.0 + 100.0 * p_W[:, 1] - 30.0 * p_W[:, 2]
    cells, points, sampled = rasterize(grid, p_W, values, np.array([[0, 1, 2], [0, 2, 3]]))
    i, j = np.divmod(cells, 20)
    assert len(cells) == 100 and set(i) == set(j) == set(range(10))
    np.testing.assert_allclose(points[:, 1:], np.c_[i + 0.5, j + 0.5] * 0.005, atol=1e-12)
    np.testing.assert_allclose(sampled, 2.0 + 100.0 * points[:, 1] - 30.0 * points[:, 2])


def test_rasterize_finds_a_centre_in_the_crack_between_two_polygons():
    # Two triangles of a compliant pad's contact surface on a compliant wall (Drake writes
    # each polygon's vertices apart: their shared edge twice, 2e-16 m apart), cell (27, 52)
    # of the grid below centred on that edge: its barycentric coordinates in the second
    # are (-1.1e-11, 0.76), in the first (0.24, 0.76) with a sum of 1 + 1e-11. It counts
    # once, in either.
    grid = Grid(np.array([1.4305, -0.2, 1.4]), np.array([0.0, 1.0, 0.0]),
                np.array([0.0, 0.0, -1.0]), 0.005, (80, 80))
    p_W = np.array([[1.4305003582440006, -0.06094790003678255, 1.1390621307952271],
                    [1.4305003582440012, -0.06094274875157849, 1.1390572512484218],
                    [1.4305003582443192, -0.06298963253888869, 1.1370103674611116],
                    [1.4305003582440012, -0.06094274875157829, 1.1390572512484218],
                    [1.43050035824432, -0.06298448125342093, 1.1370054879056246],
                    [1.4305003582443192, -0.06298963253888862, 1.1370103674611114]])
    cells, _, _ = rasterize(grid, p_W, np.ones(6), np.array([[0, 1, 2], [3, 4, 5]]))
    assert cells.tolist() == [27 * 80 + 52]


def test_a_held_centred_disc_removes_the_preston_integral():
    # The disc pressed flat on the box wall at 90 N, held still: p = F / (pi R^2) and
    # v_rel = omega r, so each cell r from the axis sinks k_p p omega r per second and the
    # whole patch removes k_p F omega 2R / 3 = 1.8e-5 m^3/s, eq. (24)'s MRR.
    scenario = Scenario(wall=Wall(surface_point=[1.4305, 0.0, 1.2]), task=Task(
        area=Area(origin=[1.4305, -0.1, 1.3], along=[0, 0.2, 0], across=[0, 0, -0.2])))
    simulator, world, _ = pressed_world(scenario, F, 0.5)
    system = world.GetSubsystemByName("removal_map")
    context = system.GetMyContextFromRoot(simulator.get_context())
    before = system.removal(context)["depth"]
    simulator.AdvanceTo(1.0)
    after = system.removal(context)
    depth = after["depth"] - before
    assert after["preston_k"] == pytest.approx(K_P, rel=1e-5)
    cell = after["cell"]
    assert np.sum(depth) * cell**2 / 0.5 == pytest.approx(K_P * F * OMEGA * 2 * R / 3,
                                                          rel=0.015)
    n_u, n_v = depth.shape
    i, j = np.meshgrid(np.arange(n_u) + 0.5, np.arange(n_v) + 0.5, indexing="ij")
    centres = after["corner_W"] + cell * (i[..., None] * after["u_W"]
                                          + j[..., None] * after["v_W"])
    r = np.linalg.norm(centres - [1.4305, 0.0, 1.2], axis=2)
    hand = K_P * F / (np.pi * R**2) * OMEGA * r * 0.5
    inner = r < R - 2 * cell  # whole cells under the disc, off its polygonal rim
    # The face is a polygon 0.8 % smaller than the circle: its pressure 0.8 % higher.
    np.testing.assert_allclose(depth[inner], hand[inner], rtol=0.02)
    assert np.all(depth[r > R + cell] == 0.0)


def pass_profile(y, rate_per_r):
    """m: the depth a flat disc of uniform pressure leaves fed at V along a line, at y
    from it: rate_per_r / V times the integral over the chord of r = sqrt(x^2 + y^2),
    (rate_per_r / V) (c R + y^2 ln((c + R) / |y|)), c = sqrt(R^2 - y^2)."""
    y = np.abs(np.asarray(y, float))
    c = np.sqrt(np.maximum(R**2 - y**2, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        log = np.where(y > 0, np.log((c + R) / np.where(y > 0, y, 1.0)), 0.0)
    return np.where(y < R, rate_per_r / V * (c * R + y**2 * log), 0.0)


def swept_map(task, cell=0.005, period=0.02, sides=96):
    """The removal map of a flat disc of uniform pressure F / (pi R^2) that follows the
    task's raster on a flat wall (the trajectory generator's jerk-limited path, on the
    area's plane from the approach on), by ``preston_rates``: a map without a plant."""
    scenario = Scenario(task=task)
    trajectory = make_trajectory(scenario)
    u, v = raster.axes(task.area)
    n = np.cross(u, v)
    reach = task.overlap + R + 2 * cell
    size = np.array([np.linalg.norm(task.area.along) + 2 * reach,
                     np.linalg.norm(task.area.across) + 2 * (R + 2 * cell)])
    corner = np.asarray(task.area.origin) - reach * u - (R + 2 * cell) * v
    grid = Grid(corner, u, v, cell, tuple(int(s) for s in np.ceil(size / cell)))
    angles = 2 * np.pi * np.arange(sides) / sides
    rim = R * (np.cos(angles)[:, None] * u + np.sin(angles)[:, None] * v)
    triangles = np.c_[np.zeros(sides, int), 1 + np.arange(sides), 1 + (np.arange(sides) + 1)
                      % sides]
    pressure = np.full(sides + 1, F / (np.pi * R**2))
    depth = np.zeros(grid.shape[0] * grid.shape[1])
    start = trajectory.arrival_times()[2]  # on the wall, at the first pass's start
    for t in np.arange(start, trajectory.duration(), period):
        r, dr, _ = trajectory.evaluate(t)
        centre = r - np.dot(r - task.area.origin, n) * n  # on the plane
        cells, rates = preston_rates(grid, np.vstack([centre, centre + rim]), pressure,
                                     triangles, p_tcp=centre, w_disc=OMEGA * n,
                                     v_tcp=dr - np.dot(dr, n) * n, preston_k=K_P)
        depth[cells] += rates * period
    removal = dict(depth=depth.reshape(grid.shape), t_reached=np.full(grid.shape, np.nan),
                   corner_W=corner, u_W=u, v_W=v, cell=cell, target_depth=task.target_depth,
                   preston_k=K_P)
    return Run(operating_point(scenario), np.zeros(0), {}, 0.0, removal=removal)


@pytest.mark.parametrize("spacing, width, target, covered", [
    # Passes further apart than the disc: three swaths 2 R wide, 4 R of the 0.5 m.
    (0.25, 0.5, 1e-6, 4 * R / 0.5),
    # The disc's centre does not spin past the wall: a lone pass leaves 3 d / pi =
    # 0.95 mm on its centre line; 150 mm apart, the swaths overlap only beside the lines.
    (0.15, 0.3, 1e-3, None),
    # 90 mm apart every line is overlapped: 1.4 mm at least.
    (0.09, 0.18, 1e-3, 1.0)])
def test_raster_coverage_matches_the_geometry_of_its_passes(spacing, width, target, covered):
    # 0.3 m passes overrun by 0.14 m, so the disc crosses the whole area at the full
    # 0.1 m/s (it reaches its feed within 0.03 m); its reach past the turns is 0.09 m.
    task = Task(area=Area(origin=[1.5, -0.15, 1.45], along=[0, 0.3, 0],
                          across=[0, 0, -width]),
                pass_spacing=spacing, overlap=0.14, target_depth=target, planner="plane")
    run = swept_map(task)
    metrics = removal_metrics(run, t_contact=0.0)
    # By geometry: across the passes, at each row of cell centres b_j, the passes'
    # profiles add up; a row is covered where the sum reaches the target.
    b = (np.arange(int(width / 0.005)) + 0.5) * 0.005
    lines = raster.pass_offsets(width, spacing)
    total = sum(pass_profile(b - line, K_P * F / (np.pi * R**2) * OMEGA) for line in lines)
    expected = np.mean(total >= target)
    rows = len(b)
    if covered is not None:
        assert expected == pytest.approx(covered, abs=1.0 / rows)
    else:
        assert 0.5 < expected < 1.0
    assert metrics["coverage"] == pytest.approx(expected, abs=1.0 / rows)
    inside = run.removal["depth"][in_area(run)]
    assert np.mean(inside) == pytest.approx(np.mean(total), rel=0.01)


@pytest.fixture(scope="module")
def area_run(tmp_path_factory):
    """`grinding run` on the flat wall with an area whose first pass starts straight
    ahead of the tool, to 2.5 s: the approach, the force ramp and the dwell."""
    out = tmp_path_factory.mktemp("area_run")
    (out / "area.yaml").write_text(
        "task: {area: {origin: [1.5, 0.0, 1.2], along: [0.0, 0.2, 0.0], "
        "across: [0.0, 0.0, -0.09]}, planner: plane}\n")
    code = cli.main(["run", str(out / "area.yaml"), "--out", str(out), "--end-time", "2.5",
                     "--no-reference"])
    return code, out


def test_grinding_run_writes_the_removal_map_and_its_metrics(area_run):
    code, out = area_run
    assert code == 0
    removal = np.load(out / "removal.npz")
    metrics = json.loads((out / "metrics.json").read_text())["removal"]
    assert (out / "removal.png").is_file()
    # The volume ground is Preston's law over the disc whatever the centre of pressure
    # (a pressure tilted across the disc adds nothing to the first moment of r):
    # k_p omega (2/3) R times the integral of the normal force over time.
    logs = np.load(out / "logs.npz")
    f = logs["contact_truth"][:, 0]
    impulse = np.sum(f) * 1e-3
    assert metrics["removed_volume_cm3"] == pytest.approx(
        1e6 * K_P * OMEGA * 2 * R / 3 * impulse, rel=0.02)
    assert removal["depth"].shape == (int(np.ceil((0.2 + 2 * (R + 0.01)) / 0.005)),
                                      int(np.ceil((0.09 + 2 * (R + 0.01)) / 0.005)))
    assert (metrics["coverage"] > 0) == (metrics["time_to_cover_s"] is not None)
