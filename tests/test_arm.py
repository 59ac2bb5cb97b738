"""The project's arm and its tool: structure, mass properties and holding still under
gravity compensation."""

import importlib
import sys
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import DiagramBuilder

from grinding.model.robot import (FT_JOINT, RADAR_FRAMES, TCP_FRAME, MODELS_DIR, arm_joints,
                                joint_names, make_arm_model)
from grinding.plant.world import build_world, world_plant
from grinding.scenario import Arm, Pose, Scenario


@pytest.fixture(scope="module")
def plant():
    return make_arm_model()


def test_six_actuated_revolute_joints(plant):
    assert plant.num_positions() == 6 and plant.num_velocities() == 6
    assert plant.num_actuators() == 6
    # the chain from the base to the tool, in order
    assert joint_names(plant) == tuple(f"joint_{i}" for i in range(1, 7))
    for name in joint_names(plant):
        joint = plant.GetJointByName(name)
        assert joint.type_name() == "revolute"
        assert joint.position_lower_limits()[0] < 0 < joint.position_upper_limits()[0]
        assert joint.velocity_upper_limits()[0] > 0
        assert joint.default_damping() > 0
    for i in range(plant.num_actuators()):
        assert plant.get_joint_actuator(plant.GetJointActuatorIndices()[i]).effort_limit() > 0


def test_mass_properties_physically_valid(plant):
    total = 0.0
    for index in (plant.GetBodyIndices(plant.GetModelInstanceByName("grinding_arm"))
                  + plant.GetBodyIndices(plant.GetModelInstanceByName("grinding_tool"))):
        body = plant.get_body(index)
        M = body.default_spatial_inertia()
        assert M.IsPhysicallyValid(), body.name()
        I = M.CalcRotationalInertia().CopyToFullMatrix3()
        eig = np.linalg.eigvalsh(I)
        assert eig.min() > 0, body.name()
        # Triangle inequality of principal moments.
        assert eig[0] + eig[1] >= eig[2] - 1e-12, body.name()
        if body.name() != "base_link":
            total += body.default_mass()
    # Industrial scale: tens of kg moving, a tool of several kg (the URDF's sum: 25 + 15 + 8
    # + 5 + 1.5 + 1 + 5 kg).
    assert total == pytest.approx(60.5)
    assert plant.GetBodyByName("tool").default_mass() == pytest.approx(5.0)


def test_the_tool_is_its_own_model_welded_to_the_flange(plant):
    # urdf/grinding_tool.urdf, welded by the F/T sensor's joint to link_6 at the default
    # arm.tool_mount, 0.1 m along link_6's x: S is the tool's body frame.
    joint = plant.GetJointByName(FT_JOINT)
    assert joint.type_name() == "weld"
    assert joint.parent_body().name() == "link_6" and joint.child_body().name() == "tool"
    assert plant.GetBodyByName("tool").model_instance() == \
        plant.GetModelInstanceByName("grinding_tool")
    context = plant.CreateDefaultContext()
    X = plant.GetBodyByName("tool").body_frame().CalcPose(
        context, plant.GetBodyByName("link_6").body_frame())
    np.testing.assert_allclose(X.GetAsMatrix4(), np.array(
        [[1, 0, 0, 0.1], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]), atol=1e-15)


def test_tool_frames(plant):
    context = plant.CreateDefaultContext()
    X_WT = plant.GetFrameByName(TCP_FRAME).CalcPoseInWorld(context)
    # By hand at q = 0: shoulder (0.15, 0, 0.75), elbow + 0.7 up, forearm 0.25 + 0.45,
    # flange 0.1, tcp 0.22 further along x: (1.17, 0, 1.45).
    np.testing.assert_allclose(X_WT.translation(), [1.17, 0.0, 1.45], atol=1e-12)
    for name in RADAR_FRAMES:
        X_WR = plant.GetFrameByName(name).CalcPoseInWorld(context)
        # 5 cm behind the disc face, 0.12 m from the axis: outside the 90 mm disc.
        assert X_WR.translation()[0] == pytest.approx(1.12)
        assert np.hypot(*X_WR.translation()[1:] - [0, 1.45]) == pytest.approx(0.085 * 2**0.5)


def test_gravity_compensation_holds_still():
    """With tau = g(q) from the model the arm stays within 1e-6 rad over 2 s."""
    scenario = Scenario()
    builder = DiagramBuilder()
    world = builder.AddSystem(build_world(scenario))
    model = make_arm_model()
    gravity = builder.AddSystem(InverseDynamics(
        model, InverseDynamics.InverseDynamicsMode.kGravityCompensation))
    builder.Connect(world.GetOutputPort("measured_state"), gravity.get_input_port_estimated_state())
    builder.Connect(gravity.get_output_port_generalized_force(), world.GetInputPort("actuation"))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    world_plant(world).SetPositions(world_plant(world).GetMyMutableContextFromRoot(context),
                                    scenario.arm.q0)
    world.GetInputPort("disc_torque").FixValue(world.GetMyMutableContextFromRoot(context), [0.0])
    simulator = Simulator(diagram, context)
    simulator.AdvanceTo(2.0)
    q = world.GetOutputPort("arm_state").Eval(world.GetMyContextFromRoot(context))[:6]
    assert np.max(np.abs(q - scenario.arm.q0)) < 1e-6


