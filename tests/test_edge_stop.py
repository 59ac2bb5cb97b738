"""EdgeStop: a leading radar dark in contact is the wall's edge; the reference is pulled back,
smoothly, so the disc stays on the wall the radars have seen."""

import math

import numpy as np
import pytest

from grinding.model.arm_state import ArmState
from grinding.systems.planning.edge_stop import EdgeStop

H = 1e-3
SETBACK, R = 0.05, 0.09
YZ = [[-0.085, -0.085], [0.085, -0.085], [0.085, 0.085], [-0.085, 0.085]]
W = 5.0  # rad/s: the task's a_max / v_max = 0.5 / 0.1
DARK_S = 0.03
WALL = [SETBACK] * 4  # the wall 5 cm before the radars: the disc face on it (x_W = 0)
DARK = math.inf


def tool(y):
    """The tool square to the wall (T = W turned by nothing), its tcp at (0, y, 0)."""
    z6, z3 = np.zeros(6), np.zeros(3)
    return ArmState(z6, z6, H=np.eye(6), Cv=z6.copy(), tau_g=z6.copy(), R_WT=np.eye(3),
                    p_WT=np.array([0.0, y, 0.0]), v_WT=z3.copy(), J_WT=np.zeros((3, 6)),
                    Jdot_v_WT=z3.copy(), R_WS=np.eye(3), J_WS=np.zeros((6, 6)),
                    R_WP=np.eye(3))


class Rig:
    """The block sliding along +y at 0.1 m/s in contact, the reference at y = 0.019 m."""

    def __init__(self, overhang=0.0):
        self.block = EdgeStop(SETBACK, YZ, R, dark_s=DARK_S, bandwidth=W, control_period_s=H,
                              overhang=overhang)
        self.context = self.block.CreateDefaultContext()
        self.t = 0.0
        self.set(ranges=WALL, arm_state=tool(0.014), t_impact=[1.0], r_d=[0.0, 0.019, 0.0],
                 dr_d=[0.0, 0.1, 0.0], ddr_d=[0.0, 0.0, 0.0])

    def set(self, **inputs):
        for name, value in inputs.items():
            port = self.block.GetInputPort(name)
            port.FixValue(self.context, value if name == "arm_state" else np.asarray(value))

    def step(self, n=1, **inputs):
        self.set(**inputs)
        for _ in range(n):
            self.context.SetTime(self.t)
            self.context.SetDiscreteState(
                self.block.EvalUniquePeriodicDiscreteUpdate(self.context))
            self.t += H

    def out(self, name):
        return self.block.GetOutputPort(name).Eval(self.context).copy()

    def edge_after_the_leading_radars_go_dark(self, dark=(DARK, DARK)):
        """Radars 2 and 3 (y = +85 mm, ahead) dark from the tcp at y = 16 mm: their last
        returns at y = 14 + 85 = 99 mm; 30 periods dark (dark_s) make it the edge."""
        self.step(5)
        self.step(29, ranges=[SETBACK, *dark, SETBACK], arm_state=tool(0.016))
        assert math.isnan(self.out("edge")[3])
        self.step()


def test_without_an_edge_the_reference_passes_bit_for_bit():
    rig = Rig()
    rig.step(50, r_d=[0.3, 0.123456789, -0.2], dr_d=[0.0, 0.1, 0.01], ddr_d=[0.1, 0.2, 0.3])
    assert rig.out("r_d").tolist() == [0.3, 0.123456789, -0.2]
    assert rig.out("dr_d").tolist() == [0.0, 0.1, 0.01]
    assert rig.out("ddr_d").tolist() == [0.1, 0.2, 0.3]
    edge = rig.out("edge")
    assert edge[:3].tolist() == [0.0, 0.0, 0.0] and math.isnan(edge[3])


@pytest.mark.parametrize("dark", [(DARK, DARK), (math.nan, 1e308), (0.0, 2.0)])
def test_a_leading_radar_dark_in_contact_is_the_edge_and_the_reference_pulls_back(dark):
    # Any reading that is no return (NaN, a sentinel, 0, beyond the 1 m range) is dark.
    rig = Rig()
    rig.edge_after_the_leading_radars_go_dark(dark)
    # u = +y, the tcp at most u . e - R = 0.099 - 0.09 = 0.009 m along it.
    np.testing.assert_allclose(rig.out("edge"), [0.0, 1.0, 0.0, 0.009], atol=1e-15)
    # 2 / w = 0.4 s ahead at 0.1 m/s the reference is at 0.019 + 0.04 = 0.059 m: c* = 0.050 m;
    # one semi-implicit Euler step from rest: c' = h w^2 c* = 1e-3 x 25 x 0.05 = 1.25e-3 m/s,
    # c = h c' = 1.25e-6 m; c'' = w^2 (c* - c) - 2 w c' = 25 x (0.05 - 1.25e-6) - 10 x
    # 1.25e-3 = 1.23746875 m/s^2.
    np.testing.assert_allclose(rig.out("r_d"), [0.0, 0.019 - 1.25e-6, 0.0], atol=1e-15)
    np.testing.assert_allclose(rig.out("dr_d"), [0.0, 0.1 - 1.25e-3, 0.0], atol=1e-15)
    np.testing.assert_allclose(rig.out("ddr_d"), [0.0, -1.23746875, 0.0], atol=1e-12)


