"""The planner on the surface as seen: once the scan has ended, the raster planned on the
height map (``grinding.planning.surface_raster.plan``), for the trajectory to run; at its
end and after each round, re-passes over the cells the removal estimate finds short
(``grinding.planning.repass``)."""

import dataclasses as dc
import math

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from grinding.planning.height_map import Grid, HeightMap
from grinding.planning.repass import GIVE_UP, legs_time, plan_round
from grinding.planning.surface_raster import SurfacePlan, plan
from grinding.systems.arguments import number

AT_SCAN_END = 1.0
"""TrajectorySource's ``stage`` at the scan's end, waiting for the plan."""
AT_ROUND_END = 3.0
"""TrajectorySource's ``stage`` at the end of a round of the plan, waiting for the next."""


class SurfacePlanner(LeafSystem):
    r"""The plan made on the map the scan built, and its rounds of re-passes.

    .. pydrake_system::

        name: SurfacePlanner
        input_ports:
        - height_map
        - stage
        - depth
        output_ports:
        - plan

    **Ports.** ``height_map`` (abstract ``HeightMap``): the SurfaceMap's. ``stage`` (1):
    TrajectorySource's; at 1 (the scan over, the trajectory waiting) the plan is made; any
    other value, a non-finite one too, waits; at 3 (a round run, the trajectory waiting)
    the next round is planned. ``depth`` (cells of ``grid``, row-major, m): the
    RemovalEstimate's, read only at 3. ``plan`` (abstract ``SurfacePlan``): empty until
    made, then the latest round's; abstract state.

    **Update**, a periodic unrestricted one: at the first period with ``stage`` = 1, the map
    as it is then is planned on (``surface_raster.plan``: the passes' spacing from the
    contact patch it predicts, the tcp on the surface, the disc's normal from it, the
    side passes kept on the wall seen, hanging at most ``overhang`` over its end, the
    approach where three radars see the wall), once (about a second of computing for a
    0.3 x 0.18 m area: the simulation waits for it, a robot's cell would too). The
    raster is round 0. At each period with ``stage`` = 3 that follows one with another
    stage, the next round (``repass.plan_round``): passes over the cells whose estimated
    depth is short of ``task.target_depth``, from where the last round ended, as many as
    fit in the budget left: ``task.repass_budget_s`` (null: half the raster's legs' time,
    ``repass.legs_time``) less the time since the raster's end, at the force they need
    (``repass.round_force``: the plan's ``force``; a round with no legs keeps the last
    one's, the disc standing where it ended), but the cells given up: those a round
    aimed at (its bands' short cells) that its passes deepened by less than
    ``repass.GIVE_UP`` of the target (the disc cannot reach them: an arris it cannot
    follow, a trough it bridges). A round with no legs (none short, or no time left) is
    final: the path ends. State: the plan; [the raster's end (s, NaN before), the budget (s),
    whether the stage was 3 at the last period]; per cell, the depth when the last round
    was planned, the cells it aimed at, the cells given up.

    Arguments: ``task`` (``grinding.scenario.Task``, with an area), ``grid`` (the map's),
    ``radius`` (m, the disc's), ``stiffness`` (Pa/m: the pad's pressure per metre of sink,
    as the controller knows it), ``omega`` (rad/s: the spindle's speed), ``preston_k``
    (1/Pa: the process's calibration), ``radar_uv`` (k x 2, m: the radars' offsets from
    the tcp along and across the area), ``stand_off`` (m: the approach's start off the
    surface), ``overhang`` (m, in [0, radius): how far the disc may hang over the wall's
    edge, ``surface_raster.edge_overhang``), ``control_period_s`` (s).
    """

    def __init__(self, task, grid: Grid, *, radius, stiffness, omega, preston_k, radar_uv,
                 stand_off, overhang=0.0, control_period_s=1e-3):
        super().__init__()
        self._task = task
        radius = number(radius, "radius", above=0.0, unit="m")
        self._args = dict(
            radius=radius,
            stiffness=number(stiffness, "stiffness", above=0.0, unit="Pa/m"),
            omega=number(omega, "omega", above=0.0, unit="rad/s"),
            preston_k=number(preston_k, "preston_k", above=0.0, unit="1/Pa"),
            radar_uv=radar_uv, stand_off=number(stand_off, "stand_off", above=0.0, unit="m"),
            overhang=number(overhang, "overhang", minimum=0.0, below=radius, unit="m"))
        self._process = {k: self._args[k] for k in ("stiffness", "omega", "preston_k")}
        self._map = self.DeclareAbstractInputPort(
            "height_map", AbstractValue.Make(HeightMap.empty(grid)))
        self._stage = self.DeclareVectorInputPort("stage", 1)
        self._depth = self.DeclareVectorInputPort("depth", grid.shape[0] * grid.shape[1])
        self._grid = grid
        self._plan = self.DeclareAbstractState(AbstractValue.Make(SurfacePlan()))
        self._memo = self.DeclareDiscreteState([math.nan, 0.0, 0.0])
        cells = grid.shape[0] * grid.shape[1]
        self._before, self._aimed, self._left = (self.DeclareDiscreteState(cells)
                                                 for _ in range(3))
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            number(control_period_s, "control_period_s", above=0.0, unit="s"), 0.0,
            self._update)
        self.DeclareStateOutputPort("plan", self._plan)

    def _update(self, context, state):
        made = context.get_abstract_state(self._plan).get_value()
        stage = self._stage.Eval(context)[0]
        t_end, budget, was_at_end = context.get_discrete_state(self._memo).get_value()
        if not made.legs:
            if stage == AT_SCAN_END:
                raster = plan(self._map.Eval(context), self._task, **self._args)
                budget = self._task.repass_budget_s
                if budget is None:
                    budget = 0.5 * legs_time(raster.legs, self._task.v_max)
                state.get_mutable_abstract_state(self._plan).set_value(
                    dc.replace(raster, final=budget == 0))
                state.get_mutable_discrete_state(self._memo).set_value([t_end, budget, 0.0])
            return
        at_end = stage == AT_ROUND_END
        if made.final or at_end == bool(was_at_end):
            return
        memo = [t_end, budget, float(at_end)]
        if at_end:
            t = context.get_time()
            memo[0] = t_end = t if math.isnan(t_end) else t_end
            depth = self._depth.Eval(context)
            left = context.get_discrete_state(self._left).get_value() > 0.5
            if made.round > 0:
                gained = depth - context.get_discrete_state(self._before).get_value()
                left |= ((context.get_discrete_state(self._aimed).get_value() > 0.5)
                         & (gained < GIVE_UP * self._task.target_depth))
            legs, aimed, force = plan_round(
                self._map.Eval(context), depth.reshape(self._grid.shape), self._task,
                radius=self._args["radius"], process=self._process,
                start_W=made.legs[-1][0][-1], time_left_s=budget - (t - t_end),
                skip=left.reshape(self._grid.shape), within=made.within, span=made.span)
            state.get_mutable_abstract_state(self._plan).set_value(dc.replace(
                made, legs=legs, round=made.round + 1, final=not legs,
                force=force if legs else made.force))
            for index, value in ((self._before, depth), (self._aimed, aimed.ravel()),
                                 (self._left, left)):
                state.get_mutable_discrete_state(index).set_value(value.astype(float))
        state.get_mutable_discrete_state(self._memo).set_value(memo)
