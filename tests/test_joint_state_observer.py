"""JointStateObserver: the joint state from quantized, noisy encoders and the arm's model."""

import math

import numpy as np
import pytest
from pydrake.common.value import AbstractValue

from grinding.model.robot import arm_joints, make_arm_model
from grinding.model.arm_state import ArmState
from grinding.model.estimation import observer_gain
from grinding.systems.estimation.joint_state_observer import JointStateObserver

H = 1e-3
COUNT = 2 * math.pi / 2**20  # a 20-bit encoder's count, rad
MODEL = make_arm_model()
DAMPING = np.array([j.default_damping_vector()[0] for j in arm_joints(MODEL)])


def model_state(q, v, H_=np.diag([2.0, 3.0, 1.0, 0.5, 0.5, 0.25]), tau_g=np.zeros(6),
                J_WS=np.zeros((6, 6))):
    z3 = np.zeros(3)
    return ArmState(q, v, H=np.array(H_, float), Cv=np.zeros(6), tau_g=np.array(tau_g, float),
                    R_WT=np.eye(3), p_WT=z3.copy(), v_WT=z3.copy(), J_WT=np.zeros((3, 6)),
                    Jdot_v_WT=z3.copy(), R_WS=np.eye(3), J_WS=np.array(J_WS, float),
                    R_WP=np.eye(3))


class Rig:
    def __init__(self, **kwargs):
        self.block = JointStateObserver(MODEL, control_period_s=H, **kwargs)
        self.context = self.block.CreateDefaultContext()

    def fix(self, measured, arm, tau=np.zeros(6), wrench=np.zeros(6)):
        block, context = self.block, self.context
        block.GetInputPort("measured_state").FixValue(context, np.asarray(measured, float))
        block.GetInputPort("arm_state").FixValue(context, AbstractValue.Make(arm))
        block.GetInputPort("tau").FixValue(context, np.asarray(tau, float))
        block.GetInputPort("wrench").FixValue(context, np.asarray(wrench, float))

    def out(self):
        return self.block.GetOutputPort("state_estimate").Eval(self.context).copy()

    def step(self):
        self.context.SetDiscreteState(self.block.EvalUniquePeriodicDiscreteUpdate(self.context))


def riccati_by_iteration(sq, sv, sa, h, n=20000):
    """The steady-state gain by running the covariance recursion (an independent check)."""
    A = np.array([[1.0, h], [0.0, 1.0]])
    G = np.array([[h * h / 2], [h]])
    Q, R, P = sa**2 * G @ G.T, np.diag([sq**2, sv**2]), np.eye(2)
    for _ in range(n):
        P = A @ P @ A.T + Q
        L = P @ np.linalg.inv(P + R)
        P = (np.eye(2) - L) @ P
    return L, P