def test_the_pull_back_settles_on_the_edge_without_overshoot_and_the_edge_is_kept():
    rig = Rig()
    rig.edge_after_the_leading_radars_go_dark()
    # The plan stopped at y = 0.019 m: c* = 0.010 m.
    farthest = []
    for _ in range(3000):  # 3 s: 15 time constants of 1 / w; the radars see the wall again
        rig.step(ranges=WALL, arm_state=tool(0.009), dr_d=[0.0, 0.0, 0.0])
        farthest.append(rig.out("r_d")[1])
    assert min(farthest) >= 0.009 - 1e-12  # never pulled back farther than the edge
    np.testing.assert_allclose(rig.out("r_d"), [0.0, 0.009, 0.0], atol=1e-6)
    np.testing.assert_allclose(rig.out("dr_d"), [0.0, 0.0, 0.0], atol=1e-5)
    np.testing.assert_allclose(rig.out("edge"), [0.0, 1.0, 0.0, 0.009], atol=1e-15)


def test_on_a_known_edge_a_steady_reference_stops_on_it():
    # The edge known (limit 0.009 m), the plan back at y = -0.1 m running to +y at 0.1 m/s
    # for 3 s (to 0.2 m): the look ahead 2 / w cancels the lag, the reference stops at the
    # limit (within 0.2 mm: the semi-implicit steps' error on the lag).
    rig = Rig()
    rig.edge_after_the_leading_radars_go_dark()
    rig.step(3000, ranges=WALL, r_d=[0.0, -0.1, 0.0], dr_d=[0.0, 0.0, 0.0])
    ys = []
    for k in range(3000):
        y = -0.1 + 0.1 * k * H
        rig.step(r_d=[0.0, y, 0.0], dr_d=[0.0, 0.1, 0.0])
        ys.append(rig.out("r_d")[1])
    assert max(ys) <= 0.009 + 2e-4
    assert ys[-1] == pytest.approx(0.009, abs=2e-4)


def test_an_overhang_lets_the_disc_that_far_over_the_edge():
    # The edge at y = 0.099 m, the disc allowed 16 mm over it: the tcp at most 0.099 - 0.09
    # + 0.016 = 0.025 m along +y; the plan stopped at 0.019 m ends where it is (c* = 0 once
    # the look ahead of its 0.1 m/s at the edge's finding has gone).
    rig = Rig(overhang=0.016)
    rig.edge_after_the_leading_radars_go_dark()
    np.testing.assert_allclose(rig.out("edge"), [0.0, 1.0, 0.0, 0.025], atol=1e-15)
    rig.step(3000, ranges=WALL, arm_state=tool(0.019), dr_d=[0.0, 0.0, 0.0])
    np.testing.assert_allclose(rig.out("r_d"), [0.0, 0.019, 0.0], atol=1e-6)
    # Asked on to 0.2 m at 0.1 m/s, the reference stops on the limit (as without one).
    ys = []
    for k in range(3000):
        rig.step(r_d=[0.0, -0.1 + 0.1 * k * H, 0.0], dr_d=[0.0, 0.1, 0.0])
        ys.append(rig.out("r_d")[1])
    assert max(ys) <= 0.025 + 2e-4 and ys[-1] == pytest.approx(0.025, abs=2e-4)


def test_back_on_the_wall_the_reference_is_its_own_again():
    # The plan turns back (-y): once the reference is 0.2 m inside, c* = 0 and c decays to 0.
    rig = Rig()
    rig.edge_after_the_leading_radars_go_dark()
    rig.step(3000, ranges=WALL, r_d=[0.0, -0.2, 0.0], dr_d=[0.0, -0.1, 0.0])
    np.testing.assert_allclose(rig.out("r_d"), [0.0, -0.2, 0.0], atol=1e-6)
    np.testing.assert_allclose(rig.out("dr_d"), [0.0, -0.1, 0.0], atol=1e-5)


@pytest.mark.parametrize("case", ["trailing", "out_of_contact", "still", "three_dark",
                                  "short_dropout"])
def test_no_edge_from_what_is_not_one(case):
    # Trailing radars (1 and 4, y = -85 mm) dark; out of contact; the reference still; three
    # dark, one return (the wall's plane unseen: the supervisor's case); 29 periods dark.
    rig = Rig()
    ranges, inputs, periods = [SETBACK, DARK, DARK, SETBACK], {}, 100
    if case == "trailing":
        ranges = [DARK, SETBACK, SETBACK, DARK]
    elif case == "out_of_contact":
        inputs = {"t_impact": [math.nan]}
    elif case == "still":
        inputs = {"dr_d": [0.05, 0.0, 0.0]}  # along the disc axis only
    elif case == "three_dark":
        ranges = [SETBACK, DARK, DARK, DARK]
    else:
        periods = 29
    rig.step(periods, ranges=ranges, **inputs)
    rig.step(100, ranges=WALL)
    assert math.isnan(rig.out("edge")[3])
    assert rig.out("r_d").tolist() == [0.0, 0.019, 0.0]


