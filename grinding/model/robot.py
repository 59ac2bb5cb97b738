"""The robot: the scenario's arm (``arm.urdf``) with the project's tool welded to its flange.

The arm is any URDF (or SDFormat) model of a 6-R arm with a spherical wrist; the scenario
names it, its flange and where its base stands (``grinding.scenario.Arm``; the default is
the project's arm, urdf/grinding_arm.urdf). The tool is its own model,
urdf/grinding_tool.urdf: one body ``tool`` carrying the F/T sensor frame S (its body
frame), the grinder's mass, the 180 mm disc (collision geometry ``disc``) and the frames
``tcp`` (the disc face centre, +x along the disc axis) and ``radar_1`` .. ``radar_4``. The
F/T sensor is the weld joint ``ft_sensor`` from the flange to S, at ``arm.tool_mount``.

The arm's joints are the movable joints on the path from the world to the tool, in that
order (``arm_joints``): the encoders' vector, the controller's torques and every joint
index of the controller are in this order, by joint name.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

import numpy as np

from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import ModelInstanceIndex, WeldJoint
from pydrake.systems.framework import DiagramBuilder

from grinding.scenario import Arm, Pose

def _models_dir() -> Path:
    """The project's model files: the checkout's top-level urdf/, which the wheel ships as
    the package's grinding/urdf/ (pyproject.toml's package-dir)."""
    package = Path(__file__).resolve().parents[1]
    installed = package / "urdf"
    return installed if installed.is_dir() else package.parent / "urdf"


MODELS_DIR = _models_dir()
"""The project's model files (urdf/ of the checkout, grinding/urdf/ of an installed copy),
the package ``grinding`` of their package.xml."""
TOOL_URL = "package://grinding/grinding_tool.urdf"
NUM_JOINTS = 6
"""The arm's joints: six revolute, base to flange (``grinding.model.checks.check_arm``)."""
RADAR_FRAMES = tuple(f"radar_{i}" for i in range(1, 5))
TOOL_BODY = "tool"
TCP_FRAME = "tcp"
FT_JOINT = "ft_sensor"
DISC_GEOMETRY = "disc"


def model_parser(plant: MultibodyPlant) -> Parser:
    """A Parser for ``plant`` that resolves ``package://grinding/`` (the package.xml of
    MODELS_DIR) and the packages on ROS_PACKAGE_PATH, if set: the one place model files are
    looked up. (A model file's own package.xml, above it, Drake finds by itself.)"""
    parser = Parser(plant)
    packages = parser.package_map()
    packages.AddPackageXml(str(MODELS_DIR / "package.xml"))
    if os.environ.get("ROS_PACKAGE_PATH"):
        packages.PopulateFromRosPackagePath()
    return parser


def pose(p: Pose) -> RigidTransform:
    """The RigidTransform of a scenario ``Pose`` (xyz m, rpy rad: R = Rz Ry Rx)."""
    return RigidTransform(RollPitchYaw(p.rpy), p.xyz)


def add_arm(plant: MultibodyPlant, arm: Arm | None = None) -> tuple:
    """Adds the scenario's arm (default: the project's) to ``plant``, its root body welded
    to the world at ``arm.base``, and the tool welded to ``arm.flange`` at
    ``arm.tool_mount`` by the joint ``ft_sensor``. Returns (arm, tool) model instances.

    Raises ValueError naming the field for a model that cannot be used this way (more
    than one model in the file, no flange of that name, no single root body, a name the
    tool's model uses); Drake's RuntimeError for a file it cannot parse."""
    arm = Arm() if arm is None else arm
    parser = model_parser(plant)
    models = (parser.AddModelsFromUrl(arm.urdf) if "://" in arm.urdf
              else parser.AddModels(arm.urdf))
    if len(models) != 1:
        raise ValueError(f"arm.urdf = {arm.urdf!r}: holds {len(models)} models, not one arm")
    (instance,) = models
    roots = _roots(plant, instance)
    if len(roots) != 1:
        raise ValueError(f"arm.urdf = {arm.urdf!r}: needs one root body (the base) to stand "
                         f"on, has {len(roots)}: {[b.name() for b in roots]}")
    if roots[0] is not None:
        plant.WeldFrames(plant.world_frame(), roots[0].body_frame(), pose(arm.base))
    elif pose(arm.base).GetAsMatrix4().tolist() != np.eye(4).tolist():
        raise ValueError(f"arm.base: the model welds its base to the world itself "
                         f"({arm.urdf!r}); leave arm.base at the origin")
    if not plant.HasFrameNamed(arm.flange, instance):
        raise ValueError(f"arm.flange = {arm.flange!r}: no body or frame of that name in "
                         f"{arm.urdf!r}")
    for kind, names, has in (("body", [TOOL_BODY], plant.HasBodyNamed),
                             ("frame", [TCP_FRAME, *RADAR_FRAMES], plant.HasFrameNamed),
                             ("joint", [FT_JOINT], plant.HasJointNamed)):
        for name in names:
            if has(name, instance):
                raise ValueError(f"arm.urdf = {arm.urdf!r}: has a {kind} named {name!r}, "
                                 "which the tool's model (urdf/grinding_tool.urdf) uses")
    (tool,) = parser.AddModelsFromUrl(TOOL_URL)
    plant.AddJoint(WeldJoint(FT_JOINT, plant.GetFrameByName(arm.flange, instance),
                             plant.GetBodyByName(TOOL_BODY, tool).body_frame(),
                             pose(arm.tool_mount)))
    return instance, tool


