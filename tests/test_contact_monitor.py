"""ContactMonitor's kernels: the resultant about the tcp, the centre of pressure, the tilt."""

import math

import numpy as np

from grinding.plant.contact_monitor import _resultant, _signals


def _tool_state(R_WTool, p_WTo):
    return np.r_[np.ravel(R_WTool), p_WTo, np.zeros(12)]


def test_one_patch_off_centre_gives_its_centre_of_pressure():
    # T = tool frame = W, the tcp at (1, 0, 0); a patch 10 mm along y and 20 mm along z of
    # it, the wall's -90 N along x on the disc: m = r x f = (0, -1.8, 0.9) N m, so the
    # centre of pressure y = -m_z / f_x = 0.01 m, z = m_y / f_x = 0.02 m; the wall's inward
    # normal +x: 90 N normal, none tangential, no tilt.
    patches = np.array([[1.0, 0.01, 0.02, 0, 0, 0, -90.0, 0, 0, 3e-3]])
    R_WT, p_WT, f_W, m_W, p_WC = _resultant(_tool_state(np.eye(3), [0.9, 0, 0]), np.eye(3),
                                            np.array([0.1, 0.0, 0.0]), patches)
    np.testing.assert_allclose(p_WT, [1.0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(m_W, [0, -1.8, 0.9], atol=1e-15)
    np.testing.assert_allclose(p_WC, [1.0, 0.01, 0.02], atol=1e-15)
    signals = _signals(R_WT, f_W, m_W, np.array([1.0, 0, 0]), True)
    np.testing.assert_allclose(signals, [90.0, 0, 0.01, 0.02, 0, 1.0], atol=1e-12)


def test_out_of_contact_only_the_tilt():
    # x_T turned 30 degrees from the normal about z.
    c, s = math.cos(math.pi / 6), math.sin(math.pi / 6)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    R_WT, _, f_W, m_W, _ = _resultant(_tool_state(R, np.zeros(3)), np.eye(3), np.zeros(3),
                                      np.zeros((0, 10)))
    signals = _signals(R_WT, f_W, m_W, np.array([1.0, 0, 0]), False)
    assert signals[[0, 1, 5]].tolist() == [0.0, 0.0, 0.0] and np.isnan(signals[2:4]).all()
    assert math.isclose(signals[4], math.pi / 6, rel_tol=1e-12)


def test_two_patches_sum_about_the_tcp_at_random_states():
    rng = np.random.default_rng(5)
    for _ in range(20):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        R_WTool = q * np.sign(np.linalg.det(q))
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        R_ToTcp = q * np.sign(np.linalg.det(q))
        p_WTo, p_ToTcp, n = rng.normal(size=(3, 3))
        n /= np.linalg.norm(n)
        patches = np.c_[rng.normal(size=(2, 9)), rng.random(2)]
        R_WT, p_WT, f_W, m_W, p_WC = _resultant(_tool_state(R_WTool, p_WTo), R_ToTcp,
                                                p_ToTcp, patches)
        p_tcp = p_WTo + R_WTool @ p_ToTcp
        f = patches[:, 6:9].sum(0)
        m = sum(row[3:6] + np.cross(row[:3] - p_tcp, row[6:9]) for row in patches)
        np.testing.assert_allclose(R_WT, R_WTool @ R_ToTcp, atol=1e-14)
        np.testing.assert_allclose(np.r_[p_WT, f_W, m_W], np.r_[p_tcp, f, m], atol=1e-12)
        np.testing.assert_allclose(p_WC, patches[:, 9] @ patches[:, :3] / patches[:, 9].sum(),
                                   atol=1e-12)
        f_T, m_T = R_WT.T @ f_W, R_WT.T @ m_W
        f_n = -f_W @ n
        expected = [f_n, np.linalg.norm(-f_W - f_n * n), -m_T[2] / f_T[0], m_T[1] / f_T[0],
                    math.acos(np.clip(n @ R_WT[:, 0], -1, 1)), 1.0]
        np.testing.assert_allclose(_signals(R_WT, f_W, m_W, n, True), expected, rtol=1e-10,
                                   atol=1e-12)
