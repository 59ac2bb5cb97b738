"""The wall: its shapes, pose and compliant hydroelastic contact (DESIGN.md section 4).

A shape is a function ``wall -> [Piece]``; Drake's pressure field inside a compliant shape
rises as ``E * depth / depth_scale`` (half the box's smallest side, the cylinder's radius:
measured, see tests), so ``E = pressure_stiffness * stiffness_factor * depth_scale`` gives
every piece the same pressure per metre of penetration. Adding a shape is one function in
``SHAPES``. The flat wall can carry one feature at ``feature_y`` along its surface (a
hole, a step, its edge, or a change of stiffness), built from several boxes.
"""

import dataclasses as dc

import numpy as np
from pydrake.geometry import (AddCompliantHydroelasticProperties, AddContactMaterial, Box,
                              Cylinder, GeometryId, ProximityProperties, Shape)
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import CoulombFriction, MultibodyPlant

from grinding.scenario import Contact, Wall


def X_W_surface(wall: Wall) -> RigidTransform:
    """Pose of the surface frame: origin at ``surface_point``, +x along the inward normal
    (away from the arm, into the wall), z up before the wall's pitch and yaw."""
    R = RotationMatrix(RollPitchYaw(0.0, np.radians(wall.pitch_deg), np.radians(wall.yaw_deg)))
    return RigidTransform(R, wall.surface_point)


def inward_normal_W(wall: Wall) -> np.ndarray:
    """Unit normal of a flat wall at ``surface_point``, pointing into the wall, in W."""
    return X_W_surface(wall).rotation().matrix()[:, 0]


@dc.dataclass
class Piece:
    """One compliant geometry of the wall, posed in W."""

    shape: Shape
    X_WG: RigidTransform
    depth_scale: float
    """m: the depth at which the pressure reaches E (see the module docstring)."""
    stiffness_factor: float = 1.0


def _box(wall: Wall, y0, y1, z0, z1, x0=0.0, stiffness_factor=1.0) -> Piece:
    """The part y0..y1, z0..z1 of the surface (surface frame S), x0 behind it, full depth."""
    t = wall.thickness
    size = (t, y1 - y0, z1 - z0)
    X_SG = RigidTransform([x0 + t / 2, (y0 + y1) / 2, (z0 + z1) / 2])
    return Piece(Box(*size), X_W_surface(wall) @ X_SG, min(size) / 2, stiffness_factor)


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
    """A vertical cylinder whose surface passes through surface_point, convex to the arm."""
    X_SG = RigidTransform([wall.radius, 0.0, 0.0])
    return [Piece(Cylinder(wall.radius, wall.height), X_W_surface(wall) @ X_SG, wall.radius)]


SHAPES = {"flat": _flat, "cylinder": _cylinder}


def add_wall(plant: MultibodyPlant, wall: Wall, contact: Contact) -> list[GeometryId]:
    """Registers the wall's collision and visual geometry on the world body."""
    friction = CoulombFriction(contact.static_friction, contact.dynamic_friction)
    ids = []
    for i, piece in enumerate(SHAPES[wall.shape](wall)):
        props = ProximityProperties()
        AddCompliantHydroelasticProperties(
            resolution_hint=min(0.05, piece.depth_scale),
            hydroelastic_modulus=contact.pressure_stiffness * piece.stiffness_factor
            * piece.depth_scale, properties=props)
        AddContactMaterial(friction=friction, properties=props)
        props.AddProperty("material", "hunt_crossley_dissipation",
                          contact.hunt_crossley_dissipation)
        name = f"wall_{i}"
        ids.append(plant.RegisterCollisionGeometry(plant.world_body(), piece.X_WG, piece.shape,
                                                   name, props))
        plant.RegisterVisualGeometry(plant.world_body(), piece.X_WG, piece.shape, name,
                                     np.array([0.8, 0.78, 0.7, 0.6]))
    return ids
