"""SurfacePlanner: the plan made once, when the scan has ended, on the map as it is then."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator

from grinding.planning.surface_raster import plan
from grinding.scenario import Task
from grinding.systems.planning.surface_planner import SurfacePlanner
from test_surface_raster import AREA, K, R, UV, k_p, scanned

TASK = Task(area=AREA, overlap=0.09, pass_spacing=0.09)
ARGS = dict(radius=R, stiffness=K, omega=600.0, preston_k=k_p(TASK), radar_uv=UV,
            stand_off=0.07)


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