@pytest.mark.parametrize("argument, value", [("disc_radius", 0.0), ("dark_s", -1.0),
                                             ("bandwidth", math.nan),
                                             ("control_period_s", 0.0), ("overhang", -0.001),
                                             ("overhang", R)])
def test_bad_arguments_are_refused_by_name(argument, value):
    kwargs = dict(disc_radius=R, dark_s=DARK_S, bandwidth=W, control_period_s=H)
    kwargs[argument] = value
    with pytest.raises(ValueError, match=argument):
        EdgeStop(SETBACK, YZ, **kwargs)


def _update_by_numpy(x, ranges, R_WT, p_WT, in_contact, r_d, dr_d):
    """The class docstring's period, written with numpy: the state [points (12), dark (4),
    e (3), u (3), c, c'] after one update."""
    o_T = np.c_[np.full(4, -SETBACK), YZ]
    points, dark, e_u, (c, dc) = x[:12].reshape(4, 3).copy(), x[12:16], x[16:22].copy(), x[22:]
    returns = (ranges >= 0.02) & (ranges <= 1.0)
    dark = np.where(returns, 0.0, dark + H)
    hits = o_T + np.outer(np.where(returns, ranges, 0.0), [1.0, 0.0, 0.0])
    points = np.where(returns[:, None], p_WT + hits @ R_WT.T, points)
    x_T = R_WT[:, 0]
    v = dr_d - (dr_d @ x_T) * x_T
    if in_contact and returns.sum() >= 2 and np.linalg.norm(v) > 0:
        found = np.flatnonzero(((o_T @ R_WT.T) @ v > 0) & (dark >= DARK_S - 1e-9)
                               & (dark - H < DARK_S - 1e-9) & np.isfinite(points[:, 0]))
        if found.size:
            u = v / np.linalg.norm(v)
            e_u = np.r_[points[found[np.argmin(points[found] @ u)]], u]
    excess = max(0.0, e_u[3:] @ (r_d + 2 / W * dr_d - e_u[:3]) + R) \
        if np.isfinite(e_u[0]) else 0.0
    if excess > 0 or c != 0 or dc != 0:
        dc += H * (W * W * (excess - c) - 2 * W * dc)
        c += H * dc
    return np.r_[points.ravel(), dark, e_u, c, dc]


def test_the_update_is_the_docstrings_equations_at_random_states():
    rng = np.random.default_rng(7)
    block = EdgeStop(SETBACK, YZ, R, dark_s=DARK_S, bandwidth=W, control_period_s=H,
                     min_range=0.02)
    context = block.CreateDefaultContext()
    found = 0
    for k in range(200):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        R_WT = q * np.sign(np.linalg.det(q))
        p_WT = rng.normal(size=3)
        ranges = rng.choice([0.05, 0.3, 0.01, 2.0, math.nan], 4)
        # dark times at, below and just before the threshold dark_s (found at this update)
        x = np.r_[rng.normal(size=12), rng.choice([0.0, DARK_S - H, DARK_S, 0.01], 4),
                  [math.nan] * 3 + [0.0] * 3 if k % 3 else np.r_[rng.normal(size=3), 1, 0, 0],
                  rng.normal(size=2) * (k % 2)]
        r_d, dr_d = rng.normal(size=3), rng.normal(size=3) * 0.1
        in_contact = k % 4 != 0
        for name, value in dict(ranges=ranges, t_impact=[1.0 if in_contact else math.nan],
                                r_d=r_d, dr_d=dr_d, ddr_d=np.zeros(3)).items():
            block.GetInputPort(name).FixValue(context, np.asarray(value))
        arm = ArmState(np.zeros(6), np.zeros(6), H=np.eye(6), Cv=np.zeros(6),
                       tau_g=np.zeros(6), R_WT=R_WT, p_WT=p_WT, v_WT=np.zeros(3),
                       J_WT=np.zeros((3, 6)), Jdot_v_WT=np.zeros(3), R_WS=np.eye(3),
                       J_WS=np.zeros((6, 6)), R_WP=np.eye(3))
        block.GetInputPort("arm_state").FixValue(context, arm)
        for group, (a, b) in enumerate(((0, 16), (16, 22), (22, 24))):
            context.SetDiscreteState(group, x[a:b])
        updated = block.EvalUniquePeriodicDiscreteUpdate(context)
        got = np.concatenate([updated.get_value(g) for g in range(3)])
        expected = _update_by_numpy(x, ranges, R_WT, p_WT, in_contact, r_d, dr_d)
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)
        found += np.isfinite(expected[16]) and not np.isfinite(x[16])
    assert found >= 5, found  # edges were found, not only kept