def _roots(plant: MultibodyPlant, instance: ModelInstanceIndex) -> list:
    """The bodies of ``instance`` no joint moves (``[None]`` if the model welds its root
    to the world itself)."""
    children = {plant.get_joint(i).child_body().index() for i in plant.GetJointIndices()}
    roots = [plant.get_body(b) for b in plant.GetBodyIndices(instance) if b not in children]
    world = plant.world_body().index()
    welded = any(plant.get_joint(i).parent_body().index() == world
                 for i in plant.GetJointIndices(instance))
    return roots if roots or not welded else [None]


def make_arm_model(arm: Arm | None = None) -> MultibodyPlant:
    """A finalized continuous plant holding the arm and its tool alone: the controller's
    model of the robot. It has no wall and no contact: the controller knows the robot, not
    the world."""
    plant = MultibodyPlant(0.0)
    add_arm(plant, arm)
    plant.Finalize()
    return plant


def arm_joints(plant: MultibodyPlant) -> list:
    """The movable joints on the path from the world to the tool body, base to flange:
    the arm's joints in the order of the encoders and the torques. ValueError if the tool
    does not hang from the world through joints."""
    inboard = {}
    for i in plant.GetJointIndices():
        joint = plant.get_joint(i)
        inboard[joint.child_body().index()] = joint
    body, world, joints = plant.GetBodyByName(TOOL_BODY), plant.world_body().index(), []
    while body.index() != world:
        joint = inboard.get(body.index())
        if joint is None:
            raise ValueError(f"{body.name()!r} is not connected to the world by joints")
        if joint.num_velocities() > 0:
            joints.append(joint)
        body = joint.parent_body()
    return joints[::-1]


def joint_names(plant: MultibodyPlant) -> tuple:
    """The arm's joint names, base to flange (``arm_joints``)."""
    return tuple(joint.name() for joint in arm_joints(plant))


def set_arm_positions(plant: MultibodyPlant, context, q) -> None:
    """Sets the arm's joint positions ``q`` (rad, joint order) in ``context``."""
    for joint, value in zip(arm_joints(plant), q, strict=True):
        joint.set_angle(context, float(value))


def joint_limits(plant: MultibodyPlant, names=None) -> dict:
    """The limits of the joints ``names`` (default: the arm's, ``joint_names``) in
    ``plant``, in that order (arrays): ``lower`` and ``upper`` positions (rad),
    ``velocity`` (rad/s) and ``effort`` (N m, of the actuator on each joint; ValueError if
    one of them has none)."""
    names = joint_names(plant) if names is None else names
    joints = [plant.GetJointByName(name) for name in names]
    effort = {}
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        effort[actuator.joint().name()] = actuator.effort_limit()
    missing = [name for name in names if name not in effort]
    if missing:
        raise ValueError(f"plant must have an actuator on each of {missing}")
    return dict(lower=np.array([j.position_lower_limits()[0] for j in joints]),
                upper=np.array([j.position_upper_limits()[0] for j in joints]),
                velocity=np.array([j.velocity_upper_limits()[0] for j in joints]),
                effort=np.array([effort[name] for name in names]))


@functools.cache
def disc_radius() -> float:
    """m: the grinding disc's radius, read from its collision cylinder (``DISC_GEOMETRY``)
    in the tool's model."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.0), builder)
    model_parser(plant).AddModelsFromUrl(TOOL_URL)
    plant.Finalize()
    inspector = scene_graph.model_inspector()
    (disc,) = [g for g in plant.GetCollisionGeometriesForBody(plant.GetBodyByName(TOOL_BODY))
               if inspector.GetName(g).endswith(DISC_GEOMETRY)]
    return inspector.GetShape(disc).radius()


def radar_geometry(model: MultibodyPlant) -> tuple:
    """(setback (m), yz (4x2, m)): where the frames ``radar_1..4`` of ``model`` sit in the
    tcp frame T: this far behind the disc face (so a radar reads D_initial = setback when
    the disc touches a wall square to it, eq. 12), at these (y, z). ValueError unless they
    sit in one plane normal to x_T."""
    context = model.CreateDefaultContext()
    tcp = model.GetFrameByName(TCP_FRAME)
    p_TR = np.array([model.GetFrameByName(name).CalcPose(context, tcp).translation()
                     for name in RADAR_FRAMES])
    if not np.allclose(p_TR[:, 0], p_TR[0, 0], atol=1e-9):
        raise ValueError(f"the radars {RADAR_FRAMES} must sit in one plane normal to x_T")
    return -float(p_TR[0, 0]), p_TR[:, 1:]
