"""The estimators' design formulas, from the sensors' data sheets and the arm's model.

The joint state observer's steady Kalman gain (``observer_gain``) and what a joint error
makes of the tcp's motion along the disc axis (``along_tool_axis``); the F/T reading's error
(``reading_std``), the normal force estimator's gain (``estimator_gain``, with
``model_noise``), the force loop's gain with the estimator in it (``force_loop_gain``) and a
stiffness secant's error (``secant_error``). ``estimator_noise`` works out, once per
scenario, the figures at the start that the estimators and the force loop's check share.
"""

import dataclasses as dc
import math

import numpy as np
from scipy.linalg import solve_discrete_are

from grinding.model.arm_state import ArmState
from grinding.scenario import Scenario


def observer_gain(position_std, velocity_std, acceleration_std, period):
    """(L, P): the steady-state Kalman gain (2x2) of one joint and the covariance of its
    estimate (2x2, rad^2, rad^2/s^2, ...): state (q, v), q+ = q + h v + h^2 a / 2, v+ = v + h a
    with a the model's acceleration plus white noise of ``acceleration_std`` (rad/s^2),
    measured q and v with noise of ``position_std`` (rad) and ``velocity_std`` (rad/s). Both
    zero: L = I, P = 0 (ideal encoders pass through)."""
    if position_std == 0.0 and velocity_std == 0.0:
        return np.eye(2), np.zeros((2, 2))
    h = period
    A = np.array([[1.0, h], [0.0, 1.0]])
    G = np.array([[0.5 * h * h], [h]])
    R = np.diag([max(position_std, 1e-12)**2, max(velocity_std, 1e-12)**2])
    P = solve_discrete_are(A.T, np.eye(2), acceleration_std**2 * G @ G.T, R)
    L = P @ np.linalg.inv(P + R)
    P = (np.eye(2) - L) @ P
    # An exact measurement (a zero std) leaves variances of ~1e-26 whose roundoff can be < 0.
    P[np.diag_indices(2)] = np.maximum(P.diagonal(), 0.0)
    return L, P


def along_tool_axis(arm: ArmState, joint_std):
    """The standard deviation of the tcp's motion along the disc axis x_T (m, or m/s) at the
    arm's state ``arm`` (``ArmState``: R_WT, J_WT) from independent errors of ``joint_std``
    (rad, or rad/s) on each joint: |x_T^T J_WT| joint_std, J_WT the tcp's translational
    Jacobian (m/rad)."""
    return float(np.linalg.norm(arm.R_WT[:, 0] @ arm.J_WT)) * joint_std


SECANT_FORCE = 20.0
"""N: the force change over which a stiffness secant is taken (four during eq. 14's ramp to
90 N; 100 um on the nominal wall, 20 um on a 5 x stiffer one)."""


def reading_std(noise_std, resolution):
    """N: the F/T normal force's error per sample, its noise (N) and its rounding to a
    ``resolution`` step (N; uniform over the step: step^2 / 12)."""
    return math.hypot(noise_std, resolution / math.sqrt(12.0))


def model_noise(force_std, min_gain):
    """N^2 per period: the force changes the motion does not predict (the contact's tilt and
    dissipation, the wall's shape), as process noise: the variance for which the scalar
    filter's steady gain is ``min_gain`` with exact motion, a^2 R / (1 - a), R =
    ``force_std``^2. With a = the F/T low-pass's step (``WrenchFilter``), the estimate never
    answers such changes slower than the low-pass it replaces."""
    return min_gain**2 * force_std**2 / (1.0 - min_gain)


def estimator_gain(force_std, speed_std, stiffness, period, min_gain=0.0):
    """The steady-state correction gain L of the force estimate on a wall of ``stiffness``
    (N/m): the Kalman gain of F_k = F_k-1 + k dx + w, w ~ k h ``speed_std`` (the speed
    reading's noise, m/s) plus ``model_noise``, read with ``force_std`` (N). 1 for an ideal
    sensor."""
    r = force_std**2
    if r == 0.0:
        return 1.0
    q = (stiffness * period * speed_std)**2 + model_noise(force_std, min_gain)
    p = 0.5 * (q + math.sqrt(q * q + 4.0 * q * r))  # the prior variance: p = p r/(p + r) + q
    return p / (p + r)


def force_loop_gain(K_PF, L, rho):
    """The force loop's gain on a wall stiff enough that the force follows the command within
    the loop's delay (ForceLoop: then K_PF is the loop gain): K_PF times the largest |G| over
    frequency, G(z) = (L + (1 - L) rho (1 - 1/z)) / (1 - (1 - L)/z) the estimate's answer to
    the true force for a correction gain L and a stiffness estimate rho times the wall's.
    |G| <= 1 at every frequency for rho <= 1 (the gain is then K_PF); for rho > 1 the peak is
    at the Nyquist rate, (L + 2 (1 - L) rho) / (2 - L)."""
    return K_PF * max(1.0, (L + 2.0 * (1.0 - L) * rho) / (2.0 - L))


def secant_error(position_std, stiffness, secant_force=SECANT_FORCE):
    """A stiffness secant's three-sigma relative error: two positions with ``position_std``
    (m) each over the ``secant_force`` (N) a wall of ``stiffness`` (N/m) takes to move
    secant_force / stiffness: 3 sqrt(2) position_std stiffness / secant_force."""
    return 3.0 * math.sqrt(2.0) * position_std * stiffness / secant_force


@dc.dataclass(frozen=True)
class EstimatorNoise:
    """The estimators' noise figures at the start, from the sensors' data sheets."""

    force_std: float
    """N: the F/T reading's normal force error per sample (``reading_std``)."""
    position_std: float
    """m: the joint state observer's position error, along the disc axis at the tcp."""
    speed_std: float
    """m/s: its speed error, along the disc axis at the tcp."""
    filter_step: float
    """The F/T low-pass's step per period, 1 - exp(-2 pi f_c h) (``WrenchFilter``): the
    normal force estimator's least gain."""


def estimator_noise(scenario: Scenario, start: ArmState) -> EstimatorNoise:
    """The ``EstimatorNoise`` of ``scenario``'s sensors with the arm at ``start`` (its
    ``ArmState`` at the start): the encoders' count (sigma = count / sqrt(12)) and velocity
    noise through the observer's steady covariance (``observer_gain``), the F/T's noise and
    resolution on its normal component, the wrench filter's cut-off."""
    c, encoders, ft = scenario.controller, scenario.sensors.encoders, \
        scenario.sensors.force_torque
    _, P = observer_gain(encoders.position_resolution / math.sqrt(12),
                         encoders.velocity_noise_std, c.estimation.joint_acceleration_std,
                         c.control_period)
    return EstimatorNoise(
        force_std=reading_std(ft.noise_std[3], ft.resolution[3]),
        position_std=along_tool_axis(start, math.sqrt(P[0, 0])),
        speed_std=along_tool_axis(start, math.sqrt(P[1, 1])),
        filter_step=-math.expm1(-2 * math.pi * c.wrench_filter_hz * c.control_period))
