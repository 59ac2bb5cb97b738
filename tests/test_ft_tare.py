"""The F/T tare alone: the tool's weight from the model, the offset averaged in free space.
The closed loop with a bias from the start is in tests/test_faults.py."""

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator
from rigs import arm_state, fix_arm_state

from grinding.model.robot import add_arm, make_arm_model
from grinding.systems.safety.ft_tare import FtTare, tool_gravity

H = 1e-3
Q0 = np.array([0.0, 0.420849, -0.1475772, 0.0, -0.2732677, 0.0])
G = 9.81


def weight_S(m, p, R_WS):
    """[p x m g_S; m g_S], g_S = R_WS^T (0, 0, -9.81): the weight of a mass m at p (in S)."""
    f = m * R_WS.T @ np.array([0.0, 0.0, -G])
    return np.r_[np.cross(p, f), f]


def test_tool_gravity_is_the_tools_weight_from_the_model():
    # grinding_arm.urdf: the tool (everything below the F/T joint) is 5 kg, its centre of
    # mass 0.11676 m along x_S. At q0 the tool is level (q2 + q3 + q5 = 0): 49.05 N down
    # along -z_S, 5 x 9.81 x 0.11676 = 5.727 N m about +y_S.
    G_mat, g_W = tool_gravity(make_arm_model())
    np.testing.assert_allclose(g_W, [0, 0, -G], atol=1e-9)
    R_WS = arm_state(Q0).R_WS
    np.testing.assert_allclose(G_mat @ (g_W @ R_WS), [0, 5.727, 0, 0, 0, -49.05], atol=2e-3)
    for q4 in (0.5, -1.0):  # rolled: the same weight, turned in S
        R = arm_state(np.r_[Q0[:3], q4, Q0[4:]]).R_WS
        np.testing.assert_allclose(G_mat @ (g_W @ R), weight_S(5.0, [0.11676, 0, 0], R),
                                   atol=1e-9)


def test_tool_gravity_adds_every_body_below_the_sensor():
    # A 1 kg body welded to the tool 0.3 m along x_S: 6 kg, centre of mass at
    # (5 x 0.11676 + 1 x 0.3) / 6 = 0.14730 m.
    plant = MultibodyPlant(0.0)
    _, tool = add_arm(plant)
    extra = plant.AddRigidBody("extra", tool, SpatialInertia(1.0, np.zeros(3),
                                                             UnitInertia.SolidSphere(0.01)))
    plant.WeldFrames(plant.GetFrameByName("tool"), extra.body_frame(),
                     RigidTransform([0.3, 0.0, 0.0]))
    plant.Finalize()
    G_mat, g_W = tool_gravity(plant)
    R = np.eye(3)
    np.testing.assert_allclose(G_mat @ (g_W @ R),
                               weight_S(6.0, [(5 * 0.11676 + 0.3) / 6, 0, 0], R), atol=1e-9)


class Rig:
    def __init__(self, tare_s=0.1, d_far=0.09):
        self.block = FtTare(make_arm_model(), d_far=d_far, tare_s=tare_s,
                            control_period_s=H)
        self.context = self.block.CreateDefaultContext()
        self.simulator = Simulator(self.block, self.context)
        self.q = Q0.copy()
        self.set(q=Q0, wrench=np.zeros(6), d_wall=0.12)

    def set(self, q=None, wrench=None, d_wall=None):
        if q is not None:
            self.q = np.asarray(q, float)
            fix_arm_state(self.block, self.context, self.q)
        if wrench is not None:
            self.block.GetInputPort("wrench").FixValue(self.context, wrench)
        if d_wall is not None:
            self.block.GetInputPort("d_wall").FixValue(self.context, [d_wall])

    def reading(self, F_ext, bias):
        """What the sensor reads: the environment's wrench, the tool's weight, the bias."""
        return F_ext + weight_S(5.0, [0.11676, 0, 0], arm_state(self.q).R_WS) + bias

    def out(self):
        return self.block.GetOutputPort("wrench_tared").Eval(self.context)


