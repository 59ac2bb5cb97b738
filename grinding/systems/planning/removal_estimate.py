"""The controller's own estimate of what the disc has removed from the area: Preston's law
from what it measures, on the surface it has seen (``grinding.planning.coverage``)."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from grinding.model.arm_state import ArmState
from grinding.planning.coverage import deposit
from grinding.planning.height_map import Grid, HeightMap
from grinding.planning.surface_raster import pressures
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
    ``contact_force``) with a finite reading, the patch the disc's face presses at F on the
    surface seen under it: at each of the face's cells r (``PATCH_CELL`` squares over the
    disc, in the plane of y_T and z_T through the tcp, as the encoders place it), the gap
    along the map's normal from the face to the map's surface there (the cells' heights
    interpolated bilinearly between their centres; no surface where a cell around is
    unseen: past an edge, a hole), and the pad's pressure k max(0, delta - gap)
    (``surface_raster.pressures``; the face on a plane where the map saw none of it); worn
    for ``period_s`` at the spindle's ``omega`` about x_T and the tcp's v_WT:
    k_p p(r) |omega x_T x r + v| period_s into the cell under each r
    (``coverage.deposit``). The measured gaps, not a quadric fitted over the disc: a
    180 mm disc spans more than half of a 0.3 m wave, and a 10 mm arris rounds away within
    one map cell. A left sum of Preston's integral, every 50 ms by default: at 0.1 m/s the
    disc moves 5 mm a period, so each point under a pass is sampled 36 times across the
    180 mm disc, and a steady pass wears the planner's one-pass profile
    (``surface_raster.across``) within 1.5 % as at 10 ms; what the period costs is the
    force's change within one (the 90 N/s ramp: 4.5 N). An update in contact costs about
    1 ms (0.84 ms measured on a 1.5 m dome's map, with a simulation on the other core).

    Arguments: ``grid`` (the map's ``Grid``), ``radius`` (m), ``stiffness`` (Pa/m: the pad's
    pressure per metre of sink), ``omega`` (rad/s: the spindle speed commanded),
    ``preston_k`` (1/Pa), ``contact_force`` (N, > 0), ``period_s`` (s, > 0).
    """

    def __init__(self, grid: Grid, *, radius, stiffness, omega, preston_k, contact_force=1.0,
                 period_s=0.05):
        super().__init__()
        self._grid = grid
        radius = number(radius, "radius", above=0.0, unit="m")
        self._stiffness = number(stiffness, "stiffness", above=0.0, unit="Pa/m")
        self._omega = number(omega, "omega", minimum=0.0, unit="rad/s")
        self._k = number(preston_k, "preston_k", minimum=0.0, unit="1/Pa")
        self._contact = number(contact_force, "contact_force", above=0.0, unit="N")
        self._period = number(period_s, "period_s", above=0.0, unit="s")
        s = np.arange(-radius + PATCH_CELL / 2, radius, PATCH_CELL)
        X, Y = np.meshgrid(s, s, indexing="ij")
        on = X**2 + Y**2 <= radius**2
        self._face = X[on], Y[on]  # m along y_T, z_T
        self._force = self.DeclareVectorInputPort("normal_force", 1)
        self._arm = self.DeclareAbstractInputPort(
            "arm_state", AbstractValue.Make(ArmState(np.zeros(6), np.zeros(6))))
        self._map = self.DeclareAbstractInputPort(
            "height_map", AbstractValue.Make(HeightMap.empty(grid)))
        self._depth = self.DeclareDiscreteState(grid.shape[0] * grid.shape[1])
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        self.DeclareStateOutputPort("depth", self._depth)

    def _update(self, context, discrete_state):
        force = self._force.Eval(context)[0]
        if not force >= self._contact:  # (NaN: no contact)
            return
        arm = self._arm.Eval(context)
        if not arm.finite:
            return
        x, y = self._face
        points = arm.p_WT + np.outer(x, arm.R_WT[:, 1]) + np.outer(y, arm.R_WT[:, 2])
        gap = surface_height(self._map.Eval(context), points) - self._grid.coordinates(
            points)[2]
        if not np.isfinite(gap).any():
            gap = np.zeros_like(gap)
        p = pressures(gap, force, self._stiffness, PATCH_CELL)
        depth = discrete_state.get_mutable_value(self._depth).reshape(self._grid.shape)
        deposit(self._grid, depth, p_WT=arm.p_WT, R_WT=arm.R_WT, v_WT=arm.v_WT,
                omega=self._omega, patch=(x, y, p), preston_k=self._k, dt=self._period,
                cell=PATCH_CELL)


def surface_height(height_map: HeightMap, p_W) -> np.ndarray:
    """m along the map's normal: its surface under the points ``p_W`` (k x 3, W), the
    cells' heights interpolated bilinearly between their centres; NaN where one of the four
    cells around is unseen or off the grid."""
    g = height_map.grid
    a, b, _ = g.coordinates(p_W)
    u, v = a / g.cell - 0.5, b / g.cell - 0.5
    i, j = np.floor(u).astype(int), np.floor(v).astype(int)
    tu, tv = u - i, v - j
    inside = (i >= 0) & (i < g.shape[0] - 1) & (j >= 0) & (j < g.shape[1] - 1)
    i, j = np.where(inside, i, 0), np.where(inside, j, 0)
    h = height_map.heights()
    out = ((1 - tu) * (1 - tv) * h[i, j] + tu * (1 - tv) * h[i + 1, j]
           + (1 - tu) * tv * h[i, j + 1] + tu * tv * h[i + 1, j + 1])
    return np.where(inside, out, np.nan)
