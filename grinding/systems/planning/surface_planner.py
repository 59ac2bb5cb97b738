"""The planner on the surface as seen: once the scan has ended, the raster planned on the
height map (``grinding.planning.surface_raster.plan``), for the trajectory to run."""

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from grinding.planning.height_map import Grid, HeightMap
from grinding.planning.surface_raster import SurfacePlan, plan
from grinding.systems.arguments import number

AT_SCAN_END = 1.0
"""TrajectorySource's ``stage`` at the scan's end, waiting for the plan."""


class SurfacePlanner(LeafSystem):
    r"""The plan made once, on the map the scan built.

    .. pydrake_system::

        name: SurfacePlanner
        input_ports:
        - height_map
        - stage
        output_ports:
        - plan

    **Ports.** ``height_map`` (abstract ``HeightMap``): the SurfaceMap's. ``stage`` (1):
    TrajectorySource's; at 1 (the scan over, the trajectory waiting) the plan is made; any
    other value, a non-finite one too, waits.
    ``plan`` (abstract ``SurfacePlan``): empty until made; abstract state.

    **Update**, a periodic unrestricted one: at the first period with ``stage`` = 1, the map
    as it is then is planned on (``surface_raster.plan``: the passes' spacing from the
    contact patch it predicts, the tcp on the surface, the disc's normal from it, the
    approach where three radars see the wall), once (about a second of computing for a
    0.3 x 0.18 m area: the simulation waits for it, a robot's cell would too).

    Arguments: ``task`` (``grinding.scenario.Task``, with an area), ``grid`` (the map's),
    ``radius`` (m, the disc's), ``stiffness`` (Pa/m: the pad's pressure per metre of sink,
    as the controller knows it), ``omega`` (rad/s: the spindle's speed), ``preston_k``
    (1/Pa: the process's calibration), ``radar_uv`` (k x 2, m: the radars' offsets from
    the tcp along and across the area), ``stand_off`` (m: the approach's start off the
    surface), ``control_period_s`` (s).
    """

    def __init__(self, task, grid: Grid, *, radius, stiffness, omega, preston_k, radar_uv,
                 stand_off, control_period_s=1e-3):
        super().__init__()
        self._task = task
        self._args = dict(
            radius=number(radius, "radius", above=0.0, unit="m"),
            stiffness=number(stiffness, "stiffness", above=0.0, unit="Pa/m"),
            omega=number(omega, "omega", above=0.0, unit="rad/s"),
            preston_k=number(preston_k, "preston_k", above=0.0, unit="1/Pa"),
            radar_uv=radar_uv, stand_off=number(stand_off, "stand_off", above=0.0, unit="m"))
        self._map = self.DeclareAbstractInputPort(
            "height_map", AbstractValue.Make(HeightMap.empty(grid)))
        self._stage = self.DeclareVectorInputPort("stage", 1)
        self._plan = self.DeclareAbstractState(AbstractValue.Make(SurfacePlan()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            number(control_period_s, "control_period_s", above=0.0, unit="s"), 0.0,
            self._update)
        self.DeclareStateOutputPort("plan", self._plan)

    def _update(self, context, state):
        if context.get_abstract_state(self._plan).get_value().legs:
            return
        if self._stage.Eval(context)[0] == AT_SCAN_END:
            state.get_mutable_abstract_state(self._plan).set_value(
                plan(self._map.Eval(context), self._task, **self._args))
