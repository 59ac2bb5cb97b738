"""ToolMotion's kernel: the tcp's velocity and acceleration and the contact force, in T."""

import numpy as np

from grinding.plant.grinding_process import _tool_motion


def _tool_state(R_WT, p, w, v, alpha, a):
    return np.r_[np.ravel(R_WT), p, w, v, alpha, a]


def test_a_tool_spinning_about_z_moves_its_tcp_on_a_circle():
    # T = W, w = 2 rad/s about z, the tcp 0.1 m along x_T: v = w x p = (0, 0.2, 0) m/s,
    # a = w x (w x p) = -|w|^2 p = (-0.4, 0, 0) m/s^2; the wall's -90 N along x_W on the disc
    # is a 90 N push; the area passes.
    x = _tool_state(np.eye(3), [1.0, 2.0, 3.0], [0, 0, 2.0], [0, 0, 0], [0, 0, 0], [0, 0, 0])
    out = _tool_motion(x, np.array([-90.0, 5.0, 0.0]), 0.02, np.array([0.1, 0.0, 0.0]))
    np.testing.assert_allclose(out, [0, 0.2, 0, -0.4, 0, 0, 90.0, 0.02], atol=1e-15)


def test_the_kernel_is_the_rigid_body_shift_at_random_states():
    rng = np.random.default_rng(3)
    for _ in range(20):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        R = q * np.sign(np.linalg.det(q))
        p_WTo, w, v_To, alpha, a_To, f_W, p_ToTcp = rng.normal(size=(7, 3))
        area = rng.random()
        p = R @ p_ToTcp
        v = R.T @ (v_To + np.cross(w, p))
        a = R.T @ (a_To + np.cross(alpha, p) + np.cross(w, np.cross(w, p)))
        out = _tool_motion(_tool_state(R, p_WTo, w, v_To, alpha, a_To), f_W, area, p_ToTcp)
        np.testing.assert_allclose(out, np.r_[v, a, -(R.T @ f_W)[0], area], rtol=1e-12,
                                   atol=1e-12)
