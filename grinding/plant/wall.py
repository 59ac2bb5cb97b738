"""The wall: its shapes, pose and hydroelastic contact.

An analytic shape is a function ``wall -> [Piece]`` of compliant geometries; Drake's
pressure field inside a compliant shape rises as ``E * depth / depth_scale`` (half the
box's smallest side; the smaller of the cylinder's radius and half its length), so
``E = pressure_stiffness * stiffness_factor * depth_scale`` gives every piece the same
pressure per metre of penetration (measured: tests/test_wall.py). Adding a shape is one
function in ``SHAPES``. The flat wall can carry one feature at ``feature_y`` along its
surface (a hole, a step, its edge, or a change of stiffness), built from several boxes.

A ``mesh`` wall is a rigid hydroelastic surface mesh (any OBJ, open or closed) and the
compliance moves into the disc's backing pad (``grinding.plant.world``): no volume mesh to
build, and the contact surface lies on the wall's own triangles, so its normals are the
wall's. ``WallSurface`` gives the plant side the wall's true normal at a point for every
shape, and the mesh's triangles for ray casts (``grinding.plant.wall_mesh``).
"""

import dataclasses as dc

import numpy as np
from pydrake.geometry import (AddCompliantHydroelasticProperties, AddContactMaterial,
                              AddRigidHydroelasticProperties, Box, Cylinder, GeometryId, Mesh,
                              ProximityProperties, Shape)
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import CoulombFriction, MultibodyPlant

from grinding.plant.wall_mesh import WallMesh
from grinding.scenario import MESH_UNITS, Contact, ScenarioError, Wall


def X_W_surface(wall: Wall) -> RigidTransform:
    """Pose of the surface frame: origin at ``surface_point``, +x along the inward normal
    (away from the arm, into the wall), z up before the wall's pitch and yaw."""
    R = RotationMatrix(RollPitchYaw(0.0, np.radians(wall.pitch_deg), np.radians(wall.yaw_deg)))
    return RigidTransform(R, wall.surface_point)


def inward_normal_W(wall: Wall) -> np.ndarray:
    """Unit normal of a flat wall at ``surface_point``, pointing into the wall, in W."""
    return X_W_surface(wall).rotation().matrix()[:, 0]


FACET_SAG = 2e-5
"""m: how far a curved piece's volume mesh may lie inside its true surface, at the middle of
each facet (a chord c sags c^2 / (8 r) on a radius r). The disc sinks 0.44 mm into the
default wall at 90 N, 44 um into a ten times stiffer one; facets that sag as much as that
rock the flat disc from facet to facet, a force ripple at their pitch (50 mm facets on a
0.66 m column sag 0.48 mm: on a 7.7 times stiffer wall, a force error of 4.7 N, against
0.9 N with this sag; docs/design-notes.md, Walls)."""


def chord(radius: float, sag: float = FACET_SAG) -> float:
    """m: the longest chord of a circle of ``radius`` (m) that sags at most ``sag`` (m)."""
    return float(np.sqrt(8.0 * radius * sag))


@dc.dataclass
class Piece:
    """One compliant geometry of the wall, posed in W."""

    shape: Shape
    X_WG: RigidTransform
    depth_scale: float
    """m: the depth at which the pressure reaches E (see the module docstring)."""
    resolution_hint: float
    """m: Drake's edge length for the piece's volume mesh."""
    stiffness_factor: float = 1.0


def _box(wall: Wall, y0, y1, z0, z1, x0=0.0, stiffness_factor=1.0) -> Piece:
    """The part y0..y1, z0..z1 of the surface (surface frame S), x0 behind it, full depth."""
    t = wall.thickness
    size = (t, y1 - y0, z1 - z0)
    X_SG = RigidTransform([x0 + t / 2, (y0 + y1) / 2, (z0 + z1) / 2])
    depth = min(size) / 2
    # A flat piece: 50 mm or less, as deep as its pressure field.
    return Piece(Box(*size), X_W_surface(wall) @ X_SG, depth, min(0.05, depth), stiffness_factor)


def _flat(wall: Wall) -> list[Piece]:
    y, z = wall.width / 2, wall.height / 2
    f = wall.feature_y
    if wall.feature == "none":
        return [_box(wall, -y, y, -z, z)]
    if wall.feature == "edge":
        return [_box(wall, -y, f, -z, z)]
    if wall.feature == "step":
        return [_box(wall, -y, f, -z, z), _box(wall, f, y, -z, z, x0=wall.step_depth)]
    if wall.feature == "stiffness_change":
        return [_box(wall, -y, f, -z, z),
                _box(wall, f, y, -z, z, stiffness_factor=wall.stiffness_factor)]
    h = wall.hole_size / 2  # "hole": a square hole centred at (feature_y, 0)
    return [_box(wall, -y, f - h, -z, z), _box(wall, f + h, y, -z, z),
            _box(wall, f - h, f + h, h, z), _box(wall, f - h, f + h, -z, -h)]


