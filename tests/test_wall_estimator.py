"""WallEstimator: the wall's surface in W from radars riding on the tool (eqs. 9 and 21)."""

import math

import numpy as np
import pytest
from pydrake.common.value import AbstractValue

from grinding.model.arm_state import ArmState
from grinding.systems.estimation.wall_estimator import MIN_RANGE_STD, WallEstimator
from wall_sweeps import sweep

C, SETBACK, H = 0.085, 0.05, 1e-3
YZ = C * np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])  # radars 1..4 in T


def Rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def Ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def tool(R_WT=np.eye(3), p_WT=(0.0, 0.0, 0.0), v_WT=(0.0, 0.0, 0.0)):
    """An ArmState that carries only the tool frame's pose and velocity (what the block
    reads)."""
    z6, z3 = np.zeros(6), np.zeros(3)
    return ArmState(z6, z6, H=np.eye(6), Cv=z6.copy(), tau_g=z6.copy(),
                    R_WT=np.array(R_WT, float), p_WT=np.array(p_WT, float),
                    v_WT=np.array(v_WT, float), J_WT=np.zeros((3, 6)), Jdot_v_WT=z3.copy(),
                    R_WS=np.eye(3), J_WS=np.zeros((6, 6)), R_WP=np.eye(3))


def plane_ranges(n_W, point_W, arm):
    """Each radar's range along x_T to the plane n_W . (p - point_W) = 0, by hand."""
    x = arm.R_WT[:, 0]
    out = []
    for y, z in YZ:
        o = arm.p_WT + arm.R_WT @ np.array([-SETBACK, y, z])
        out.append(float(n_W @ (np.asarray(point_W) - o) / (n_W @ x)))
    return np.array(out)


class Rig:
    """The block with its inputs fixed, stepped by its own periodic update."""

    def __init__(self, **kwargs):
        self.block = WallEstimator(SETBACK, YZ, sample_delay_s=0.0, **kwargs)
        self.context = self.block.CreateDefaultContext()
        self.t = 0.0

    def step(self, ranges, arm):
        block, context = self.block, self.context
        context.SetTime(self.t)
        block.GetInputPort("ranges").FixValue(context, np.asarray(ranges, float))
        block.GetInputPort("arm_state").FixValue(context, AbstractValue.Make(arm))
        context.SetDiscreteState(block.EvalUniquePeriodicDiscreteUpdate(context))
        self.t += H

    def out(self, arm=None):
        """The outputs for the next period; with ``arm``, after a period at that pose with
        no new sample (the held ranges)."""
        if arm is not None:
            held = self.block.GetInputPort("ranges").Eval(self.context).copy()
            self.step(held, arm)
        return {name: self.block.GetOutputPort(name).Eval(self.context).copy()
                for name in ("d_wall", "theta", "valid", "normal", "feature", "misfit")}


