"""SurfacePlanner: the plan made once, when the scan has ended, on the map as it is then;
then the rounds of re-passes on the removal estimate."""

import dataclasses as dc

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator

from grinding.planning.repass import legs_time, plan_round
from grinding.planning.surface_raster import plan
from grinding.scenario import Task
from grinding.systems.planning.surface_planner import SurfacePlanner
from test_surface_raster import AREA, K, R, UV, k_p, scanned

TASK = Task(area=AREA, overlap=0.09, pass_spacing=0.09)
PROCESS = dict(stiffness=K, omega=600.0, preston_k=k_p(TASK))
ARGS = dict(radius=R, **PROCESS, radar_uv=UV, stand_off=0.07)


def test_the_plan_is_made_at_the_scans_end_once_on_the_map_then():
    flat, dome = scanned(lambda a, b: 0.0 * a), scanned(lambda a, b: (a**2 + b**2) / 3.0)
    block = SurfacePlanner(TASK, flat.grid, **ARGS, control_period_s=1e-3)
    simulator = Simulator(block)
    context = simulator.get_mutable_context()
    block.GetInputPort("height_map").FixValue(context, AbstractValue.Make(flat))

    def step(stage):
        """One period with the trajectory at ``stage``."""
        block.GetInputPort("stage").FixValue(context, [stage])
        simulator.AdvanceTo(context.get_time() + 1e-3)
        return block.GetOutputPort("plan").Eval(context)

    assert step(0.0).legs == ()  # scanning: nothing yet
    made = step(1.0)
    expected = plan(flat, TASK, **ARGS)
    assert len(made.legs) == len(expected.legs) == 6  # the approach, 3 passes, 2 step-overs
    for (points, normals), (p, n) in zip(made.legs, expected.legs):
        np.testing.assert_array_equal(points, p)
        np.testing.assert_array_equal(normals, n)
    block.GetInputPort("height_map").FixValue(context, AbstractValue.Make(dome))
    assert step(1.0) is made and step(2.0) is made  # once



def test_rounds_of_re_passes_at_each_round_s_end_until_none_is_short():
    flat = scanned(lambda a, b: 0.0 * a)
    block = SurfacePlanner(TASK, flat.grid, **ARGS, control_period_s=1e-3)
    simulator = Simulator(block)
    context = simulator.get_mutable_context()
    block.GetInputPort("height_map").FixValue(context, AbstractValue.Make(flat))
    nothing = np.zeros(flat.grid.shape)
    done = np.full(flat.grid.shape, TASK.target_depth)

    def step(stage, depth):
        block.GetInputPort("stage").FixValue(context, [stage])
        block.GetInputPort("depth").FixValue(context, depth.ravel())
        simulator.AdvanceTo(context.get_time() + 1e-3)
        return block.GetOutputPort("plan").Eval(context)

    raster = step(1.0, nothing)
    assert raster.round == 0 and not raster.final
    assert step(2.0, nothing) is raster
    t_end = context.get_time()  # the raster's end: the next period sees stage 3
    first = step(3.0, nothing)
    # Nothing removed: the first round over every cell, from the raster's last point,
    # in the budget's whole (half the raster's legs' time, none of it spent yet).
    budget = 0.5 * legs_time(raster.legs, TASK.v_max)
    expected, aimed, force = plan_round(flat, nothing, TASK, radius=R, process=PROCESS,
                                        start_W=raster.legs[-1][0][-1], time_left_s=budget)
    assert first.round == 1 and not first.final and len(first.legs) == len(expected) > 0
    assert first.force == force == TASK.force  # nothing removed: a whole pass's force
    assert raster.force is None  # the raster: the task's
    for (points, normals), (p, n) in zip(first.legs, expected):
        np.testing.assert_array_equal(points, p)
        np.testing.assert_array_equal(normals, n)
    assert step(3.0, nothing) is first  # planned once per round's end
    assert step(2.0, nothing) is first
    # Round 1 wore the target into the cells of the area's first 60 mm across and none
    # elsewhere: the cells it aimed at beyond 60 mm are given up (worn less than a tenth of
    # the target), round 2 passes over the short cells it did not aim at.
    A, B = flat.grid.centres()
    worn = np.where(B - 0.2 < 0.06, TASK.target_depth, 0.0)
    second = step(3.0, worn)
    assert (aimed & (B - 0.2 > 0.06)).any() and not aimed.all()
    again, _, _ = plan_round(flat, worn, TASK, radius=R, process=PROCESS,
                             start_W=first.legs[-1][0][-1],
                             time_left_s=budget - (context.get_time() - 1e-3 - t_end),
                             skip=aimed & (B - 0.2 > 0.06))
    assert second.round == 2 and len(second.legs) == len(again) > 0
    for (points, _), (p, _) in zip(second.legs, again):
        np.testing.assert_array_equal(points, p)
    step(2.0, nothing)
    last = step(3.0, done)  # none short: the path ends
    assert last.round == 3 and last.final and last.legs == ()
    assert last.force == second.force  # standing where the last round ended, at its force
    step(2.0, nothing)
    assert step(3.0, nothing) is last


def test_no_budget_no_re_passes():
    flat = scanned(lambda a, b: 0.0 * a)
    block = SurfacePlanner(dc.replace(TASK, repass_budget_s=0.0), flat.grid, **ARGS)
    context = block.CreateDefaultContext()
    block.GetInputPort("height_map").FixValue(context, AbstractValue.Make(flat))
    block.GetInputPort("stage").FixValue(context, [1.0])
    simulator = Simulator(block, context)
    simulator.AdvanceTo(1e-3)
    assert block.GetOutputPort("plan").Eval(context).final