def test_tares_a_bias_in_free_space_then_reads_the_environment():
    bias = np.array([0.2, -0.1, 0.05, 5.0, -3.0, 1.0])
    rig = Rig()
    rig.set(wrench=rig.reading(np.zeros(6), bias))
    rig.simulator.AdvanceTo(0.05)
    np.testing.assert_array_equal(rig.out(), np.zeros(6))  # taring: free space, 0
    rig.simulator.AdvanceTo(0.1005)  # the samples at 1, ..., 100 ms (t = 0 precedes the
    # first step): done at the 100th
    tare = rig.block.GetOutputPort("tare").Eval(rig.context)
    np.testing.assert_allclose(tare[:6], bias, atol=1e-6)
    assert tare[6:] == pytest.approx([100, 1, 0])
    # Pressed on a wall, the tool turned: the weight is removed where it now points.
    rig.set(q=np.r_[Q0[:3], 0.4, -0.1, 0.2])
    F_ext = np.array([0.0, 1.5, -2.0, -90.0, 3.0, 1.0])
    rig.set(wrench=rig.reading(F_ext, bias), d_wall=0.05)
    rig.simulator.AdvanceTo(0.3)
    np.testing.assert_allclose(rig.out(), F_ext, atol=1e-6)


def test_the_tare_ends_when_the_wall_comes_near():
    # 29 samples far (1-30 ms, less a NaN at 20 ms, which is not counted), then the wall
    # within d_far: the offset is their mean.
    bias = np.array([0, 0, 0, 2.0, 0, 0])
    rig = Rig()
    rig.set(wrench=rig.reading(np.zeros(6), bias))
    rig.simulator.AdvanceTo(0.0195)  # samples 1..19
    rig.set(wrench=np.full(6, np.nan))
    rig.simulator.AdvanceTo(0.0205)  # sample 20: NaN
    assert np.all(np.isnan(rig.out()))  # a dropped sample reads NaN while taring too
    rig.set(wrench=rig.reading(np.zeros(6), bias))
    rig.simulator.AdvanceTo(0.0305)  # samples 21..30
    rig.set(d_wall=0.08)
    rig.simulator.AdvanceTo(0.05)
    tare = rig.block.GetOutputPort("tare").Eval(rig.context)
    np.testing.assert_allclose(tare[:6], bias, atol=1e-6)
    assert tare[6:] == pytest.approx([29, 1, 0])
    rig.set(wrench=np.full(6, np.nan))  # a dropped sample reads NaN (the readers hold)
    assert np.all(np.isnan(rig.out()))


def test_near_the_wall_from_the_start_nothing_is_tared():
    rig = Rig()
    bias = np.array([0, 0, 0, 2.0, 0, 0])
    rig.set(wrench=rig.reading(np.zeros(6), bias), d_wall=0.06)
    rig.simulator.AdvanceTo(0.0105)
    tare = rig.block.GetOutputPort("tare").Eval(rig.context)
    assert tare[6:] == pytest.approx([0, 1, 0]) and np.all(tare[:6] == 0)
    np.testing.assert_allclose(rig.out(), bias, atol=1e-9)  # the weight is still removed


def test_a_press_during_the_tare_refuses_it_and_reads_the_contact():
    # The radars dark (no return: free space as far as they know), then at 30 ms the disc
    # pressed at 90 N: not an offset. The tare is refused, untared, and the press read.
    bias = np.array([0, 0, 0, 2.0, 0, 0])
    rig = Rig()
    rig.set(wrench=rig.reading(np.zeros(6), bias), d_wall=np.inf)
    rig.simulator.AdvanceTo(0.0295)
    press = np.array([0, 0, 0, -90.0, 0, 0])
    rig.set(wrench=rig.reading(press, bias))
    rig.simulator.AdvanceTo(0.0405)
    tare = rig.block.GetOutputPort("tare").Eval(rig.context)
    assert tare[6:] == pytest.approx([0, 1, 1]) and np.all(tare[:6] == 0)
    np.testing.assert_allclose(rig.out(), press + bias, atol=1e-9)


def test_noise_within_the_contact_force_is_tared():
    # Force noise of 0.1 N std (the realistic sensor's is 0.06 N) stays within the 1 N that
    # shows contact: tared, the mean of 100 samples.
    rng = np.random.default_rng(0)
    bias = np.array([0, 0, 0, 2.0, -1.0, 0.5])
    rig = Rig()
    for k in range(1, 101):
        rig.set(wrench=rig.reading(np.r_[np.zeros(3), 0.1 * rng.standard_normal(3)], bias))
        rig.simulator.AdvanceTo(k * H + 0.0005)
    tare = rig.block.GetOutputPort("tare").Eval(rig.context)
    assert tare[6:] == pytest.approx([100, 1, 0])
    np.testing.assert_allclose(tare[3:6], bias[3:], atol=0.05)


def test_bad_arguments():
    with pytest.raises(ValueError, match="tare_s"):
        FtTare(make_arm_model(), d_far=0.09, tare_s=0.0)
    with pytest.raises(ValueError, match="d_far"):
        FtTare(make_arm_model(), d_far=-1.0)
