"""RemovalEstimate: Preston's law from the measured force and pose on the seen surface, by
hand."""

import math

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator

from grinding.model.arm_state import ArmState
from grinding.planning.height_map import Grid, HeightMap
from grinding.scenario import Area
from grinding.planning.surface_raster import across, patch
from grinding.systems.planning.removal_estimate import RemovalEstimate
from wall_sweeps import arm_state

R, F, K = 0.09, 90.0, 8e6
AREA = Area(origin=[1.5, -0.15, 1.32], along=[0.0, 0.3, 0.0], across=[0.0, 0.0, -0.18])
GRID = Grid.around(AREA, [1.0, 0.0, 0.0], 0.01, margin=0.1)
OMEGA, K_P, PERIOD = 600.0, 1e-12, 0.01


def rig(force, p_WT, v_WT=np.zeros(3), height_map=None):
    block = RemovalEstimate(GRID, radius=R, stiffness=K, omega=OMEGA, preston_k=K_P,
                            contact_force=1.0, period_s=PERIOD)
    context = block.CreateDefaultContext()
    block.GetInputPort("normal_force").FixValue(context, [force])
    block.GetInputPort("arm_state").FixValue(context, AbstractValue.Make(
        arm_state(np.eye(3), np.asarray(p_WT, float), np.asarray(v_WT, float))))
    block.GetInputPort("height_map").FixValue(
        context, height_map if height_map is not None else HeightMap.empty(GRID))
    return block, context


def run(block, context, steps):
    """The depth after ``steps`` updates, at 0, PERIOD, ..."""
    Simulator(block, context).AdvanceTo((steps - 0.5) * PERIOD)
    return block.GetOutputPort("depth").Eval(context).reshape(GRID.shape)


def test_a_disc_spinning_in_place_on_a_flat_wall_wears_k_p_p_omega_r_per_second():
    # The map saw nothing: flat. The disc's centre on the area, axis +x_W, at rest for 50
    # periods (0.5 s) at 90 N over 180 mm: uniform pressure p = F / (pi R^2) = 3537 Pa,
    # depth k_p p omega r T at radius r (1.06e-6 m at 50 mm); the volume k_p p omega
    # (2/3 pi R^3) T = k_p F omega (2/3) R T = 1.62e-9 m^3.
    centre = GRID.point(0.2, 0.15, 0.0)
    block, context = rig(F, centre)
    depth = run(block, context, 50)
    T = 50 * PERIOD
    A, B = GRID.centres()
    r = np.hypot(A - 0.2, B - 0.15)
    ring = (r > 0.03) & (r < 0.075)
    expected = K_P * F / (math.pi * R**2) * OMEGA * r[ring] * T
    # 10 mm map cells of 5 mm patch cells: a cell's mean radius within 3 % of its centre's
    # on the ring 30-75 mm, and the patch's cells fill the disc to 1 %.
    np.testing.assert_allclose(depth[ring], expected, rtol=0.04)
    volume = np.sum(depth) * GRID.cell**2
    assert volume == pytest.approx(K_P * F * OMEGA * 2 / 3 * R * T, rel=0.01)
    assert np.all(depth[r > R + GRID.cell] == 0.0)


def test_out_of_contact_or_with_no_reading_nothing_is_worn():
    centre = GRID.point(0.2, 0.15, 0.0)
    for force in (0.5, math.nan):
        block, context = rig(force, centre)
        assert not run(block, context, 5).any()
    block, context = rig(F, centre)
    block.GetInputPort("arm_state").FixValue(context, AbstractValue.Make(
        ArmState(np.full(6, math.nan), np.zeros(6))))  # a reading that is not finite
    assert not run(block, context, 5).any()


def test_on_a_dome_the_patch_is_the_sinks_and_wears_0_8_a_over_r_of_the_flat_walls_volume():
    # The map of a dome of rho = 1.5 m, convex towards the arm (h = r^2 / 2 rho into the
    # wall from the apex): at 90 N on the 8e6 Pa/m pad the disc sinks delta with
    # F = k pi rho delta^2, delta = 1.545 mm, over a patch of radius a = sqrt(2 rho delta)
    # = 68.1 mm, pressure 2 F / (pi a^2) (1 - r^2 / a^2). Preston's volume goes with the
    # integral of p r over the patch: (8/15) F a on the dome, (2/3) F R flat: a ratio of
    # 0.8 a / R = 0.605. Nothing is worn past the patch (its cells' centres r >= a + half
    # a map cell's diagonal + half a patch cell = 78 mm).
    rho, apex = 1.5, (0.2, 0.15)
    dome = HeightMap.empty(GRID)
    A, B = GRID.centres()
    dome.add(GRID.point(A.ravel(), B.ravel(),
                        (((A - apex[0]) ** 2 + (B - apex[1]) ** 2) / (2 * rho)).ravel()), 1e-4)
    centre = GRID.point(*apex, 0.0)
    flat = run(*rig(F, centre), 20)
    curved = run(*rig(F, centre, height_map=dome), 20)
    a = math.sqrt(2 * rho * math.sqrt(F / (K * math.pi * rho)))
    assert a == pytest.approx(0.0681, abs=1e-4)
    assert np.sum(curved) / np.sum(flat) == pytest.approx(0.8 * a / R, rel=0.01)
    r = np.hypot(A - apex[0], B - apex[1])
    assert np.all(curved[r >= 0.078] == 0.0) and np.all(flat[(r >= 0.078) & (r < 0.08)] > 0)


