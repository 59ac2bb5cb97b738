"""One builder for the simulated world: the arm, the wall, contact and the sensors.

``build_world(scenario)`` returns a Diagram named ``world`` around a MultibodyPlant and its
SceneGraph, with named ports:

- inputs: ``actuation`` (6, N m, the arm's joints base to flange), ``disc_torque`` (1,
  N m about +x_T: the grinding reaction torque applied to the tool);
- sensor outputs, what the controller may read: ``measured_state`` (12: encoders, rad and
  rad/s), ``wrench`` (6: F/T sensor, [N m; N] in the sensor frame), ``ranges`` (4: radars, m);
- ground truth, for the grinding process, metrics and visualisation only: ``arm_state``,
  ``contact_results``, ``body_poses``, ``query_object``, ``v_tool``, ``a_tool``, ``f_norm``,
  ``contact_area``, ``contact_truth`` (see ``ContactMonitor``).

When the task has an area, the world also holds ``removal_map``
(``grinding.plant.removal_map.RemovalMap``), whose state is the depth ground over it.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import (AddCompliantHydroelasticProperties, CollisionFilterDeclaration,
                              GeometrySet, ProximityProperties, RoleAssign)
from pydrake.multibody.plant import (AddMultibodyPlant, CoulombFriction, MultibodyPlant,
                                     MultibodyPlantConfig)
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, MatrixGain

from grinding.model.operating_point import seeds
from grinding.model.robot import DISC_GEOMETRY, TOOL_BODY, add_arm, arm_joints
from grinding.plant.contact_monitor import ContactMonitor
from grinding.plant.encoders import JointEncoders
from grinding.plant.force_torque_sensor import ForceTorqueSensor
from grinding.plant.grinding_process import DiscTorqueApplier, ToolMotion
from grinding.plant.radars import Radars
from grinding.plant.removal_map import make_removal_map
from grinding.plant.tool_state import ToolState
from grinding.plant.wall import WallSurface, add_wall
from grinding.scenario import Scenario

# "similar": SAP's solver with Hunt-Crossley dissipation. The "sap" approximation's linear
# model chattered when the disc slid on a 10x stiffer wall (0 <-> 220 N under a steady
# 90 N push, no controller); "similar" and "lagged" slid at 89.6 +- 0.1 N.
PLANT_CONFIG = dict(discrete_contact_approximation="similar",
                    contact_model="hydroelastic_with_fallback")


def disc_geometry_id(plant: MultibodyPlant):
    """The GeometryId of the grinding disc's collision geometry."""
    for gid in plant.GetCollisionGeometriesForBody(plant.GetBodyByName(TOOL_BODY)):
        return gid
    raise RuntimeError(f"the tool has no collision geometry {DISC_GEOMETRY!r}")


def set_disc_contact(plant, scene_graph, disc_id, scenario: Scenario) -> None:
    """Gives the disc the scenario's friction, so the pair's coefficient is the scenario's
    (Drake combines two coefficients as 2 mu1 mu2 / (mu1 + mu2)), and its mesh resolution
    hint (the disc's tessellation, the contact's main cost); against a rigid mesh wall it
    also makes the disc's backing pad compliant, with the wall's pressure stiffness.

    The pad is the disc's collision cylinder (urdf/grinding_tool.urdf: disc and
    pad, 20 mm): Drake's pressure field in a compliant cylinder rises as ``E * depth / (length / 2)``
    from its face, so ``E = pressure_stiffness * length / 2`` presses like the compliant
    box (tests/test_mesh_wall.py), and 10 mm of field leaves room for the 2.8 mm a 5 mm
    wave's crest sinks the pad at 90 N."""
    contact = scenario.contact
    inspector = scene_graph.model_inspector()
    props = ProximityProperties(inspector.GetProximityProperties(disc_id))
    props.UpdateProperty("material", "coulomb_friction",
                         CoulombFriction(contact.static_friction, contact.dynamic_friction))
    hint = contact.disc_resolution_hint
    props.UpdateProperty("hydroelastic", "resolution_hint", hint)
    if scenario.wall.shape == "mesh":
        for name in ("compliance_type", "resolution_hint"):
            props.RemoveProperty("hydroelastic", name)
        modulus = contact.pressure_stiffness * inspector.GetShape(disc_id).length() / 2
        AddCompliantHydroelasticProperties(resolution_hint=hint, hydroelastic_modulus=modulus,
                                           properties=props)
        props.AddProperty("material", "hunt_crossley_dissipation",
                          contact.hunt_crossley_dissipation)
    scene_graph.AssignRole(plant.get_source_id(), disc_id, props, RoleAssign.kReplace)