def test_a_square_wall_reads_its_distance_and_no_tilt():
    rig, arm = Rig(), tool()
    rig.step([0.12] * 4, arm)
    out = rig.out(arm)
    np.testing.assert_allclose(out["d_wall"], [0.12], atol=1e-12)
    np.testing.assert_allclose(out["theta"], [0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(out["normal"], [1.0, 0.0, 0.0], atol=1e-12)
    assert out["valid"][0] == 1.0


def test_a_tilted_plane_gives_eq_21_and_eq_9():
    # A plane x_T = 0.1 + 0.05 y - 0.08 z: radar ranges r_i = 0.15 + 0.05 y_i - 0.08 z_i.
    ranges = SETBACK + 0.1 + 0.05 * YZ[:, 0] - 0.08 * YZ[:, 1]
    rig, arm = Rig(), tool()
    rig.step(ranges, arm)
    out = rig.out(arm)
    # eq. (21) corrected: theta_y = atan((r3 - r2) / d_23), theta_z = atan((r1 - r2) / d_12).
    r1, r2, r3 = ranges[:3]
    expected = [math.atan((r3 - r2) / (2 * C)), math.atan((r1 - r2) / (2 * C))]
    np.testing.assert_allclose(out["theta"], expected, atol=1e-9)
    assert expected == pytest.approx([math.atan(-0.08), math.atan(-0.05)])
    np.testing.assert_allclose(out["d_wall"], [ranges.min()], atol=1e-9)  # eq. (9)


def test_the_wall_stays_put_while_the_tool_moves_and_turns():
    # Wall x_W = 1.5. Measured at the origin, then the tool advances 20 mm and yaws 5 deg
    # with no new sample: the radars would now read (1.5 - 0.02 - o_x) / cos 5deg.
    n, point = np.array([1.0, 0.0, 0.0]), [1.5, 0.0, 0.0]
    rig, arm = Rig(), tool(p_WT=(1.38, 0.0, 0.0))
    rig.step(plane_ranges(n, point, arm), arm)
    moved = tool(R_WT=Rz(math.radians(5.0)), p_WT=(1.40, 0.01, 0.0))
    out = rig.out(moved)
    np.testing.assert_allclose(out["d_wall"], [plane_ranges(n, point, moved).min()],
                               atol=1e-9)
    # The wall's normal in T: the tool turned +5 deg about z, so the wall is at -5 deg.
    np.testing.assert_allclose(out["theta"], [0.0, math.radians(-5.0)], atol=1e-9)
    np.testing.assert_allclose(out["normal"], n, atol=1e-12)


def test_noise_averages_down_over_samples_of_a_wall_that_does_not_move():
    # sigma = 1 mm on each range; with a long memory, after N samples of four returns the
    # distance's error is ~ sigma / sqrt(4 N) (the constant term of the fit).
    sigma, N = 1e-3, 100
    rng = np.random.default_rng(7)
    arm = tool()
    errors = []
    for trial in range(20):
        rig = Rig(range_noise_std=sigma, memory_s=100.0)
        for _ in range(N):
            rig.step(0.12 + sigma * rng.standard_normal(4), arm)
        errors.append(rig.out(arm)["d_wall"][0] - 0.12)
    # d_wall is the smallest predicted range: on the fitted plane the four agree to the
    # tilt's noise; its error is the constant's, sd sigma / sqrt(4 N) = 0.05 mm (4 x: 0.2).
    assert np.std(errors) < 4 * sigma / math.sqrt(4 * N)
    assert abs(np.mean(errors)) < 4 * sigma / math.sqrt(4 * N)


def test_a_spike_is_left_out_and_a_step_restarts_the_estimate():
    # A +50 mm spike on radar 1 is 50 sigma off the wall: the same as no return from it,
    # but for its trace in the misfit (its residual clipped at the gate, 4 sigma, in one
    # return of four: the variance 2 % x 16 / 4 = 8 % up), which moves nothing by 1e-9.
    arm = tool()
    spiked, dark = Rig(range_noise_std=1e-3), Rig(range_noise_std=1e-3)
    for rig in (spiked, dark):
        for k in range(10):
            rig.step([0.12 + (1e-6 if k % 2 else -1e-6)] * 4, arm)
    spiked.step([0.17, 0.12, 0.12, 0.12], arm)
    dark.step([math.inf, 0.12, 0.12, 0.12], arm)
    for name in ("d_wall", "theta", "normal"):
        np.testing.assert_allclose(spiked.out(arm)[name], dark.out(arm)[name], atol=1e-9)
    # Scattered both ways beyond the gate (a burst of noise): left out, no restart.
    rig = spiked
    for k in range(8):
        rig.step([0.14, 0.10, 0.14, 0.10] if k % 2 else [0.10, 0.14, 0.10, 0.14], arm)
        assert rig.out()["d_wall"][0] < 0.125
    # The wall steps back 20 mm under all four: left out four times, then the estimate
    # restarts at the fifth sample.
    for k in range(5):
        rig.step([0.14 + 1e-6 * k] * 4, arm)
        if k < 4:
            assert rig.out()["d_wall"][0] < 0.125
    np.testing.assert_allclose(rig.out()["d_wall"], [0.14 + 4e-6], atol=1e-9)


def test_dark_radars_are_no_measurement_and_never_nan():
    rig, arm = Rig(), tool()
    rig.step([0.12] * 4, arm)
    rig.step([math.inf, math.nan, 0.12, 0.12], arm)  # two returns: no plane of its own
    out = rig.out(arm)
    assert out["valid"][0] == 0.0
    np.testing.assert_allclose(out["d_wall"], [0.12], atol=1e-9)  # from the wall's estimate
    rig.step([math.inf] * 4, arm)
    out = rig.out(arm)
    assert out["valid"][0] == 0.0 and math.isinf(out["d_wall"][0])
    assert np.all(np.isfinite(out["theta"])) and np.all(np.isfinite(out["normal"]))
    np.testing.assert_allclose(out["theta"], [0.0, 0.0], atol=1e-9)  # the estimate holds


def test_no_sample_yet_reads_no_return():
    rig = Rig()
    rig.block.GetInputPort("ranges").FixValue(rig.context, np.full(4, math.inf))
    out = rig.out()
    assert math.isinf(out["d_wall"][0]) and out["valid"][0] == 0.0
    np.testing.assert_allclose(out["theta"], [0.0, 0.0])


def test_sliding_along_a_column_the_normal_at_the_tool_follows_its_curvature():
    # A vertical column of radius r = 0.6 m, axis at (2.1, 0), surface x = 2.1 - sqrt(r^2 -
    # y^2): the tool slides along y at 0.1 m/s, its axis kept on x_W. After 0.3 s the fitted
    # curvature is 1/r, and the normal at the tcp is the column's there (to 0.02 deg), where
    # a plane fitted over the path would lag it by memory x v / r.
    r, v, memory = 0.6, 0.1, 0.5
    rig = Rig(curvature_max=1 / r, memory_s=memory)
    rig_lead = Rig(curvature_max=1 / r, memory_s=memory, lead_s=0.2)

    def ranges_at(y0):
        out = []
        for y, z in YZ:  # beam along x_W from (1.40 - setback, y0 + y, z)
            out.append(2.1 - math.sqrt(r * r - (y0 + y) ** 2) - (1.40 - SETBACK))
        return out

    def normal_angle(y):  # theta_z of the column's normal at y: it turns towards -y
        return -math.atan(y / math.sqrt(r * r - y * y))

    for k in range(31):  # 31 samples, 10 ms apart
        y0 = v * 0.01 * k
        for each in (rig, rig_lead):
            each.t = 0.01 * k
            each.step(ranges_at(y0), tool(p_WT=(1.40, y0, 0.0), v_WT=(0.0, v, 0.0)))
    y1 = v * 0.3 + v * H  # the outputs are for the next period: the tcp 0.1 mm further
    out = rig.out()
    assert out["theta"][1] == pytest.approx(normal_angle(y1), abs=math.radians(0.05))
    np.testing.assert_allclose(out["d_wall"], [min(ranges_at(y1))], atol=2e-5)
    # The lead: the normal where the tool will be lead_s = 0.2 s later.
    assert rig_lead.out()["theta"][1] == pytest.approx(normal_angle(y1 + 0.2 * v),
                                                       abs=math.radians(0.05))
    assert abs(normal_angle(y1 + 0.2 * v) - normal_angle(y1)) > math.radians(1.5)


def test_bad_arguments_name_themselves():
    with pytest.raises(ValueError, match="radar_yz"):
        WallEstimator(SETBACK, [[0.0, 0.0]] * 4)
    with pytest.raises(ValueError, match="memory_s"):
        WallEstimator(SETBACK, YZ, memory_s=0.0)
    with pytest.raises(ValueError, match="range_noise_std"):
        WallEstimator(SETBACK, YZ, range_noise_std=-1.0)
    assert MIN_RANGE_STD > 0


@pytest.mark.parametrize("reading", [math.nan, math.inf, -math.inf, 1e308, 1.8e308, -0.0,
                                     0.0, 5e-324, 2.2e-308, -0.01, 1.5])
def test_a_reading_that_is_no_range_is_a_dropout_never_a_state(reading):
    # Radar 2 reads each of these after ten samples of a square wall: NaN, +-inf, the
    # "max range" sentinels 1e308 and 1.8e308, -0.0, 0, the smallest denormal, a
    # denormal-sized number, a negative range, one beyond the 1 m max range. Its twin
    # reads +inf (no return): the state and every output must be the same, bit for bit.
    arm = tool()
    rigs = Rig(max_range=1.0), Rig(max_range=1.0)
    for rig, value in zip(rigs, (reading, math.inf)):
        for k in range(10):
            rig.step([0.12 + (1e-6 if k % 2 else -1e-6)] * 4, arm)
        rig.step([0.121, value, 0.12, 0.119], arm)
        rig.step([value] * 4, arm)  # then every radar
    odd, dark = (rig.context.get_discrete_state().get_vector().CopyToVector() for rig in rigs)
    np.testing.assert_array_equal(odd, dark)
    for name in ("d_wall", "theta", "normal", "feature", "misfit", "valid"):
        np.testing.assert_array_equal(rigs[0].out()[name], rigs[1].out()[name])
    assert np.all(np.isfinite(rigs[0].out()["theta"]))


def test_bad_range_limits_name_themselves():
    with pytest.raises(ValueError, match="min_range"):
        WallEstimator(SETBACK, YZ, min_range=0.0)
    with pytest.raises(ValueError, match="max_range"):
        WallEstimator(SETBACK, YZ, min_range=0.1, max_range=0.05)


# --- the shipped walls, ranges cast on their true geometry (tests/wall_sweeps.py) --------

TILT_MAX_DEG = 2.0
"""The disc's tilt against the wall's normal the task allows (the project's target: the
disc flat on the wall); the estimate it is turned by must be within it."""


@pytest.fixture(scope="module")
def swept():
    """name -> Sweep, each wall swept once for all the tests."""
    cache = {}

    def get(name, axis="tcp"):
        if (name, axis) not in cache:
            cache[name, axis] = sweep(name, axis=axis)
        return cache[name, axis]
    return get


@pytest.mark.parametrize("name", ["flat_area", "dome"])
def test_on_a_smooth_wall_the_normal_is_the_walls_and_every_sample_is_taken_in(swept, name):
    s = swept(name)
    assert s.error_tcp_deg.max() <= TILT_MAX_DEG
    assert s.since_accepted_s.max() == 0.0
    assert not s.feature.any()


def test_a_wavy_wall_the_quadric_misses_is_followed_not_rejected(swept):
    # 5 mm waves of 0.3 m wavelength miss the quadric over the radars' 170 mm footprint by
    # millimetres: the misfit learnt grows to that (the sensor's floor is 0.1 mm), every
    # sample is taken in, and no wave is taken for a feature.
    s = swept("wavy_wall")
    assert s.since_accepted_s.max() == 0.0
    assert s.misfit.max() > 10 * MIN_RANGE_STD
    assert not s.feature.any()


def test_the_fillet_of_an_inside_corner_is_a_feature_and_tilts_the_normal_little(swept):
    # The first pass runs 115 mm from the side wall: radars 2 and 3 (+y_T, towards the
    # corner) look at the 50 mm fillet, radars 1 and 4 at the wall.
    s = swept("inside_corner")
    seen = (s.feature != 0).any(axis=0)
    np.testing.assert_array_equal(seen, [False, True, True, False])
    assert s.error_tcp_deg.max() <= TILT_MAX_DEG
    assert s.since_accepted_s.max() == 0.0


def test_the_pipe_beside_the_disc_is_a_feature_and_does_not_tilt_the_normal(swept):
    # The disc follows the footprint's plane, which the pipe's fillet under its rim tilts by
    # 7 deg on the last pass; radars 1 and 2 (-z_T, towards the pipe) see the pipe nearer
    # than the wall: a feature (+1), left out; the normal stays the wall's under the tcp.
    s = swept("pipe_wall", axis="footprint")
    seen = (s.feature != 0).any(axis=0)
    np.testing.assert_array_equal(seen, [True, True, False, False])
    assert set(np.unique(s.feature[:, :2])) == {0.0, 1.0}
    assert s.error_tcp_deg.max() <= TILT_MAX_DEG