def test_gain_is_the_kalman_gain_and_ideal_encoders_pass_through():
    sq, sv, sa = COUNT / math.sqrt(12), 2.446e-3, 0.3
    L, P = observer_gain(sq, sv, sa, H)
    L_it, P_it = riccati_by_iteration(sq, sv, sa, H)
    np.testing.assert_allclose(L, L_it, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(P, P_it, rtol=1e-6)
    # The velocity estimate is 5 times better than the encoders' own reading.
    assert math.sqrt(P[1, 1]) < sv / 4.9
    np.testing.assert_array_equal(observer_gain(0.0, 0.0, sa, H)[0], np.eye(2))
    rig = Rig()  # ideal encoders: the reading is the estimate, and nothing to update
    x = np.r_[np.linspace(0.1, 0.6, 6), np.linspace(-1, 1, 6)]
    rig.fix(x, model_state(x[:6], x[6:]), tau=np.ones(6))
    np.testing.assert_array_equal(rig.out(), x)
    assert rig.block.GetUniquePeriodicDiscreteUpdateAttribute() is None


def test_prediction_is_the_model_and_correction_the_gain():
    rig = Rig(position_resolution=COUNT, velocity_noise_std=2.446e-3, acceleration_std=0.3)
    q, v = np.full(6, 0.2), np.full(6, 0.1)
    tau, tau_g = np.array([6.0, 3.0, -1.0, 0.5, 0.2, 0.1]), np.array([-2.0, 0, 0, 0, 0, 0])
    wrench = np.array([0.0, 0.0, 0.0, 1.0, 2.0, 3.0])  # [torque; force] at So in S
    J_WS = np.zeros((6, 6))
    J_WS[3, 0] = 0.5  # joint 1 moves So along x_W at 0.5 m/rad: feels 0.5 f_x
    H_ = np.diag([2.0, 3.0, 1.0, 0.5, 0.5, 0.25])
    rig.fix(np.r_[q, v], model_state(q, v, H_, tau_g, J_WS), tau, wrench)
    np.testing.assert_array_equal(rig.out(), np.r_[q, v])  # the first reading passes
    rig.step()
    # a = H^-1 (tau + J_S^T F + tau_g - D v), by hand per joint.
    a = (tau + np.array([0.5, 0, 0, 0, 0, 0]) + tau_g - DAMPING * v) / np.diag(H_)
    q_pred, v_pred = q + H * v + 0.5 * H * H * a, v + H * a
    z_q, z_v = q_pred + 3e-6, v_pred - 1e-3  # the next reading
    rig.fix(np.r_[z_q, z_v], model_state(q, v, H_, tau_g, J_WS), tau, wrench)
    L = rig.block.gain
    expected_q = q_pred + L[0, 0] * 3e-6 + L[0, 1] * -1e-3
    expected_v = v_pred + L[1, 0] * 3e-6 + L[1, 1] * -1e-3
    np.testing.assert_allclose(rig.out(), np.r_[expected_q, expected_v], rtol=1e-12, atol=1e-15)


def test_dropped_wrench_holds_the_last_and_a_bad_reading_is_no_measurement():
    rig = Rig(position_resolution=COUNT, velocity_noise_std=2.446e-3)
    q, v = np.zeros(6), np.zeros(6)
    J_WS = np.eye(6)  # each wrench component drives one joint
    arm = model_state(q, v, np.eye(6), J_WS=J_WS)
    rig.fix(np.r_[q, v], arm, wrench=np.full(6, 2.0))
    rig.step()
    v_after_wrench = rig.out()[6:]
    rig.fix(np.r_[rig.out()], arm, wrench=np.full(6, np.nan))  # a dropped F/T sample
    before = rig.out()
    rig.step()
    rig.fix(before, arm, wrench=np.full(6, np.nan))
    # the held wrench keeps accelerating at 2 rad/s^2 (less the damping): v grows by ~2 h
    assert np.all(rig.out()[6:] > v_after_wrench + 1.5 * H)
    x = rig.out()
    rig.fix(np.full(12, np.nan), arm)  # a non-finite reading: the prediction stands
    out = rig.out()
    assert np.all(np.isfinite(out))
    rig.step()
    assert np.all(np.isfinite(rig.out()))
    assert not np.array_equal(out, x)  # it is the prediction, not the last output


def test_the_velocity_estimate_beats_the_encoders_on_a_moving_joint():
    # One joint driven by a known sine of torque through the model (H = 1): the truth is
    # integrated exactly as the observer predicts; the encoders quantize q and add noise to
    # v. The estimate's velocity error is the steady-state figure, not the encoders'.
    rng = np.random.default_rng(3)
    sv = 2.446e-3
    rig = Rig(position_resolution=COUNT, velocity_noise_std=sv, acceleration_std=0.3)
    q, v = np.zeros(6), np.zeros(6)
    errors = []
    for k in range(3000):
        tau = 2.0 * np.sin(2 * math.pi * 0.5 * k * H) * np.ones(6) + DAMPING * v
        z = np.r_[COUNT * np.round(q / COUNT), v + sv * rng.standard_normal(6)]
        estimate = None
        rig.fix(z, model_state(q, v, np.eye(6)), tau)
        estimate = rig.out()
        rig.fix(z, model_state(estimate[:6], estimate[6:], np.eye(6)), tau)
        if k > 500:
            errors.append(estimate[6:] - v)
        rig.step()
        a = tau - DAMPING * v
        q, v = q + H * v + 0.5 * H * H * a, v + H * a
    std = np.std(errors)
    _, P = observer_gain(COUNT / math.sqrt(12), sv, 0.3, H)
    assert std < 1.3 * math.sqrt(P[1, 1]) and std < sv / 3


def test_bad_arguments_name_themselves():
    with pytest.raises(ValueError, match="acceleration_std"):
        JointStateObserver(MODEL, acceleration_std=0.0)
    with pytest.raises(ValueError, match="velocity_noise_std"):
        JointStateObserver(MODEL, velocity_noise_std=-1.0)
