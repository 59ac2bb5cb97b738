"""ForceSchedule: the task's force over the area, falling linearly past its ends, as the
scenario sets it."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator

from grinding.planning.surface_raster import SurfacePlan
from grinding.scenario import Area, Task, load_scenario
from grinding.systems.planning.force_schedule import ForceSchedule

# A 0.3 m area along +y from y = -0.15 m (flat_area's), 90 N over it, 20 N from 90 mm past.
AREA = Area(origin=[1.5, -0.15, 1.32], along=[0.0, 0.3, 0.0], across=[0.0, 0.0, -0.18])


def task(**fields):
    return Task(**{"area": AREA, "force": 90.0, "force_beside": 20.0, "overlap": 0.09,
                   **fields})


def f_task(block, y, x=1.5, z=1.2):
    context = block.CreateDefaultContext()
    block.GetInputPort("r_d").FixValue(context, [x, y, z])
    return block.GetOutputPort("f_task").Eval(context)[0]


def test_full_force_over_the_area_and_a_linear_fall_past_its_ends():
    block = ForceSchedule(task())
    for y in (-0.15, 0.0, 0.15):  # the ends and the middle; across and along the normal free
        assert f_task(block, y) == 90.0
        assert f_task(block, y, x=1.3, z=0.9) == 90.0
    # 45 mm past either end: halfway, 55 N; 20 mm past: 90 - 70 x 2/9 = 74.44 N; 90 mm past
    # and beyond: 20 N.
    assert f_task(block, -0.195) == pytest.approx(55.0)
    assert f_task(block, 0.195) == pytest.approx(55.0)
    assert block.force_at([1.5, 0.17, 1.2]) == pytest.approx(74.444, abs=1e-3)
    for y in (-0.24, 0.24, -1.0, 1.0):
        assert f_task(block, y) == pytest.approx(20.0)


def test_no_overlap_falls_at_once_and_no_lighter_force_is_a_constant():
    step = ForceSchedule(task(overlap=0.0))
    assert f_task(step, 0.15) == 90.0
    assert f_task(step, 0.1501) == 20.0
    # Beside heavier than the task's force: the task's force; null, or no area: a constant.
    for same in (task(force_beside=95.0), task(force_beside=None), task(area=None)):
        block = ForceSchedule(same)
        assert all(f_task(block, y) == 90.0 for y in np.linspace(-1.0, 1.0, 11))


def test_a_round_s_force_is_eased_into_at_the_ramp_s_rate():
    # A round of re-passes asking 20 N: the ceiling falls from 90 N at half eq. (14)'s
    # ramp rate, 90 N / (2 x 0.5 s) = 90 N/s, so 72 N after 0.2 s and 20 N from 0.778 s; a
    # plan of the task's force (None) takes it back up as fast. With force_beside the
    # schedule past the area's ends (20 N there) stays under it.
    for beside in (None, 20.0):
        block = ForceSchedule(task(force_beside=beside), planned=True, control_period_s=1e-3)
        simulator = Simulator(block)
        context = simulator.get_mutable_context()
        block.GetInputPort("r_d").FixValue(context, [1.5, 0.0, 1.2])  # over the area
        plan = block.GetInputPort("plan")
        plan.FixValue(context, AbstractValue.Make(SurfacePlan()))
        simulator.AdvanceTo(0.1)
        assert block.GetOutputPort("f_task").Eval(context)[0] == 90.0
        plan.FixValue(context, AbstractValue.Make(SurfacePlan(force=20.0)))
        simulator.AdvanceTo(0.3 - 1e-9)
        assert block.GetOutputPort("f_task").Eval(context)[0] == pytest.approx(72.0, abs=0.2)
        simulator.AdvanceTo(1.0)
        assert block.GetOutputPort("f_task").Eval(context)[0] == pytest.approx(20.0)
        block.GetInputPort("r_d").FixValue(context, [1.5, 0.3, 1.2])  # 150 mm past
        assert block.GetOutputPort("f_task").Eval(context)[0] == pytest.approx(20.0)
        block.GetInputPort("r_d").FixValue(context, [1.5, 0.0, 1.2])
        plan.FixValue(context, AbstractValue.Make(SurfacePlan(force=None)))
        simulator.AdvanceTo(1.2 - 1e-9)
        assert block.GetOutputPort("f_task").Eval(context)[0] == pytest.approx(38.0, abs=0.2)
        simulator.AdvanceTo(2.0)
        assert block.GetOutputPort("f_task").Eval(context)[0] == 90.0


def test_ports_and_arguments():
    block = ForceSchedule(task())
    assert block.GetInputPort("r_d").size() == 3
    assert block.GetOutputPort("f_task").size() == 1
    with pytest.raises(ValueError, match="task.overlap"):
        ForceSchedule(task(overlap=-0.01))
    with pytest.raises(ValueError, match="task.force_beside"):
        ForceSchedule(task(force_beside=0.0))


def test_the_scenario_sets_it():
    # flat_area: 90 N over its 0.3 m passes, its 20 N from task.overlap past them; the
    # paper's waypoints have no area and the window reveal's force_beside is null (the
    # default): 90 N everywhere.
    flat = load_scenario("flat_area").task
    block = ForceSchedule(flat)
    assert block.force_at(flat.area.origin) == flat.force == 90.0
    beyond = np.asarray(flat.area.origin) - 0.5 * np.asarray(flat.area.along)  # 150 mm past
    assert block.force_at(beyond) == pytest.approx(flat.force_beside) == 20.0
    for name in ("paper", "window_reveal"):
        assert ForceSchedule(load_scenario(name).task).force_at([1.5, -10.0, 1.2]) == 90.0