def test_a_steady_pass_sampled_every_50_ms_wears_the_planners_one_pass_profile():
    # A straight pass along u at 0.1 m/s on a flat wall, the update every 50 ms (5 mm of
    # travel, 36 samples across the disc's 180 mm): every map cell the whole disc crossed
    # holds the depth across the pass that the planner predicts (``surface_raster.across``,
    # integrated on 1 mm cells), its mean over the cell's 10 mm, within the 5 mm patch
    # cells' 1.5 %; the same along the pass.
    v, period = 0.1, 0.05
    block = RemovalEstimate(GRID, radius=R, stiffness=K, omega=OMEGA, preston_k=K_P,
                            period_s=period)
    context = block.CreateDefaultContext()
    block.GetInputPort("normal_force").FixValue(context, [F])
    block.GetInputPort("height_map").FixValue(context, HeightMap.empty(GRID))
    simulator = Simulator(block, context)
    for k in range(60):  # 0.3 m, updated at k * period
        block.GetInputPort("arm_state").FixValue(context, AbstractValue.Make(arm_state(
            np.eye(3), GRID.point(0.05 + v * k * period, 0.195, 0.0), GRID.u_W * v)))
        simulator.AdvanceTo((k + 0.5) * period)
    depth = block.GetOutputPort("depth").Eval(context).reshape(GRID.shape)
    x, y, p = patch((0.0, 0.0, 0.0), F, K, R, cell=0.001)
    y_bins, profile = across(x, y, p, omega=OMEGA, feed=v, preston_k=K_P, cell=0.001)
    A, B = GRID.centres()
    offset = B[0] - 0.195
    inside = np.abs(offset) < 0.07
    expected = [np.mean(np.interp(o + np.linspace(-0.005, 0.005, 41), y_bins, profile))
                for o in offset[inside]]
    crossed = (A[:, 0] > 0.16) & (A[:, 0] < 0.23)
    np.testing.assert_allclose(depth[np.ix_(crossed, inside)],
                               np.broadcast_to(expected, (crossed.sum(), inside.sum())),
                               rtol=0.015)


def test_ports_and_arguments():
    block = RemovalEstimate(GRID, radius=R, stiffness=K, omega=OMEGA, preston_k=K_P)
    assert block.GetInputPort("normal_force").size() == 1
    assert block.GetOutputPort("depth").size() == GRID.shape[0] * GRID.shape[1]
    with pytest.raises(ValueError, match="period_s"):
        RemovalEstimate(GRID, radius=R, stiffness=K, omega=OMEGA, preston_k=K_P, period_s=0.0)


class CountingMap(HeightMap):
    """A HeightMap that counts its footprints' fits."""

    fits = 0

    def footprint(self, *args, **kwargs):
        CountingMap.fits += 1
        return super().footprint(*args, **kwargs)


def test_the_surface_under_the_disc_is_fitted_once_per_map_cell_it_enters():
    # 60 updates 5 mm apart from a = 50 mm (a cell's edge) to 345 mm: the tcp is in 30
    # cells of 10 mm, two updates in each, so 30 fits, not 60.
    v, period = 0.1, 0.05
    block = RemovalEstimate(GRID, radius=R, stiffness=K, omega=OMEGA, preston_k=K_P,
                            period_s=period)
    context = block.CreateDefaultContext()
    block.GetInputPort("normal_force").FixValue(context, [F])
    block.GetInputPort("height_map").FixValue(context, CountingMap.empty(GRID))
    simulator = Simulator(block, context)
    CountingMap.fits = 0
    for k in range(60):
        block.GetInputPort("arm_state").FixValue(context, AbstractValue.Make(arm_state(
            np.eye(3), GRID.point(0.0501 + v * k * period, 0.195, 0.0), GRID.u_W * v)))
        simulator.AdvanceTo((k + 0.5) * period)
    assert CountingMap.fits == 30