def test_torques_reach_their_joints_by_name(tmp_path):
    # A model whose actuators come in another order than its joints (joint_3's transmission
    # first): the world's actuation input is still in joint order, base to flange.
    text = (MODELS_DIR / "grinding_arm.urdf").read_text()
    start = text.index('  <transmission type="SimpleTransmission" name="joint_3_transmission">')
    end = text.index("</transmission>", start) + len("</transmission>\n")
    block = text[start:end]
    text = text[:start] + text[end:]
    first = text.index('  <transmission type="SimpleTransmission" name="joint_1_transmission">')
    path = tmp_path / "arm.urdf"
    path.write_text(text[:first] + block + text[first:])
    world = build_world(Scenario(arm=Arm(urdf=str(path))))
    plant = world_plant(world)
    assert plant.get_joint_actuator(plant.GetJointActuatorIndices()[0]).joint().name() == \
        "joint_3"
    context = world.CreateDefaultContext()
    tau = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    world.GetInputPort("actuation").FixValue(context, tau)
    world.GetInputPort("disc_torque").FixValue(context, [0.0])
    # the plant's own input, in its actuators' order: joint_3's, then joints 1, 2, 4, 5, 6
    arm = plant.GetModelInstanceByName("grinding_arm")
    u = plant.get_actuation_input_port(arm).Eval(plant.GetMyContextFromRoot(context))
    np.testing.assert_array_equal(u, [3.0, 1.0, 2.0, 4.0, 5.0, 6.0])


@pytest.mark.parametrize("name, mass, speeds, a2, reach", [
    # urdf/kuka_kr16_2.urdf (scripts/make_kuka_kr16_2.py): 235 kg in all (KUKA's weight), A2
    # 0.675 m up and 0.26 m out, the wrist centre 1.611 m from A1 at q = 0 (its reach).
    ("kuka_kr16_2", 235.0, [156, 156, 156, 330, 330, 615], [0.26, 0, 0.675], 1.611),
    # urdf/kuka_kr6_r900.urdf (scripts/make_kuka_kr6_r900.py): about 52 kg, A2 0.400 m up and
    # 0.025 m out, the wrist centre 0.025 + 0.455 + 0.420 = 0.900 m from A1.
    ("kuka_kr6_r900", 51.8, [360, 300, 360, 381, 388, 615], [0.025, 0, 0.400], 0.900)])
def test_the_kuka_models_keep_their_data_sheets(name, mass, speeds, a2, reach):
    # Every inertia physically valid, the specification's speeds (deg/s).
    plant = make_arm_model(Arm(urdf=f"package://grinding/{name}.urdf", flange="tool0",
                               tool_mount=Pose()))
    arm = plant.GetModelInstanceByName(name)
    masses = [plant.get_body(b).default_mass() for b in plant.GetBodyIndices(arm)]
    assert sum(masses) == pytest.approx(mass)
    for b in plant.GetBodyIndices(arm):
        assert plant.get_body(b).default_spatial_inertia().IsPhysicallyValid()
    joint_speeds = [j.velocity_upper_limits()[0] for j in arm_joints(plant)]
    np.testing.assert_allclose(np.degrees(joint_speeds), speeds, rtol=1e-6)
    context = plant.CreateDefaultContext()
    p = {j.name(): j.frame_on_parent().CalcPoseInWorld(context).translation()
         for j in arm_joints(plant)}
    np.testing.assert_allclose(p["joint_a2"], a2, atol=1e-12)
    assert np.hypot(*p["joint_a5"][:2]) == pytest.approx(reach, abs=1e-3)


@pytest.mark.parametrize("script, arm, urdf", [
    ("make_kuka_kr16_2", "KR16_2", "kuka_kr16_2.urdf"),
    ("make_kuka_kr6_r900", "KR6_R900", "kuka_kr6_r900.urdf")])
def test_each_kuka_file_is_what_its_script_writes(script, arm, urdf):
    scripts = Path(__file__).resolve().parents[1] / "scripts"
    sys.path.insert(0, str(scripts))
    try:
        module = importlib.import_module(script)
        from arm_urdf import urdf as text
    finally:
        sys.path.remove(str(scripts))
    assert (MODELS_DIR / urdf).read_text() == text(getattr(module, arm))