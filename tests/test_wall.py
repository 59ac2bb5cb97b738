"""The wall's compliant geometry (grinding.plant.wall): a column presses the disc as a round
column, wherever around it the disc stands."""

import dataclasses as dc

import numpy as np
import pytest
from pydrake.geometry import AddRigidHydroelasticProperties, Cylinder, ProximityProperties
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.framework import DiagramBuilder

from grinding.model.robot import disc_radius
from grinding.plant.wall import X_W_surface, add_wall, chord
from grinding.scenario import Scenario

DISC_RADIUS = disc_radius()
"""m: a rigid flat disc of the tool's radius (from its model) presses the wall."""
DISC_LENGTH = 0.02
"""m: the test disc's thickness (any: only its face touches)."""


def _wall_and_disc(wall, contact):
    """A plant of ``wall`` and a free rigid disc; its context; the disc body."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.0,
                                                      contact_model="hydroelastic"), builder)
    add_wall(plant, wall, contact)
    disc = plant.AddRigidBody("disc", SpatialInertia.SolidCylinderWithMass(
        1.0, DISC_RADIUS, DISC_LENGTH, [0, 0, 1]))
    props = ProximityProperties()
    AddRigidHydroelasticProperties(0.005, props)
    plant.RegisterCollisionGeometry(disc, RigidTransform(), Cylinder(DISC_RADIUS, DISC_LENGTH),
                                    "disc", props)
    plant.Finalize()
    context = plant.GetMyMutableContextFromRoot(builder.Build().CreateDefaultContext())
    return plant, context, disc


def _pressed_disc(wall, contact, depth, angles):
    """N, m: the contact force on a rigid flat disc tangent to the column ``wall`` at each
    angle around its axis (rad, 0 at ``surface_point``), its face ``depth`` (m) inside the
    true surface; and the centre of pressure's distance from the tangent line."""
    plant, context, disc = _wall_and_disc(wall, contact)
    axis = X_W_surface(wall) @ np.array([wall.radius, 0.0, 0.0])
    forces, offsets = [], []
    for phi in angles:
        out = RotationMatrix.MakeZRotation(phi) @ np.array([-1.0, 0.0, 0.0])  # to the arm
        centre = axis + (wall.radius - depth + DISC_LENGTH / 2) * out
        plant.SetFreeBodyPose(context, disc, RigidTransform(
            RotationMatrix.MakeFromOneVector(out, 2), centre))
        results = plant.get_contact_results_output_port().Eval(context)
        assert results.num_hydroelastic_contacts() == 1
        info = results.hydroelastic_contact_info(0)
        forces.append(np.linalg.norm(info.F_Ac_W().translational()))
        off = info.contact_surface().centroid() - (axis + wall.radius * out)
        offsets.append(np.linalg.norm(off - (off @ out) * out))
    return np.array(forces), np.array(offsets)


def _line_contact_force(radius, stiffness, depth):
    """N: a flat disc pressed ``depth`` into a round column of ``radius``, the pressure
    ``stiffness`` times the local penetration d - y^2 / (2 r) over the strip it reaches."""
    half_width = np.sqrt(2 * radius * depth)
    y = np.linspace(-half_width, half_width, 20001)
    sink = depth - y**2 / (2 * radius)
    return stiffness * np.trapezoid(sink * 2 * np.sqrt(DISC_RADIUS**2 - y**2), y)


@pytest.mark.parametrize("radius", [0.1, 0.66, 2.0])
def test_a_column_presses_the_disc_alike_all_around_it(radius):
    scenario = Scenario()
    wall = dc.replace(scenario.wall, shape="cylinder", radius=radius)
    depth = 1e-3
    # Four facets' pitch at least, in steps much finer than one facet.
    angles = np.linspace(0.0, 4 * min(0.05, chord(radius)) / radius, 41)
    forces, offsets = _pressed_disc(wall, scenario.contact, depth, angles)
    expected = _line_contact_force(radius, scenario.contact.pressure_stiffness, depth)
    # Drake's linear pressure field on tetrahedra: a few per cent from the ideal strip.
    assert np.all(np.abs(forces / expected - 1) < 0.03), (forces.min(), forces.max(), expected)
    assert np.ptp(forces) < 0.01 * expected
    assert offsets.max() < 1e-4


def test_a_flat_wall_presses_the_disc_by_its_pressure_stiffness():
    scenario = Scenario()
    plant, context, disc = _wall_and_disc(scenario.wall, scenario.contact)
    X_WS = X_W_surface(scenario.wall)
    out = -X_WS.rotation().matrix()[:, 0]
    depth = 4e-4
    plant.SetFreeBodyPose(context, disc, RigidTransform(
        RotationMatrix.MakeFromOneVector(out, 2),
        X_WS.translation() + (DISC_LENGTH / 2 - depth) * out))
    info = plant.get_contact_results_output_port().Eval(context).hydroelastic_contact_info(0)
    expected = scenario.contact.pressure_stiffness * depth * np.pi * DISC_RADIUS**2
    assert np.linalg.norm(info.F_Ac_W().translational()) == pytest.approx(expected, rel=0.03)
