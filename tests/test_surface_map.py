"""SurfaceMap: radar returns into a height map of the area, dropouts left out."""

import math

import numpy as np
import pytest
from pydrake.common.value import AbstractValue

from grinding.planning.height_map import Grid
from grinding.scenario import Area
from grinding.systems.estimation.surface_map import SurfaceMap
from wall_sweeps import arm_state

C, SETBACK = 0.085, 0.05
YZ = C * np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
AREA = Area(origin=[1.5, -0.15, 1.32], along=[0.0, 0.3, 0.0], across=[0.0, 0.0, -0.18])
GRID = Grid.around(AREA, [1.0, 0.0, 0.0], 0.01, margin=0.1)


def fix_contact(block, context, force, stiffness=2.0e5, misfit=0.0):
    for name, value in (("normal_force", force), ("stiffness", stiffness), ("misfit", misfit)):
        block.GetInputPort(name).FixValue(context, [value])


def test_returns_of_a_tilted_wall_are_its_heights_and_dropouts_only_misses():
    # The wall x = 1.5 + 0.05 (y + 0.15): the tool's axis along +x_W at x = 1.40, the
    # radars' beams along x: radar i reads 1.5 + 0.05 (y_i + 0.15) - (1.40 - setback).
    # A dropout adds no height, a miss where its beam crosses the area's plane (x = 1.5).
    block = SurfaceMap(SETBACK, YZ, GRID, sample_delay_s=0.0)
    context = block.CreateDefaultContext()
    seen = []
    for k, y0 in enumerate(np.linspace(-0.1, 0.1, 5)):
        p_WT = np.array([1.40, y0, 1.25])
        y = y0 + YZ[:, 0]
        ranges = 1.5 + 0.05 * (y + 0.15) - (1.40 - SETBACK)
        if k == 2:
            ranges[1:] = [math.nan, 1.8e308, -0.0]  # one return, three dropouts
        block.GetInputPort("ranges").FixValue(context, ranges)
        block.GetInputPort("arm_state").FixValue(context, AbstractValue.Make(
            arm_state(np.eye(3), p_WT, np.zeros(3))))
        fix_contact(block, context, 0.0)
        context.SetDiscreteState(block.EvalUniquePeriodicDiscreteUpdate(context))
        seen += [(y[i], 1.25 + YZ[i, 1]) for i in range(4) if k != 2 or i == 0]
        if k == 2:
            missed = [(y[i], 1.25 + YZ[i, 1]) for i in range(1, 4)]
    m = block.GetOutputPort("height_map").Eval(context)
    assert np.count_nonzero(m.information) == len(seen) == 17
    assert np.count_nonzero(m.misses) == m.misses.sum() == 3
    for y, z in missed:
        a, b, _ = GRID.coordinates([1.5, y, z])
        assert m.misses[int(a[0] // GRID.cell), int(b[0] // GRID.cell)] == 1.0
    for y, z in seen:
        a, b, h = GRID.coordinates([1.5, y, z])
        i, j = int(a[0] // GRID.cell), int(b[0] // GRID.cell)
        assert m.heights()[i, j] == pytest.approx(0.05 * (y + 0.15), abs=1e-12)
        assert m.std()[i, j] == pytest.approx(1e-4)  # MIN_RANGE_STD, ideal radars


def test_in_contact_the_disc_face_sunk_into_its_pad_is_the_surface_under_it():
    # The tool's face at x = 1.5 pressed 90 N into a pad of 2e5 N/m: sunk F / k = 0.45 mm,
    # so the surface under its centre is at x = 1.5 - 0.00045 (x_T along +x), sigma =
    # sqrt(0.45^2 + 0.3^2 + 0.1^2) mm with a 0.3 mm misfit; the radars dark. Below the
    # contact threshold (0.5 N, the first period) nothing is taken in.
    block = SurfaceMap(SETBACK, YZ, GRID, sample_delay_s=0.0, contact_force=1.0)
    context = block.CreateDefaultContext()
    block.GetInputPort("arm_state").FixValue(context, AbstractValue.Make(
        arm_state(np.eye(3), np.array([1.5, 0.0, 1.25]), np.zeros(3))))
    for k, force in enumerate((0.5, 90.0)):
        block.GetInputPort("ranges").FixValue(context, np.full(4, math.nan) if k else
                                              np.full(4, math.inf))
        fix_contact(block, context, force, misfit=3e-4)
        context.SetDiscreteState(block.EvalUniquePeriodicDiscreteUpdate(context))
    m = block.GetOutputPort("height_map").Eval(context)
    (i,), (j,) = np.nonzero(m.information)
    _, _, h = GRID.coordinates([1.5, 0.0, 1.25])
    assert m.heights()[i, j] == pytest.approx(h[0] - 90.0 / 2.0e5, abs=1e-12)
    assert m.std()[i, j] == pytest.approx(np.sqrt(0.45**2 + 0.3**2 + 0.1**2) * 1e-3, rel=1e-9)
    np.testing.assert_allclose(np.array(m.places())[:, i, j],
                               np.ravel(GRID.coordinates([1.5, 0.0, 1.25])[:2]), atol=1e-12)
