"""The controller's own estimate of what the disc has removed from the area: Preston's law
from what it measures, on the surface it has seen (``grinding.planning.coverage``)."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from grinding.model.arm_state import ArmState
from grinding.planning.coverage import deposit
from grinding.planning.height_map import Grid, HeightMap
from grinding.planning.surface_raster import patch
from grinding.systems.arguments import number

PATCH_CELL = 0.005
"""m: the predicted patch's cells: a whole number of them spans the map's 10 mm cell
(``deposit``), 1018 over the 180 mm disc."""


class RemovalEstimate(LeafSystem):
    r"""The depth (m) the disc has worn into each cell of the area's map, as the controller
    estimates it: never the ground truth (``grinding.plant.removal_map``, which checks it).

    .. pydrake_system::

        name: RemovalEstimate
        input_ports:
        - normal_force
        - arm_state
        - height_map
        output_ports:
        - depth

    **Ports.** ``normal_force`` (1, N): the NormalForceEstimator's. ``arm_state`` (abstract
    ``ArmState``): the tool frame T's pose and velocity from the encoders. ``height_map``
    (abstract ``HeightMap`` of ``grid``): the SurfaceMap's. ``depth`` (cells of ``grid``,
    row-major, i along u; m): the estimate so far; discrete state.

    **Update**, every ``period_s``: in contact (``normal_force`` F at least
    ``contact_force``) with a finite reading, the patch the disc presses at F on the surface
    seen under it (``surface_raster.patch``: the map's curvature over the disc's footprint at
    the tcp, ``HeightMap.footprint``; flat where the map saw too little), worn for
    ``period_s`` at the spindle's ``omega`` about x_T and the tcp's v_WT (the curvature
    fitted again only when the tcp has entered another map cell: it is kept in abstract
    state with the cell it was fitted in):
    k_p p(r) |omega x_T x r + v| period_s into the cell under each patch point r
    (``coverage.deposit``). A left sum of Preston's integral, every 50 ms by default: at
    0.1 m/s the disc moves 5 mm a period, so each point under a pass is sampled 36 times
    across the 180 mm disc, and a steady pass wears the planner's one-pass profile
    (``surface_raster.across``) within 1.5 % as at 10 ms; what the period costs is the
    force's change within one (the 90 N/s ramp: 4.5 N). An update in contact costs about
    1 ms (the patch's sink over 1018 cells of 5 mm 0.2 ms, the deposit 0.8 ms), and 1 ms
    more where the footprint is fitted again (every 100 ms at 0.1 m/s; measured on a
    1.5 m dome's map with a simulation on the other core).

    Arguments: ``grid`` (the map's ``Grid``), ``radius`` (m), ``stiffness`` (Pa/m: the pad's
    pressure per metre of sink), ``omega`` (rad/s: the spindle speed commanded),
    ``preston_k`` (1/Pa), ``contact_force`` (N, > 0), ``period_s`` (s, > 0).
    """

    def __init__(self, grid: Grid, *, radius, stiffness, omega, preston_k, contact_force=1.0,
                 period_s=0.05):
        super().__init__()
        self._grid = grid
        self._radius = number(radius, "radius", above=0.0, unit="m")
        self._stiffness = number(stiffness, "stiffness", above=0.0, unit="Pa/m")
        self._omega = number(omega, "omega", minimum=0.0, unit="rad/s")
        self._k = number(preston_k, "preston_k", minimum=0.0, unit="1/Pa")
        self._contact = number(contact_force, "contact_force", above=0.0, unit="N")
        self._period = number(period_s, "period_s", above=0.0, unit="s")
        self._force = self.DeclareVectorInputPort("normal_force", 1)
        self._arm = self.DeclareAbstractInputPort(
            "arm_state", AbstractValue.Make(ArmState(np.zeros(6), np.zeros(6))))
        self._map = self.DeclareAbstractInputPort(
            "height_map", AbstractValue.Make(HeightMap.empty(grid)))
        self._depth = self.DeclareDiscreteState(grid.shape[0] * grid.shape[1])
        # [(i, j) of the map cell the curvature was fitted in, or None; the curvatures]
        self._fitted = self.DeclareAbstractState(AbstractValue.Make([None, None]))
        self.DeclarePeriodicUnrestrictedUpdateEvent(self._period, 0.0, self._update)
        self.DeclareStateOutputPort("depth", self._depth)

    def _update(self, context, state):
        force = self._force.Eval(context)[0]
        if not force >= self._contact:  # (NaN: no contact)
            return
        arm = self._arm.Eval(context)
        if not arm.finite:
            return
        a, b, _ = self._grid.coordinates(arm.p_WT)
        a, b = float(a[0]), float(b[0])
        cell = (int(np.floor(a / self._grid.cell)), int(np.floor(b / self._grid.cell)))
        fitted, kappa = context.get_abstract_state(self._fitted).get_value()
        if cell != fitted:
            seen = self._map.Eval(context).footprint(a, b, self._radius)
            kappa = seen[2] if seen is not None else (0.0, 0.0, 0.0)
            state.get_mutable_abstract_state(self._fitted).set_value([cell, kappa])
        disc = patch(kappa, force, self._stiffness, self._radius, cell=PATCH_CELL)
        depth = state.get_mutable_discrete_state(self._depth).get_mutable_value().reshape(
            self._grid.shape)
        deposit(self._grid, depth, p_WT=arm.p_WT, R_WT=arm.R_WT, v_WT=arm.v_WT,
                omega=self._omega, patch=disc, preston_k=self._k, dt=self._period,
                cell=PATCH_CELL)
