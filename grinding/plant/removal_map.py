"""Ground truth of what the disc removed: a depth map over the wall, by Preston's law.

For metrics and figures only; the controller never reads it.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.plant import ContactResults, MultibodyPlant
from pydrake.systems.framework import LeafSystem

from grinding.model.robot import TCP_FRAME, TOOL_BODY
from grinding.scenario import Scenario


def preston_coefficient(force: float, feed: float, omega: float, radius: float,
                        depth_of_cut: float) -> float:
    """k_p (1/Pa) such that Preston's law over a flat disc removes eq. (24)'s MRR.

    At the operating point the disc of ``radius`` (m) lies flat on a flat wall, pressed by
    ``force`` (N) at the uniform pressure p = F / (pi R^2), spinning at ``omega`` (rad/s)
    and fed at ``feed`` (m/s); eq. (24) removes MRR_tan = v d b (m^3/s) with b the disc's
    diameter and d the ``depth_of_cut`` (m). Preston's removal rate over the disc is
    k_p p I, I = integral over the disc of |omega x r + v| dA (m^3/s; ~ 2/3 pi omega R^3,
    the feed adds 2e-6 of it at 0.1 m/s), so k_p = MRR / (p I)."""
    r = (np.arange(400) + 0.5) / 400 * radius
    theta = (np.arange(720) + 0.5) / 720 * 2 * np.pi
    R, T = np.meshgrid(r, theta)
    # Spin about z, feed along x: v = omega r e_theta + feed e_x.
    speed = np.hypot(feed - omega * R * np.sin(T), omega * R * np.cos(T))
    integral = np.sum(speed * R) * (radius / 400) * (2 * np.pi / 720)
    pressure = force / (np.pi * radius**2)
    return feed * depth_of_cut * 2 * radius / (pressure * integral)


@dc.dataclass(frozen=True)
class Grid:
    """Square cells on a plane: cell (i, j) spans [i, i + 1) x [j, j + 1) cells from
    ``corner_W`` along ``u_W`` and ``v_W`` (unit, perpendicular)."""

    corner_W: np.ndarray
    u_W: np.ndarray
    v_W: np.ndarray
    cell: float
    """m."""
    shape: tuple[int, int]


def fan_triangles(face_data) -> np.ndarray:
    """(k, 3) vertex indices of a polygon mesh's faces cut into fans, from its face data
    ``[n, v_0 .. v_n-1, n, ...]`` (a list, as Drake returns it)."""
    starts, i, size = [], 0, len(face_data)
    while i < size:
        starts.append(i)
        i += face_data[i] + 1
    data = np.asarray(face_data, dtype=np.int64)
    starts = np.asarray(starts, dtype=np.int64)
    per_face = data[starts] - 2
    face = np.repeat(np.arange(len(starts)), per_face)
    j = np.arange(per_face.sum()) - np.repeat(np.cumsum(per_face) - per_face, per_face)
    first = starts[face] + 1
    return np.stack([data[first], data[first + 1 + j], data[first + 2 + j]], axis=1)


def rasterize(grid: Grid, p_W: np.ndarray, values: np.ndarray, triangles: np.ndarray):
    """The cells whose centre falls inside a triangle, projected along the plane's normal.

    Returns (cells (m,) flat indices i n_v + j, points (m, 3) on the triangles, m in W,
    values (m,) interpolated); a centre on an edge shared by two triangles counts once."""
    n_u, n_v = grid.shape
    q = (p_W - grid.corner_W) @ np.stack([grid.u_W, grid.v_W], axis=1) / grid.cell - 0.5
    corners = q[triangles]  # (k, 3, 2), cell centres at whole numbers
    a = corners[:, 0]
    d, e = corners[:, 1] - a, corners[:, 2] - a
    det = d[:, 0] * e[:, 1] - d[:, 1] * e[:, 0]
    lo = np.maximum(np.ceil(corners.min(axis=1)), 0).astype(np.int64)
    hi = np.minimum(np.floor(corners.max(axis=1)), [n_u - 1, n_v - 1]).astype(np.int64)
    width = np.maximum(hi - lo + 1, 0)
    count = np.where(np.abs(det) > 1e-12, width[:, 0] * width[:, 1], 0)
    k = np.repeat(np.arange(len(triangles)), count)
    local = np.arange(k.size) - np.repeat(np.cumsum(count) - count, count)
    i = lo[k, 0] + local // width[k, 1]
    j = lo[k, 1] + local % width[k, 1]
    r0, r1 = i - a[k, 0], j - a[k, 1]
    l1 = (r0 * e[k, 1] - r1 * e[k, 0]) / det[k]
    l2 = (d[k, 0] * r1 - d[k, 1] * r0) / det[k]
    eps = 1e-9  # a centre on a shared edge is in one triangle at least (roundoff)
    inside = (l1 >= -eps) & (l2 >= -eps) & (l1 + l2 <= 1 + eps)
    cells, first = np.unique((i * n_v + j)[inside], return_index=True)
    k, l1, l2 = k[inside][first], l1[inside][first], l2[inside][first]
    weights = np.stack([1.0 - l1 - l2, l1, l2], axis=1)
    corner_ids = triangles[k]
    points = np.einsum("mc,mcx->mx", weights, p_W[corner_ids])
    return cells, points, np.einsum("mc,mc->m", weights, values[corner_ids])


def preston_rates(grid: Grid, p_W, pressure, triangles, *, p_tcp, w_disc, v_tcp,
                  preston_k: float):
    """(cells, dh/dt (m/s)): Preston's law at the cell centres a contact surface covers.

    The surface: vertices ``p_W`` (m, W), their ``pressure`` (Pa) and ``triangles``
    (vertex indices). The disc turns at ``w_disc`` (rad/s, W: its spin plus the tool's
    rotation) about the tcp ``p_tcp`` (m), which moves at ``v_tcp`` (m/s): the disc's
    velocity against the wall at x is w_disc x (x - p_tcp) + v_tcp."""
    cells, x, p = rasterize(grid, p_W, np.maximum(pressure, 0.0), triangles)
    v_rel = np.cross(w_disc, x - p_tcp) + v_tcp
    return cells, preston_k * p * np.linalg.norm(v_rel, axis=1)


class RemovalMap(LeafSystem):
    """Material removed per wall cell, from the disc's hydroelastic contact surface itself.

    Preston's law at each point x of the contact surface: the wall wears at

        dh/dt = k_p p(x) |v_rel(x)|                                           [m/s]

    p the contact pressure (Pa, the surface's pressure field), v_rel the disc's velocity
    against the wall at x: its spin at ``omega`` about the disc axis x_T,
    omega x_T x (x - p_tcp), plus the tool's own motion there (the feed). k_p (1/Pa) comes
    from ``preston_coefficient``.

    The map is ``grid``'s cells on the area's plane; a cell's depth is sampled at its
    centre, projected along the plane's normal onto the contact surface. Every
    ``sample_period`` the surface's polygons are cut into fans and rasterized onto the cell
    centres (``rasterize``: pressure and position interpolated in each triangle), and
    depth += rate (t_k - t_k-1), the exact time since the last sample (rectangle rule). At
    0.1 m/s the disc moves 1 mm in 10 ms, a fifth of a 5 mm cell, and a cell's pass under
    the disc lasts ~1.8 s: ~180 samples.

    Discrete state: [depth (cells, m), when each cell first reached ``target_depth``
    (cells, s; NaN until then), the last sample's time (s)], cells in row-major order
    (i along u, j along v). ``removal(context)`` returns them as arrays.

    .. pydrake_system::

        name: RemovalMap
        input_ports:
        - contact_results
        - body_poses
        - body_spatial_velocities
    """

    def __init__(self, plant: MultibodyPlant, disc_id, grid: Grid, *, preston_k: float,
                 omega: float, target_depth: float, sample_period: float):
        super().__init__()
        self._tool = int(plant.GetBodyByName(TOOL_BODY).index())
        self._p_ToTcp = plant.GetFrameByName(TCP_FRAME).GetFixedPoseInBodyFrame().translation()
        self._disc_id = disc_id
        self.grid = grid
        self._k = preston_k
        self._omega = omega
        self._target = target_depth
        self._n = grid.shape[0] * grid.shape[1]
        self._contact = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults()))
        self._poses = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()] * plant.num_bodies()))
        self._velocities = self.DeclareAbstractInputPort(
            "body_spatial_velocities", plant.get_body_spatial_velocities_output_port().Allocate())
        self._state = self.DeclareDiscreteState(
            np.r_[np.zeros(self._n), np.full(self._n, np.nan), 0.0])
        self.DeclarePeriodicDiscreteUpdateEvent(sample_period, 0.0, self._sample)

    def depth_rate(self, context):
        """(cells, rates m/s) of the contact now: Preston's law at the cell centres the
        contact surface covers."""
        results = self._contact.Eval(context)
        empty = np.zeros(0, np.int64), np.zeros(0)
        surfaces = [s for s in (results.hydroelastic_contact_info(i).contact_surface()
                                for i in range(results.num_hydroelastic_contacts()))
                    if self._disc_id in (s.id_M(), s.id_N())]
        if not surfaces:
            return empty
        X_WTo = self._poses.Eval(context)[self._tool]
        V = self._velocities.Eval(context)[self._tool]
        p_tcp = X_WTo @ self._p_ToTcp
        w = V.rotational() + self._omega * X_WTo.rotation().matrix()[:, 0]
        v_tcp = V.translational() + np.cross(V.rotational(), p_tcp - X_WTo.translation())
        cells, rates = [], []
        for surface in surfaces:
            mesh, field = surface.poly_mesh_W(), surface.poly_e_MN()
            p_W = np.array([mesh.vertex(v) for v in range(mesh.num_vertices())])
            pressure = np.array([field.EvaluateAtVertex(v) for v in range(len(p_W))])
            c, r = preston_rates(self.grid, p_W, pressure, fan_triangles(mesh.face_data()),
                                 p_tcp=p_tcp, w_disc=w, v_tcp=v_tcp, preston_k=self._k)
            cells.append(c)
            rates.append(r)
        return np.concatenate(cells), np.concatenate(rates)

    def _sample(self, context, state):
        x = context.get_discrete_state(self._state).get_value().copy()
        t = context.get_time()
        cells, rates = self.depth_rate(context)
        if cells.size:
            n = self._n
            depth, reached = x[:n], x[n:2 * n]
            np.add.at(depth, cells, rates * (t - x[-1]))  # two surfaces may share a cell
            done = cells[(depth[cells] >= self._target) & np.isnan(reached[cells])]
            reached[done] = t
        x[-1] = t
        state.get_mutable_vector(self._state).set_value(x)

    def removal(self, context) -> dict:
        """The map in ``context``: ``depth`` (n_u x n_v, m) and ``t_reached`` (s, NaN where
        the target depth was not reached), with the grid's geometry."""
        x = context.get_discrete_state(self._state).get_value()
        n, g = self._n, self.grid
        return dict(depth=x[:n].reshape(g.shape).copy(),
                    t_reached=x[n:2 * n].reshape(g.shape).copy(),
                    corner_W=g.corner_W, u_W=g.u_W, v_W=g.v_W, cell=g.cell,
                    target_depth=self._target, preston_k=self._k)


def make_removal_map(plant: MultibodyPlant, disc_id, disc_radius: float,
                     scenario: Scenario) -> RemovalMap:
    """The map of ``scenario``'s area, the disc's reach around it included: its cells cover
    the area, the passes' overlap and the disc's radius beyond, and two cells more; k_p
    calibrated at the scenario's operating point (task.force, task.v_max,
    disturbance.omega_0 and depth_of_cut, this disc)."""
    task, removal = scenario.task, scenario.removal
    u, v = (np.asarray(e, float) / np.linalg.norm(e) for e in (task.area.along,
                                                               task.area.across))
    cell = removal.cell_size
    reach_u = task.overlap + disc_radius + 2 * cell
    reach_v = disc_radius + 2 * cell
    size = np.array([np.linalg.norm(task.area.along) + 2 * reach_u,
                     np.linalg.norm(task.area.across) + 2 * reach_v])
    corner = np.asarray(task.area.origin, float) - reach_u * u - reach_v * v
    grid = Grid(corner, u, v, cell, tuple(int(s) for s in np.ceil(size / cell)))
    d = scenario.disturbance
    k = preston_coefficient(task.force, task.v_max, d.omega_0, disc_radius, d.depth_of_cut)
    return RemovalMap(plant, disc_id, grid, preston_k=k, omega=d.omega_0,
                      target_depth=task.target_depth, sample_period=removal.sample_period)
