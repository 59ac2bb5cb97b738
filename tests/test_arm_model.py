"""ArmModel: the model's terms at the measured state against independent computations."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces

from grinding.model.robot import add_arm, make_arm_model
from grinding.systems.paper.arm_model import ArmModel

Q_WORK = np.array([0.0, 0.35198, -0.05166, 0.0, -0.30032, 0.0])
STATES = [(Q_WORK, np.zeros(6)),
          (np.array([0.5, -0.3, 0.8, 0.3, 0.5, -0.4]),
           np.array([-0.4, 0.1, 0.2, -0.3, 0.8, 0.2]))]


@pytest.fixture(scope="module")
def block():
    return ArmModel(make_arm_model())


def _port(block, q, v):
    context = block.CreateDefaultContext()
    block.GetInputPort("measured_state").FixValue(context, np.r_[q, v])
    return block.GetOutputPort("arm_state").Eval(context)


def _frame_pose(q, frame):
    plant = make_arm_model()
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return plant.GetFrameByName(frame).CalcPoseInWorld(context)


@pytest.mark.parametrize("q, v", STATES)
def test_terms_against_independent_computations(block, q, v):
    state = _port(block, q, v)
    assert state.finite
    plant = make_arm_model()
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    plant.SetVelocities(context, v)
    np.testing.assert_allclose(state.H, plant.CalcMassMatrixViaInverseDynamics(context),
                               atol=1e-10)
    # C v by inverse dynamics with no applied force, ID(q, v, vdot = 0) = C v; tau_g as
    # the negative of ID at rest with the force elements' (gravity's) forces applied.
    np.testing.assert_allclose(
        state.Cv, plant.CalcInverseDynamics(context, np.zeros(6), MultibodyForces(plant)),
        atol=1e-10)
    plant.SetVelocities(context, np.zeros(6))
    gravity = MultibodyForces(plant)
    plant.CalcForceElementsContribution(context, gravity)
    np.testing.assert_allclose(
        state.tau_g, -plant.CalcInverseDynamics(context, np.zeros(6), gravity), atol=1e-10)
    # p_WT, R_WT by a separately built model; J_WT by central differences of p_WT.
    X = _frame_pose(q, "tcp")
    np.testing.assert_allclose(state.p_WT, X.translation(), atol=1e-12)
    np.testing.assert_allclose(state.R_WT, X.rotation().matrix(), atol=1e-12)
    eps = 1e-6
    J_fd = np.column_stack([
        (_frame_pose(q + eps * e, "tcp").translation()
         - _frame_pose(q - eps * e, "tcp").translation()) / (2 * eps) for e in np.eye(6)])
    np.testing.assert_allclose(state.J_WT, J_fd, atol=1e-8)
    np.testing.assert_allclose(state.v_WT, J_fd @ v, atol=1e-8)
    # Jdot v: the rate of change of J v along the motion, by central differences in time.
    def J_v(t):
        return _port(block, q + t * v, v).J_WT @ v
    np.testing.assert_allclose(state.Jdot_v_WT, (J_v(eps) - J_v(-eps)) / (2 * eps),
                               atol=1e-6)
    # S's spatial Jacobian: its translational rows are dp_WS/dq.
    np.testing.assert_allclose(state.R_WS, _frame_pose(q, "tool").rotation().matrix(),
                               atol=1e-12)
    J_S_fd = np.column_stack([
        (_frame_pose(q + eps * e, "tool").translation()
         - _frame_pose(q - eps * e, "tool").translation()) / (2 * eps) for e in np.eye(6)])
    np.testing.assert_allclose(state.J_WS[3:], J_S_fd, atol=1e-8)
    # P: the body the first pointing joint (joint 5 of this arm) is mounted on, link_4.
    np.testing.assert_allclose(state.R_WP, _frame_pose(q, "link_4").rotation().matrix(),
                               atol=1e-12)


def test_every_reader_shares_one_read_only_evaluation(block):
    context = block.CreateDefaultContext()
    block.GetInputPort("measured_state").FixValue(context, np.r_[Q_WORK, np.zeros(6)])
    first = block.GetOutputPort("arm_state").Eval(context)
    assert block.GetOutputPort("arm_state").Eval(context) is first
    with pytest.raises(ValueError):
        first.H[0, 0] = 1.0
    # A new reading gives a new state; the old one is left as it was.
    block.GetInputPort("measured_state").FixValue(context, np.r_[np.zeros(6), np.zeros(6)])
    second = block.GetOutputPort("arm_state").Eval(context)
    assert second is not first
    np.testing.assert_allclose(first.p_WT, [1.38, 0.0, 1.2], atol=1e-4)
    np.testing.assert_allclose(second.p_WT, [1.17, 0.0, 1.45], atol=1e-12)


def test_port_and_evaluate_agree(block):
    q, v = STATES[1]
    port, direct = _port(block, q, v), block.evaluate(q, v)
    for name in ("H", "Cv", "tau_g", "R_WT", "p_WT", "v_WT", "J_WT", "Jdot_v_WT", "R_WS",
                 "J_WS", "R_WP"):
        np.testing.assert_array_equal(getattr(port, name), getattr(direct, name))


def test_non_finite_reading_gives_a_state_without_terms(block):
    q = Q_WORK.copy()
    q[2] = np.nan
    state = _port(block, q, np.zeros(6))
    assert not state.finite and state.H is None and state.J_WT is None
    np.testing.assert_array_equal(state.q[[0, 1]], q[[0, 1]])


def test_joint_names_and_wrist_roles_from_the_model(block):
    # The chain from the base to the tool; at q = 0 joint 4's axis is the disc axle (x),
    # joints 5 and 6 (y, z) turn the disc axis.
    assert block.joint_names == tuple(f"joint_{i}" for i in range(1, 7))
    assert (block.roles.axle, block.roles.pointing) == (0, (1, 2))
    assert block.roles.names == ("joint_4", "joint_5", "joint_6")


def test_ports(block):
    assert block.num_input_ports() == 1 and block.get_input_port(0).size() == 12
    assert block.num_output_ports() == 1
    assert isinstance(block.get_output_port(0).Allocate(), AbstractValue)
    assert block.num_discrete_state_groups() == 0


def test_bad_plant():
    plant = MultibodyPlant(0.0)
    add_arm(plant)
    with pytest.raises(ValueError, match="finalized"):
        ArmModel(plant)
    empty = MultibodyPlant(0.0)
    empty.Finalize()
    with pytest.raises(ValueError, match="tool"):
        ArmModel(empty)
    with pytest.raises(ValueError, match="MultibodyPlant"):
        ArmModel("arm")
