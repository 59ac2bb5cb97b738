"""ArmDynamics: the compiled terms equal Drake's own calls on the same model."""

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (JacobianWrtVariable, RotationalInertia, SpatialInertia,
                                    UnitInertia)

from grinding.model.robot import TCP_FRAME, TOOL_BODY, add_arm, make_arm_model
from grinding.scenario import load_scenario
from grinding.model.arm_dynamics import ArmDynamics, supports
from grinding.model.arm_terms import LAYOUT, PARTS, SIZE

KUKA = "grinding/scenarios/kuka_kr16_2_paper.yaml"
KUKA_SMALL = "grinding/scenarios/kuka_kr6_r900_paper.yaml"


def drake_terms(plant, pointing, x):
    """The LAYOUT terms by Drake's calls at x = [q; v] (q and v: x's)."""
    context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(context, x)
    W, kV = plant.world_frame(), JacobianWrtVariable.kV
    tcp, sensor = plant.GetFrameByName(TCP_FRAME), plant.GetBodyByName(TOOL_BODY).body_frame()
    X_WT = tcp.CalcPoseInWorld(context)
    J_WT = plant.CalcJacobianTranslationalVelocity(context, kV, tcp, np.zeros(3), W, W)
    return dict(
        H=plant.CalcMassMatrix(context), Cv=plant.CalcBiasTerm(context),
        tau_g=plant.CalcGravityGeneralizedForces(context), R_WT=X_WT.rotation().matrix(),
        p_WT=X_WT.translation(), v_WT=J_WT @ x[6:], J_WT=J_WT,
        Jdot_v_WT=plant.CalcBiasTranslationalAcceleration(
            context, kV, tcp, np.zeros((3, 1)), W, W)[:, 0],
        R_WS=sensor.CalcPoseInWorld(context).rotation().matrix(),
        J_WS=plant.CalcJacobianSpatialVelocity(context, kV, sensor, np.zeros(3), W, W),
        R_WP=pointing.CalcPoseInWorld(context).rotation().matrix(), q=x[:6], v=x[6:])


def dynamics(plant, pointing_body="link_4"):
    return ArmDynamics(plant, plant.GetFrameByName(TCP_FRAME),
                       plant.GetBodyByName(TOOL_BODY).body_frame(),
                       plant.GetBodyByName(pointing_body).body_frame())


def states(count=20, seed=1):
    rng = np.random.default_rng(seed)
    return [np.r_[rng.uniform(-np.pi, np.pi, 6), rng.uniform(-3.0, 3.0, 6)]
            for _ in range(count)]


def evaluated(kernel, x):
    """{name: term} of the kernel's buffer at x, or None."""
    out = np.full(SIZE, np.nan)
    if not kernel.evaluate(x, out):
        return None
    return {name: out[start:stop].reshape(shape) for name, (start, stop, shape) in PARTS.items()}


def assert_equal_to_drake(plant, pointing_body="link_4"):
    kernel = dynamics(plant, pointing_body)
    pointing = plant.GetBodyByName(pointing_body).body_frame()
    for x in states():
        terms, expected = evaluated(kernel, x), drake_terms(plant, pointing, x)
        assert list(expected) == [name for name, _ in LAYOUT]
        for name, value in expected.items():
            np.testing.assert_allclose(terms[name], value, rtol=0.0, atol=1e-9,
                                       err_msg=name)


def test_project_arm_equals_drake():
    assert_equal_to_drake(make_arm_model())


@pytest.mark.parametrize("scenario", [KUKA, KUKA_SMALL])
def test_kuka_equals_drake(scenario):
    assert_equal_to_drake(make_arm_model(load_scenario(scenario).arm), "link_3")


def test_reflected_inertia_and_a_welded_branch_equal_drake():
    # Rotor inertia through a gear on every actuator (Drake adds rho N^2 to H's diagonal),
    # and a 3 kg box welded off link_2, away from the path to the tool.
    plant = MultibodyPlant(0.0)
    arm, _ = add_arm(plant)
    for k, i in enumerate(plant.GetJointActuatorIndices()):
        actuator = plant.get_joint_actuator(i)
        actuator.set_default_rotor_inertia(1e-4 * (k + 1))
        actuator.set_default_gear_ratio(50.0 + 10 * k)
    box = plant.AddRigidBody("counterweight", arm, SpatialInertia.MakeFromCentralInertia(
        3.0, [0.05, -0.02, 0.1], RotationalInertia(0.04, 0.03, 0.02, 0.001, -0.002, 0.003)))
    plant.WeldFrames(plant.GetBodyByName("link_2").body_frame(), box.body_frame(),
                     RigidTransform([0.1, 0.2, -0.05]))
    plant.Finalize()
    assert_equal_to_drake(plant)


def test_non_finite_state_writes_nothing():
    kernel = dynamics(make_arm_model())
    x = states(1)[0]
    for bad in (np.nan, np.inf):
        x[3] = bad
        out = np.full(SIZE, 7.0)
        assert not kernel.evaluate(x, out)
        assert np.all(out == 7.0)


def test_a_reading_whose_terms_overflow_is_no_reading():
    # 1e308 rad/s is finite, but v_WT = J v and the bias terms overflow: the reading is
    # refused as a non-finite one is, so no block is handed infinite kinematics.
    kernel = dynamics(make_arm_model())
    x = states(1)[0]
    out = np.empty(SIZE)
    assert kernel.evaluate(x, out) and np.all(np.isfinite(out))
    x[6:] = 1e308
    assert not kernel.evaluate(x, out)


def test_supports_only_six_revolute_joints():
    assert supports(make_arm_model())
    plant = MultibodyPlant(0.0)
    arm, _ = add_arm(plant)
    plant.AddRigidBody("free", arm, SpatialInertia(1.0, [0, 0, 0], UnitInertia.SolidSphere(0.1)))
    plant.Finalize()  # the free body gets a floating joint: 12 velocities
    assert not supports(plant)
    with pytest.raises(ValueError, match="six revolute joints"):
        dynamics(plant)
