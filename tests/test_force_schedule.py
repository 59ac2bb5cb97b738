"""ForceSchedule: the task's force over the area, falling linearly past its ends, as the
scenario sets it."""

import numpy as np
import pytest

from grinding.diagram.controller import force_schedule
from grinding.scenario import load_scenario
from grinding.systems.planning.force_schedule import ForceSchedule

# A 0.3 m area along +y from y = -0.15 m (flat_area's), 90 N over it, 20 N from 90 mm past.
AREA = dict(origin=[1.5, -0.15, 1.32], along=[0.0, 0.6, 0.0], length=0.3)


def f_task(block, y, x=1.5, z=1.2):
    context = block.CreateDefaultContext()
    block.GetInputPort("r_d").FixValue(context, [x, y, z])
    return block.GetOutputPort("f_task").Eval(context)[0]


def test_full_force_over_the_area_and_a_linear_fall_past_its_ends():
    block = ForceSchedule(**AREA, force=90.0, force_beside=20.0, overlap=0.09)
    for y in (-0.15, 0.0, 0.15):  # the ends and the middle; across and along the normal free
        assert f_task(block, y) == 90.0
        assert f_task(block, y, x=1.3, z=0.9) == 90.0
    # 45 mm past either end: halfway, 55 N; 90 mm past and beyond: 20 N.
    assert f_task(block, -0.195) == pytest.approx(55.0)
    assert f_task(block, 0.195) == pytest.approx(55.0)
    for y in (-0.24, 0.24, -1.0, 1.0):
        assert f_task(block, y) == pytest.approx(20.0)
    assert block.force_at([1.5, 0.17, 1.2]) == pytest.approx(90.0 - 70.0 * 0.02 / 0.09)


def test_no_overlap_falls_at_once_and_the_same_force_is_a_constant():
    step = ForceSchedule(**AREA, force=90.0, force_beside=20.0, overlap=0.0)
    assert f_task(step, 0.15) == 90.0
    assert f_task(step, 0.1501) == 20.0
    same = ForceSchedule(**AREA, force=90.0, force_beside=90.0, overlap=0.09)
    assert all(f_task(same, y) == 90.0 for y in np.linspace(-1.0, 1.0, 11))


def test_ports_and_arguments():
    block = ForceSchedule(**AREA, force=90.0, force_beside=20.0, overlap=0.09)
    assert block.GetInputPort("r_d").size() == 3
    assert block.GetOutputPort("f_task").size() == 1
    with pytest.raises(ValueError, match="force_beside"):
        ForceSchedule(**AREA, force=90.0, force_beside=95.0, overlap=0.09)
    with pytest.raises(ValueError, match="overlap"):
        ForceSchedule(**AREA, force=90.0, force_beside=20.0, overlap=-0.01)
    with pytest.raises(ValueError, match="length"):
        ForceSchedule(**{**AREA, "length": 0.0}, force=90.0, force_beside=20.0, overlap=0.0)


def test_the_scenario_sets_it():
    # flat_area: 90 N over its 0.3 m passes, its 20 N from task.overlap past them; the
    # paper's waypoints have no area and the window reveal's force_beside is null (the
    # default): 90 N everywhere; a force_beside over the task's force is the task's force.
    task = load_scenario("flat_area").task
    block = force_schedule(task)
    assert block.force_at(task.area.origin) == task.force == 90.0
    beyond = np.asarray(task.area.origin) - 0.5 * np.asarray(task.area.along)  # 150 mm past
    assert block.force_at(beyond) == pytest.approx(task.force_beside) == 20.0
    for name in ("paper", "window_reveal"):
        assert force_schedule(load_scenario(name).task).force_at([1.5, -10.0, 1.2]) == 90.0
    light = load_scenario("flat_area", overrides={"task.force": 15.0}).task
    assert force_schedule(light).force_at(beyond) == 15.0
