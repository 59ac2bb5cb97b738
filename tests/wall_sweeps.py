"""The wall estimator swept over a shipped wall, fed ranges cast on the wall's true geometry.

The tool slides along the scenario's raster (``grinding.planning.raster.passes``, the step-overs
between them included) at the task's top speed, its tcp on the true surface and its axis
along the normal of the plane that fits the surface under the disc (the disc's footprint:
what a flat disc can follow); the radars are cast along the axis every radar sample and the
block is stepped at each sample. Shared by the tests of each wall."""

import dataclasses as dc
import math

import numpy as np
from pydrake.common.value import AbstractValue

from grinding.planning import raster
from grinding.model.robot import disc_radius, make_arm_model, radar_geometry
from grinding.plant.wall import WallSurface, X_W_surface
from grinding.plant.wall_mesh import WallMesh, grid_triangles
from grinding.scenario import load_scenario
from grinding.model.arm_state import ArmState
from grinding.systems.estimation.wall_estimator import WallEstimator

SCENARIOS = "grinding/scenarios/"


def wall_mesh(scenario) -> WallMesh:
    """The wall's triangles in W: the mesh wall's, or a flat wall as two triangles."""
    if scenario.wall.shape == "mesh":
        return WallSurface(scenario.wall).mesh
    assert scenario.wall.shape == "flat" and scenario.wall.feature == "none"
    w, h = scenario.wall.width / 2, scenario.wall.height / 2
    corners = np.array([[0.0, y, z] for y in (-w, w) for z in (-h, h)])
    X = X_W_surface(scenario.wall)
    return WallMesh(corners @ X.rotation().matrix().T + X.translation(), grid_triangles(2, 2))


def footprint(mesh, centre, n0, radius, rings=4):
    """(point on the surface under ``centre`` (m, W), unit inward normal of the plane fitted
    to the surface under a disc of ``radius`` around it), cast along ``n0``."""
    u = np.cross(n0, [0.0, 0.0, 1.0])
    u = u / np.linalg.norm(u) if np.linalg.norm(u) > 1e-6 else np.array([0.0, 1.0, 0.0])
    v = np.cross(n0, u)
    offsets = [(0.0, 0.0)] + [(radius * k / rings * math.cos(a), radius * k / rings * math.sin(a))
                              for k in range(1, rings + 1)
                              for a in np.linspace(0, 2 * math.pi, 6 * k, endpoint=False)]
    starts = np.array([centre + a * u + b * v - 0.3 * n0 for a, b in offsets])
    t, _ = mesh.cast(starts, np.tile(n0, (len(starts), 1)), 0.6)
    hit = np.isfinite(t)
    points = starts[hit] + t[hit, None] * n0
    A = np.c_[points @ u, points @ v, np.ones(len(points))]
    (gu, gv, _), *_ = np.linalg.lstsq(A, points @ n0, rcond=None)
    n = n0 - gu * u - gv * v
    return starts[0] + t[0] * n0, n / np.linalg.norm(n)


def pose(x_T):
    """R_WT with x along ``x_T`` and z as near the world's up as it can be."""
    y = np.cross([0.0, 0.0, 1.0], x_T)
    y /= np.linalg.norm(y)
    return np.c_[x_T, y, np.cross(x_T, y)]


def arm_state(R_WT, p_WT, v_WT):
    z6, z3 = np.zeros(6), np.zeros(3)
    return ArmState(z6, z6, H=np.eye(6), Cv=z6.copy(), tau_g=z6.copy(), R_WT=R_WT,
                    p_WT=p_WT, v_WT=v_WT, J_WT=np.zeros((3, 6)), Jdot_v_WT=z3.copy(),
                    R_WS=np.eye(3), J_WS=np.zeros((6, 6)), R_WP=np.eye(3))


def raster_points(scenario, step):
    """Points (m, W) every ``step`` along the raster's passes and step-overs, in order."""
    lines = raster.passes(scenario.task.area, scenario.task.pass_spacing,
                          scenario.task.overlap)
    corners = [p for line in lines for p in line]
    out = []
    for a, b in zip(corners[:-1], corners[1:]):
        n = max(1, int(round(np.linalg.norm(b - a) / step)))
        out += [a + (b - a) * k / n for k in range(n)]
    return np.array(out + [corners[-1]])