def _cylinder(wall: Wall) -> list[Piece]:
    """A vertical cylinder whose surface passes through surface_point, convex to the arm,
    meshed so that its facets sag at most ``FACET_SAG``."""
    X_SG = RigidTransform([wall.radius, 0.0, 0.0])
    return [Piece(Cylinder(wall.radius, wall.height), X_W_surface(wall) @ X_SG,
                  min(wall.radius, wall.height / 2), min(0.05, chord(wall.radius)))]


SHAPES = {"flat": _flat, "cylinder": _cylinder}

_COLOUR = np.array([0.8, 0.78, 0.7, 0.6])


def mesh_scale(wall: Wall) -> float:
    """The factor from a mesh wall's OBJ coordinates to metres (units times scale)."""
    return MESH_UNITS[wall.mesh_units] * wall.mesh_scale


def add_wall(plant: MultibodyPlant, wall: Wall, contact: Contact) -> list[GeometryId]:
    """Registers the wall's collision and visual geometry on the world body."""
    friction = CoulombFriction(contact.static_friction, contact.dynamic_friction)
    if wall.shape == "mesh":
        props = ProximityProperties()
        AddRigidHydroelasticProperties(properties=props)
        AddContactMaterial(friction=friction, properties=props)
        shape, X_WM = Mesh(wall.mesh_file, mesh_scale(wall)), X_W_surface(wall)
        gid = plant.RegisterCollisionGeometry(plant.world_body(), X_WM, shape, "wall_0", props)
        plant.RegisterVisualGeometry(plant.world_body(), X_WM, shape, "wall_0", _COLOUR)
        return [gid]
    ids = []
    for i, piece in enumerate(SHAPES[wall.shape](wall)):
        props = ProximityProperties()
        AddCompliantHydroelasticProperties(
            resolution_hint=piece.resolution_hint,
            hydroelastic_modulus=contact.pressure_stiffness * piece.stiffness_factor
            * piece.depth_scale, properties=props)
        AddContactMaterial(friction=friction, properties=props)
        props.AddProperty("material", "hunt_crossley_dissipation",
                          contact.hunt_crossley_dissipation)
        name = f"wall_{i}"
        ids.append(plant.RegisterCollisionGeometry(plant.world_body(), piece.X_WG, piece.shape,
                                                   name, props))
        plant.RegisterVisualGeometry(plant.world_body(), piece.X_WG, piece.shape, name,
                                     _COLOUR)
    return ids


def _read_mesh(wall: Wall, X_WS: RigidTransform) -> WallMesh:
    """The mesh wall's triangles in W, checked: the surface frame's origin
    (``surface_point``) on the surface, facing the arm (ScenarioError otherwise)."""
    try:
        mesh = WallMesh.from_obj(wall.mesh_file, mesh_scale(wall), X_WS)
    except (RuntimeError, ValueError) as error:
        reason = (str(error).strip().splitlines() or ["unreadable"])[0]
        raise ScenarioError(f"wall.mesh_file = {wall.mesh_file!r}: not a triangle mesh "
                            f"Drake can read ({reason})") from None
    x_W = X_WS.rotation().matrix()[:, 0]
    t, i = mesh.ray_cast(X_WS.translation() - 0.1 * x_W, x_W, 0.2)
    if i < 0 or abs(t - 0.1) > 1e-3:
        raise ScenarioError(f"wall.surface_point = {wall.surface_point!r}: must lie on the "
                            "mesh's surface (its file's origin, within 1 mm)")
    if mesh.normals[i] @ x_W > 0:
        raise ScenarioError(f"wall.mesh_file = {wall.mesh_file!r}: its triangles must wind "
                            "counter-clockwise seen from the arm (normals out of the wall)")
    return mesh


class WallSurface:
    """The wall's true geometry for the plant side (sensors, ground truth): its inward
    normal at a point, and for a mesh wall its triangles (``mesh``, a WallMesh in W).

    ``inward_normal_W(p_W)``: the unit normal into the wall near the point ``p_W``: a flat
    wall's is its surface normal everywhere (its pieces are parallel boxes), a cylinder's
    the horizontal radius through ``p_W``, a mesh's its smooth normal at ``p_W`` on the
    triangle whose centroid is nearest."""

    def __init__(self, wall: Wall):
        self._shape = wall.shape
        self._X_WS = X_W_surface(wall)
        self._n_W = inward_normal_W(wall)
        self._axis_W = self._X_WS @ np.array([wall.radius, 0.0, 0.0])  # a point on the axis
        self._up_W = self._X_WS.rotation().matrix()[:, 2]
        self.mesh = _read_mesh(wall, self._X_WS) if wall.shape == "mesh" else None

    def inward_normal_W(self, p_W) -> np.ndarray:
        if self._shape == "flat":
            return self._n_W
        p_W = np.asarray(p_W, float)
        if self._shape == "cylinder":
            r = self._axis_W - p_W
            r -= np.dot(r, self._up_W) * self._up_W
            return r / np.linalg.norm(r)
        return -self.mesh.smooth_normal(self.mesh.nearest(p_W), p_W)
