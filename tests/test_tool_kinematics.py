"""ToolKinematics (direct kinematics of the tcp) against numbers worked out from the URDF."""

import numpy as np
import pytest

from rigs import with_arm_model

from grinding.systems.paper.tool_kinematics import ToolKinematics

Q_WORK = np.array([0.0, 0.35198, -0.05166, 0.0, -0.30032, 0.0])
OUTPUTS = ("p_tcp", "v_tcp", "x_tool")


@pytest.fixture(scope="module")
def system():
    """ToolKinematics fed by the ArmModel, with the encoders' measured_state as input."""
    return with_arm_model(ToolKinematics())


def _eval(system, q, v=np.zeros(6)):
    context = system.CreateDefaultContext()
    system.GetInputPort("measured_state").FixValue(context, np.r_[q, v])
    return {name: system.GetOutputPort(name).Eval(context).copy() for name in OUTPUTS}


def test_q_zero_by_hand(system):
    # Joint origins along the chain at q = 0 (all frames aligned with W):
    # joint_1 (0, 0, 0.4); joint_2 +(0.15, 0, 0.35) -> (0.15, 0, 0.75);
    # joint_3 +(0, 0, 0.7) -> (0.15, 0, 1.45); joint_4 +(0.25, 0, 0) -> (0.40, 0, 1.45);
    # joint_5 +(0.45, 0, 0) -> (0.85, 0, 1.45); joint_6 +0; ft_sensor +(0.1, 0, 0)
    # -> (0.95, 0, 1.45); frame tcp +(0.22, 0, 0) -> (1.17, 0, 1.45).
    out = _eval(system, np.zeros(6))
    np.testing.assert_allclose(out["p_tcp"], [1.17, 0.0, 1.45], atol=1e-12)
    np.testing.assert_allclose(out["v_tcp"], np.zeros(3), atol=1e-12)
    np.testing.assert_allclose(out["x_tool"], [1.0, 0.0, 0.0], atol=1e-12)


def test_joint_1_turns_the_arm_about_z(system):
    # q_1 = pi/2 rotates the whole q = 0 arm about z: (1.17, 0, 1.45) -> (0, 1.17, 1.45).
    out = _eval(system, [np.pi / 2, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(out["p_tcp"], [0.0, 1.17, 1.45], atol=1e-12)
    np.testing.assert_allclose(out["x_tool"], [0.0, 1.0, 0.0], atol=1e-12)


def test_joint_6_yaws_the_tool(system):
    # joint_6 yaws the tool about z at the wrist centre (0.85, 0, 1.45):
    # R_WT = R_z(0.3); the tcp is 0.1 + 0.22 = 0.32 m along x_T from the wrist centre.
    c, s = np.cos(0.3), np.sin(0.3)
    out = _eval(system, [0, 0, 0, 0, 0, 0.3])
    np.testing.assert_allclose(out["x_tool"], [c, s, 0.0], atol=1e-12)
    np.testing.assert_allclose(out["p_tcp"], [0.85 + 0.32 * c, 0.32 * s, 1.45], atol=1e-12)


def test_working_configuration(system):
    out = _eval(system, Q_WORK)
    np.testing.assert_allclose(out["p_tcp"], [1.38, 0.0, 1.2], atol=1e-4)
    np.testing.assert_allclose(out["x_tool"], [1.0, 0.0, 0.0], atol=1e-4)
    assert np.linalg.norm(out["x_tool"]) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize(
    "q, v",
    [
        (Q_WORK, [0.3, -0.2, 0.4, 0.5, -0.6, 0.7]),
        ([0.5, -0.3, 0.8, 0.3, 0.5, -0.4], [-0.4, 0.1, 0.2, -0.3, 0.8, 0.2]),
    ],
)
def test_v_tcp_is_the_derivative_of_p_tcp(system, q, v):
    q, v = np.asarray(q), np.asarray(v)
    eps = 1e-6
    p_plus = _eval(system, q + eps * v)["p_tcp"]
    p_minus = _eval(system, q - eps * v)["p_tcp"]
    v_fd = (p_plus - p_minus) / (2 * eps)
    v_tcp = _eval(system, q, v)["v_tcp"]
    assert np.linalg.norm(v_tcp) > 0.1
    np.testing.assert_allclose(v_tcp, v_fd, atol=1e-8)


def test_outputs_follow_a_new_input_value(system):
    # The cached model context must be invalidated when measured_state changes.
    context = system.CreateDefaultContext()
    port = system.GetInputPort("measured_state")
    port.FixValue(context, np.zeros(12))
    np.testing.assert_allclose(system.GetOutputPort("p_tcp").Eval(context), [1.17, 0, 1.45])
    port.FixValue(context, np.r_[Q_WORK, np.zeros(6)])
    np.testing.assert_allclose(
        system.GetOutputPort("p_tcp").Eval(context), [1.38, 0, 1.2], atol=1e-4
    )
    np.testing.assert_allclose(system.GetOutputPort("x_tool").Eval(context), [1, 0, 0], atol=1e-4)


def test_ports_and_feedthrough(system):
    assert system.num_input_ports() == 1
    state = system.GetInputPort("measured_state")
    assert state.size() == 12
    sizes = dict(p_tcp=3, v_tcp=3, x_tool=3)
    assert system.num_output_ports() == len(sizes)
    for name, size in sizes.items():
        port = system.GetOutputPort(name)
        assert port.size() == size
        assert system.HasDirectFeedthrough(
            input_port=state.get_index(), output_port=port.get_index()
        )
    assert system.num_discrete_state_groups() == 0
    assert system.CreateDefaultContext().num_continuous_states() == 0


@pytest.mark.parametrize("size", [6, 11, 13])
def test_bad_input_shape(system, size):
    context = system.CreateDefaultContext()
    with pytest.raises(RuntimeError, match="size=12"):
        system.GetInputPort("measured_state").FixValue(context, np.zeros(size))