@dc.dataclass
class Sweep:
    t: np.ndarray
    """s, at each radar sample."""
    error_deg: np.ndarray
    """The estimate's normal against the footprint's (NaN with ``axis="tcp"``)."""
    error_tcp_deg: np.ndarray
    """The estimate's normal against the surface's under the tcp."""
    since_accepted_s: np.ndarray
    """The time from the estimator's last return taken in to the last new sample (the
    ranges repeat where the tool slides along an extruded wall)."""
    feature: np.ndarray
    """(samples, 4): its ``feature`` output."""
    misfit: np.ndarray
    """m."""
    ranges: np.ndarray


def cast_chunks(mesh, origins, directions, max_range, chunk=64):
    """``mesh.cast`` of many rays, in chunks of rays near each other (small boxes)."""
    return np.concatenate([mesh.cast(origins[i:i + chunk], directions[i:i + chunk],
                                     max_range)[0] for i in range(0, len(origins), chunk)])


def sweep(name, axis="tcp", **overrides) -> Sweep:
    """The WallEstimator over ``grinding/scenarios/<name>.yaml``'s raster (ideal radars,
    ``overrides`` its arguments), the tool's axis along the surface's normal under the tcp
    or, with ``axis="footprint"``, along the footprint's normal."""
    scenario = load_scenario(SCENARIOS + f"{name}.yaml")
    mesh = wall_mesh(scenario)
    setback, yz = radar_geometry(make_arm_model(scenario.arm))
    c, radars = scenario.controller, scenario.sensors.radars
    period, speed = radars.sample_period, scenario.task.v_max
    arguments = dict(range_noise_std=radars.noise_std, curvature_max=c.wall_curvature_max,
                     memory_s=c.estimation.wall_memory_s,
                     outlier_sigmas=c.estimation.outlier_sigmas, sample_delay_s=0.0,
                     max_range=radars.max_range, control_period_s=c.control_period)
    block = WallEstimator(setback, yz, **{**arguments, **overrides})
    context = block.CreateDefaultContext()
    # The path's geometry first, all of it: tcp points, normals, the radars' ranges.
    n0 = raster.normal(scenario.task.area, [0.0, 0.0, 0.0])
    centres = raster_points(scenario, speed * period)
    k = len(centres)
    t_hit = cast_chunks(mesh, centres - 0.3 * n0, np.tile(n0, (k, 1)), 0.6)
    p_WT = centres + (t_hit - 0.3)[:, None] * n0
    n_tcp = np.array([-mesh.smooth_normal(mesh.nearest(p), p) for p in p_WT])
    n_fp = (np.array([footprint(mesh, p, n0, disc_radius())[1] for p in centres])
            if axis == "footprint" else np.full((k, 3), np.nan))
    R_WT = np.array([pose(n) for n in (n_fp if axis == "footprint" else n_tcp)])
    o = p_WT[:, None] + np.einsum("kij,rj->kri", R_WT, np.c_[np.full(4, -setback), yz])
    ranges = cast_chunks(mesh, o.reshape(-1, 3), np.repeat(R_WT[:, :, 0], 4, axis=0),
                         radars.max_range, chunk=256).reshape(k, 4)
    v_WT = np.gradient(centres, axis=0)
    v_WT *= speed / np.maximum(np.linalg.norm(v_WT, axis=1), 1e-12)[:, None]
    # Then the block, at each sample.
    fixed = block.GetInputPort("arm_state").FixValue(
        context, AbstractValue.Make(arm_state(R_WT[0], p_WT[0], v_WT[0])))
    rows, t_new = [], 0.0
    for i in range(k):
        context.SetTime(i * period)
        block.GetInputPort("ranges").FixValue(context, ranges[i])
        fixed.GetMutableData().set_value(arm_state(R_WT[i], p_WT[i], v_WT[i]))
        context.SetDiscreteState(block.EvalUniquePeriodicDiscreteUpdate(context))
        normal = block.GetOutputPort("normal").Eval(context)
        t_last = context.get_discrete_state(0).get_value()[66]
        if i == 0 or not np.array_equal(ranges[i], ranges[i - 1]):
            t_new = i * period  # the last sample that differed from the one before
        rows.append((_angle(normal, n_fp[i]), _angle(normal, n_tcp[i]), max(0.0, t_new - t_last),
                     block.GetOutputPort("feature").Eval(context).copy(),
                     block.GetOutputPort("misfit").Eval(context)[0]))
    error, error_tcp, since, feature, misfit = map(np.array, zip(*rows))
    return Sweep(np.arange(k) * period, error, error_tcp, since, feature, misfit, ranges)


def _angle(a, b) -> float:
    """deg between unit vectors (NaN if either is)."""
    return math.degrees(math.acos(min(1.0, float(a @ b))))