def _filter_arm_against_mesh(plant, scene_graph, arm, disc_id, wall_ids) -> None:
    """Drake's point contact (the arm's links) sees a mesh as its convex hull, which fills
    an inside corner's air; only the disc touches a mesh wall (hydroelastic, the real
    triangles). The links stay >= 0.22 m behind the disc face."""
    links = GeometrySet([gid for body in plant.GetBodyIndices(arm)
                         for gid in plant.GetCollisionGeometriesForBody(plant.get_body(body))
                         if gid != disc_id])
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeBetween(links, GeometrySet(wall_ids)))


def _add_removal_map(builder, plant, scene_graph, disc_id, scenario: Scenario):
    """The ground-truth removal map of the task's area (its body_poses left to wire)."""
    radius = scene_graph.model_inspector().GetShape(disc_id).radius()
    removal = builder.AddNamedSystem("removal_map", make_removal_map(
        plant, disc_id, radius, scenario))
    builder.Connect(plant.get_contact_results_output_port(),
                    removal.GetInputPort("contact_results"))
    builder.Connect(plant.get_body_spatial_velocities_output_port(),
                    removal.GetInputPort("body_spatial_velocities"))
    return removal


def joint_order(plant: MultibodyPlant, arm) -> tuple:
    """(P_x, P_u): the arm's state [q; v] in joint order (its joints base to flange,
    ``arm_joints``) is P_x times its model instance's state (12 x 12), and the instance's
    actuation input is P_u times the torques in joint order (6 x 6); None where it is the
    identity (the project's arm: no block between)."""
    joints = arm_joints(plant)
    dofs = [plant.get_joint(i) for i in plant.GetJointIndices(arm)]
    q = sorted(k for d in dofs for k in range(d.position_start(),
                                                d.position_start() + d.num_positions()))
    v = sorted(k for d in dofs for k in range(d.velocity_start(),
                                                d.velocity_start() + d.num_velocities()))
    P_x = np.eye(len(q) + len(v))[[q.index(j.position_start()) for j in joints]
                                  + [len(q) + v.index(j.velocity_start()) for j in joints]]
    names = [j.name() for j in joints]
    P_u = np.eye(len(joints))[[names.index(plant.get_joint_actuator(a).joint().name())
                               for a in plant.GetJointActuatorIndices(arm)]]
    return tuple(None if np.array_equal(P, np.eye(len(P))) else P for P in (P_x, P_u))


