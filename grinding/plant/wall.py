"""The wall: its shapes, pose and compliant hydroelastic contact (DESIGN.md section 4).

A shape is a function ``(wall, contact) -> [(Shape, X_WG, depth_scale)]``; Drake's pressure
field inside a compliant shape rises as ``E * depth / depth_scale`` (half the box's thickness,
the cylinder's radius: measured, see tests), so ``E = pressure_stiffness * depth_scale``
gives every shape the same pressure per metre of penetration. Adding a shape is one function
in ``SHAPES``.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import (AddCompliantHydroelasticProperties, AddContactMaterial, Box,
                              Cylinder, GeometryId, ProximityProperties)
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


def _flat(wall: Wall):
    X_WS = X_W_surface(wall)
    X_SG = RigidTransform([wall.thickness / 2, 0.0, 0.0])
    return [(Box(wall.thickness, wall.width, wall.height), X_WS @ X_SG, wall.thickness / 2)]


def _cylinder(wall: Wall):
    """A vertical cylinder whose surface passes through surface_point, convex to the arm."""
    X_WS = X_W_surface(wall)
    X_SG = RigidTransform([wall.radius, 0.0, 0.0])
    return [(Cylinder(wall.radius, wall.height), X_WS @ X_SG, wall.radius)]


SHAPES = {"flat": _flat, "cylinder": _cylinder}


def add_wall(plant: MultibodyPlant, wall: Wall, contact: Contact) -> list[GeometryId]:
    """Registers the wall's collision and visual geometry on the world body."""
    friction = CoulombFriction(contact.static_friction, contact.dynamic_friction)
    ids = []
    for i, (shape, X_WG, depth_scale) in enumerate(SHAPES[wall.shape](wall)):
        props = ProximityProperties()
        AddCompliantHydroelasticProperties(
            resolution_hint=min(0.05, depth_scale), hydroelastic_modulus=
            contact.pressure_stiffness * depth_scale, properties=props)
        AddContactMaterial(friction=friction, properties=props)
        props.AddProperty("material", "relaxation_time", contact.relaxation_time)
        name = f"wall_{i}"
        ids.append(plant.RegisterCollisionGeometry(plant.world_body(), X_WG, shape, name, props))
        plant.RegisterVisualGeometry(plant.world_body(), X_WG, shape, name,
                                     np.array([0.8, 0.78, 0.7, 0.6]))
    return ids
