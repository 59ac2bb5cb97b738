"""The F/T sensor's kernel: the flange's force less the tool's inertial wrench, in S."""

import numpy as np

from grinding.plant.force_torque_sensor import _wrench


def _cross_matrix(p):
    return np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])


def test_at_rest_the_reading_is_the_flanges_pull_plus_bias_and_noise():
    x = np.r_[np.eye(3).ravel(), np.zeros(15)]
    F_flange = np.array([1.0, 2, 3, 4, 5, 6])
    p = np.array([0.1, 0, 0])
    out = _wrench(x, F_flange, 5.0, p, _cross_matrix(p), np.eye(3), np.full(6, 0.5),
                  np.full(6, 0.25))
    np.testing.assert_allclose(out, -F_flange + 0.75, atol=1e-15)


def test_spinning_with_no_flange_force_it_reads_the_centripetal_force():
    # w = 2 rad/s about z, the 5 kg tool's centre of mass 0.1 m along x, no flange force:
    # the reading is what the environment must apply for that motion, m a_cm = m w x (w x
    # p) = 5 x (-0.4, 0, 0) = (-2, 0, 0) N; no torque (w x I w = 0 for I along w).
    x = np.r_[np.eye(3).ravel(), np.zeros(3), 0, 0, 2.0, np.zeros(9)]
    p = np.array([0.1, 0, 0])
    out = _wrench(x, np.zeros(6), 5.0, p, _cross_matrix(p), np.eye(3) * 0.1, np.zeros(6),
                  np.zeros(6))
    np.testing.assert_allclose(out, [0, 0, 0, -2.0, 0, 0], atol=1e-15)


def test_the_kernel_is_newton_euler_at_random_states():
    rng = np.random.default_rng(11)
    for _ in range(20):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        R = q * np.sign(np.linalg.det(q))
        w_W, alpha_W, a_W, p = rng.normal(size=(4, 3))
        A = rng.normal(size=(3, 3))
        I = A @ A.T + np.eye(3)
        m = 1 + rng.random()
        F, bias, noise = rng.normal(size=(3, 6))
        x = np.r_[R.ravel(), rng.normal(size=3), w_W, rng.normal(size=3), alpha_W, a_W]
        w, alpha, a = R.T @ w_W, R.T @ alpha_W, R.T @ a_W
        f = m * (a + np.cross(alpha, p) + np.cross(w, np.cross(w, p))) - F[3:]
        t = I @ alpha + np.cross(w, I @ w) + m * np.cross(p, a) - F[:3]
        np.testing.assert_allclose(_wrench(x, F, m, p, _cross_matrix(p), I, bias, noise),
                                   np.r_[t, f] + bias + noise, rtol=1e-12, atol=1e-12)