def build_world(scenario: Scenario) -> Diagram:
    """The world Diagram of ``scenario`` (see the module docstring for its ports)."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=scenario.plant.time_step, **PLANT_CONFIG), builder)
    arm, tool = add_arm(plant, scenario.arm)
    wall = WallSurface(scenario.wall)  # reads and checks a mesh before Drake does
    wall_ids = add_wall(plant, scenario.wall, scenario.contact)
    plant.Finalize()
    disc_id = disc_geometry_id(plant)
    set_disc_contact(plant, scene_graph, disc_id, scenario)
    # The tool never collides with its own arm (the models are separate files).
    robot = [plant.get_body(b) for m in (arm, tool) for b in plant.GetBodyIndices(m)]
    scene_graph.collision_filter_manager().Apply(CollisionFilterDeclaration().ExcludeWithin(
        plant.CollectRegisteredGeometries(robot)))
    if wall.mesh is not None:
        _filter_arm_against_mesh(plant, scene_graph, arm, disc_id, wall_ids)
    arm_state, actuation = _in_joint_order(builder, plant, arm)
    sensors = _add_sensors(builder, plant, scene_graph, arm_state, wall_ids, wall, scenario)
    monitor, tool_motion, applier = _add_tool_blocks(builder, plant, disc_id, wall, sensors)
    if scenario.task.area is not None:
        removal = _add_removal_map(builder, plant, scene_graph, disc_id, scenario)
        builder.Connect(plant.get_body_poses_output_port(), removal.GetInputPort("body_poses"))

    builder.ExportInput(actuation, "actuation")
    builder.ExportInput(applier.GetInputPort("torque"), "disc_torque")
    for name, port in (("measured_state", sensors["encoders"].GetOutputPort("measured_state")),
                       ("wrench", sensors["ft"].GetOutputPort("wrench")),
                       ("ranges", sensors["radars"].GetOutputPort("ranges")),
                       ("arm_state", arm_state),
                       ("contact_results", plant.get_contact_results_output_port()),
                       ("body_poses", plant.get_body_poses_output_port()),
                       ("query_object", scene_graph.get_query_output_port()),
                       ("contact_truth", monitor.GetOutputPort("contact"))):
        builder.ExportOutput(port, name)
    parts = builder.AddNamedSystem("tool_motion_parts", Demultiplexer(
        list(ToolMotion.SIZES.values())))
    builder.Connect(tool_motion.GetOutputPort("tool_motion"), parts.get_input_port())
    for i, name in enumerate(ToolMotion.SIZES):
        builder.ExportOutput(parts.get_output_port(i), name)
    world = builder.Build()
    world.set_name("world")
    return world


def _in_joint_order(builder, plant, arm) -> tuple:
    """(the arm's state output, its actuation input), in joint order (``joint_order``)."""
    P_x, P_u = joint_order(plant, arm)
    arm_state = plant.get_state_output_port(arm)
    if P_x is not None:
        order = builder.AddNamedSystem("arm_state_in_joint_order", MatrixGain(P_x))
        builder.Connect(arm_state, order.get_input_port())
        arm_state = order.get_output_port()
    actuation = plant.get_actuation_input_port(arm)
    if P_u is not None:
        order = builder.AddNamedSystem("actuation_in_actuator_order", MatrixGain(P_u))
        builder.Connect(order.get_output_port(), actuation)
        actuation = order.get_input_port()
    return arm_state, actuation


def _add_sensors(builder, plant, scene_graph, arm_state, wall_ids, wall, scenario) -> dict:
    """The encoders, the F/T sensor and the radars, each on its own random stream
    (``grinding.model.operating_point.seeds``) and under the scenario's faults."""
    sensors, seed = scenario.sensors, seeds(scenario.seed)
    encoders = builder.AddNamedSystem("joint_encoders", JointEncoders(
        plant.num_positions(), position_resolution=sensors.encoders.position_resolution,
        velocity_noise_std=sensors.encoders.velocity_noise_std, seed=seed["encoders"],
        faults=scenario.faults))
    builder.Connect(arm_state, encoders.GetInputPort("arm_state"))
    ft = sensors.force_torque
    ft_sensor = builder.AddNamedSystem("force_torque_sensor", ForceTorqueSensor(
        plant, bias=ft.bias, noise_std=ft.noise_std, resolution=ft.resolution,
        sample_period=ft.sample_period, seed=seed["force_torque"], faults=scenario.faults))
    builder.Connect(plant.get_reaction_forces_output_port(),
                    ft_sensor.GetInputPort("reaction_forces"))
    radars = builder.AddNamedSystem("radars", Radars(
        plant, wall_ids, max_range=sensors.radars.max_range,
        sample_period=sensors.radars.sample_period, noise_std=sensors.radars.noise_std,
        seed=seed["radars"], faults=scenario.faults, wall_mesh=wall.mesh))
    builder.Connect(scene_graph.get_query_output_port(), radars.GetInputPort("query_object"))
    return {"encoders": encoders, "ft": ft_sensor, "radars": radars}


def _add_tool_blocks(builder, plant, disc_id, wall, sensors) -> tuple:
    """The tool's state and motion, the disc torque's applier and the contact monitor, with
    the F/T sensor and the radars fed the tool's state and poses. Returns (monitor, tool
    motion, applier)."""
    tool = builder.AddNamedSystem("tool_state", ToolState(plant))
    builder.Connect(plant.get_body_poses_output_port(), tool.GetInputPort("body_poses"))
    builder.Connect(plant.get_body_spatial_velocities_output_port(),
                    tool.GetInputPort("body_spatial_velocities"))
    builder.Connect(plant.get_body_spatial_accelerations_output_port(),
                    tool.GetInputPort("body_spatial_accelerations"))
    tool_motion = builder.AddNamedSystem("tool_motion", ToolMotion(plant, disc_id))
    builder.Connect(plant.get_contact_results_output_port(),
                    tool_motion.GetInputPort("contact_results"))
    applier = builder.AddNamedSystem("disc_torque_applier", DiscTorqueApplier(plant))
    builder.Connect(applier.GetOutputPort("spatial_forces"),
                    plant.get_applied_spatial_force_input_port())
    monitor = builder.AddNamedSystem("contact_monitor", ContactMonitor(plant, disc_id, wall))
    builder.Connect(plant.get_contact_results_output_port(),
                    monitor.GetInputPort("contact_results"))
    builder.Connect(plant.get_body_poses_output_port(),
                    sensors["radars"].GetInputPort("body_poses"))
    for system in (sensors["ft"], tool_motion, applier, monitor):
        builder.Connect(tool.GetOutputPort("tool_state"), system.GetInputPort("tool_state"))
    return monitor, tool_motion, applier


def world_plant(world: Diagram) -> MultibodyPlant:
    """The MultibodyPlant inside a world Diagram."""
    return world.GetSubsystemByName("plant")
