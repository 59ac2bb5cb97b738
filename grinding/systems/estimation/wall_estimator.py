"""The wall's surface in the world from the radars and the encoders (paper Sec. II-E, eqs. 9
and 21): the radar-based orientation, as an estimator of a wall that does not move."""

import itertools
import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from grinding.systems.arguments import number, radar_mounts
from grinding.model.arm_state import ArmState
from grinding.systems.estimation import wall_fit

MIN_RANGE_STD = 1e-4
"""m: the weight of a range is never that of a reading better than this."""
MIN_CURVATURE_STD = 0.1
"""1/m: the prior standard deviation of each curvature, at least (a flat wall's unevenness:
a 10 m radius)."""
MIN_RANGE = 1e-3
"""m: the shortest range a reading can be (no 1D radar or time-of-flight sensor ranges
nearer than its own window); anything nearer, zero and -0.0 included, is a dropout."""
_COLLINEAR_RTOL = 1e-6


class WallEstimator(LeafSystem):
    r"""The wall's surface, fixed in the world W, estimated from the four 1-D radars riding on
    the tool and the tool's pose from the encoders; from it, eq. (9)'s D_wall and eq. (21)'s
    (theta_y, theta_z) at every control period.

    .. pydrake_system::

        name: WallEstimator
        input_ports:
        - ranges
        - arm_state
        output_ports:
        - d_wall
        - theta
        - valid
        - normal
        - feature
        - misfit

    **Ports.** ``ranges`` (4, m): radar i's range along +x_T from its origin o_i = (-setback,
    y_i, z_i) in T. A reading that is not a number in [``min_range``, ``max_range``] is a
    dropout (no return), never a state: NaN, +-inf, a "max range" sentinel such as 1.8e308,
    a negative range, 0, -0.0, a denormal. ``arm_state`` (abstract ``ArmState``): the
    controller's model at the estimated joint state (``ArmModel``): the tool frame T's pose
    X_WT and velocity v_WT. Outputs (the paper's eq. 9 and 21, from the estimate):
    ``d_wall`` (1, m) eq. (9), the smallest range the radars that returned in the latest
    sample would read now, +inf when none returned (the raw smallest range before the first
    estimate); ``theta`` (2, rad) eq. (21), (theta_y, theta_z) of the estimated wall normal
    in T, n_T ~ (1, tan theta_z, -tan theta_y), taken ``lead_s`` ahead on the tool's path
    (below), (0, 0) before the first estimate; ``valid`` (1): 1 when the sample at the
    input has at least three returns not on one line (the radars see the wall's plane),
    else 0 (direct feedthrough from ``ranges``, the one output that is not state);
    ``normal`` (3): the estimated wall's unit inward normal at the tcp, in W (the disc axis
    before the first estimate); ``feature`` (4): per radar, +1 while it sees a feature
    nearer than the wall under the disc (an inside corner's fillet, a step up), -1 farther
    (an edge, a step down, a recess), 0 on the wall (below); ``misfit`` (1, m): the
    standard deviation of the returns about the fitted surface, the sensor's noise and the
    model's misfit together (below). Never NaN.

    **Model.** The wall does not move, the radars move with the tool: each return is a point
    of the wall in W, p = p_WT(t_s) + R_WT(t_s) (o_i + r_i x), with t_s = t - ``sample_delay_s``
    the time the sample was taken (p_WT - delay v_WT, R_WT turned back by delay w_WT). In a
    frame F fixed in W (T's pose at the first sample with three returns) the surface near
    the tool is the quadric

        x_F = phi(y, z)^T theta,   phi = [1, y, z, y^2 / 2, y z, z^2 / 2],
        theta = [a, b, c, k_yy, k_yz, k_zz]

    (a plane with its curvatures: a column of radius r along z has k_yy = 1/r). theta is
    weighted recursive least squares in information form with exponential forgetting
    towards a prior, at each sample with returns accepted (below), weighted by the
    returns' variance s^2 then::

        Lambda <- l Lambda + (1 - l) Lambda_0 + sum_i phi_i phi_i^T / s^2
        eta    <- l eta + sum_i phi_i x_i / s^2,     theta = Lambda^-1 eta

    with l = exp(-dt / ``memory_s``), dt the time since the last accepted return, and the
    prior Lambda_0 = diag(eps, eps, eps, 1/k0^2, 1/k0^2, 1/k0^2), k0 = max(``curvature_max``,
    MIN_CURVATURE_STD), eps = 1e-6 (no prior on the plane), mean 0. A wall that does not move
    averages the radars' noise over ``memory_s`` whatever the tool does; the curvature keeps the
    normal at the tool right while it slides along a column (a plane fitted over the path would
    lag the turning normal by memory x v / r).

    **The misfit.** A quadric does not describe every wall: over the radars' footprint and
    the path of the last ``memory_s`` a wavy wall misses it by millimetres, far more than a
    radar's noise. The returns' variance about the fit is s^2 = sigma^2 + m^2, sigma =
    max(``range_noise_std``, MIN_RANGE_STD) the sensor's, m^2 the model's misfit, learnt
    from the returns themselves at each sample (Huber's scale estimate: each residual
    clipped at the gate, so a spike moves it little and a surface the fit keeps missing
    moves it until the gate takes that surface in)::

        s^2 <- l s^2 + (1 - l) mean_i min(e_i^2, g_i^2),   s^2 >= sigma^2

    over the returns on the wall (not on a feature). On a plane the misfit stays at the
    noise; on the wavy wall it grows to the waves' departure from the quadric, and the wall
    is followed, not rejected.

    **Gate, features and steps.** A return whose residual e_i = x_i - phi_i^T theta exceeds
    g_i = ``outlier_sigmas`` x sqrt(s^2 + phi_i^T Lambda^-1 phi_i) is left out of the fit
    (a spike, a radar looking into a hole, a burst of noise beyond the data sheet's). A
    radar left out ``feature_samples`` samples in a row with one sign, while two others or
    more are on the wall, sees a feature beside the surface under the disc: nearer
    (``feature`` +1: an inside corner's fillet, a step up, an obstacle) or farther (-1: an
    edge, a step down, a recess, the hole beside the rim). Its returns stay out of the fit
    and of the misfit until one of them is back within ``outlier_sigmas`` x s of the fit
    (the gate without the fit's own uncertainty, which grows where no return has been
    taken in): the feature does not tilt the estimate of the surface the disc is on. A
    sample whose returns taken in lie on one line (two radars on a fillet, the other two
    on the wall) forgets nothing (l = 1): the slope across that line, which it cannot see,
    is held as the last samples that saw it left it. When three returns or more of a
    sample are left out, all off the wall the same way, ``reset_samples`` samples in a
    row, the wall has changed under the disc (a step): the estimate restarts from that
    sample (F = T then), as it starts from the first. (Noise beyond the gate scatters both
    ways: with four returns all one way by chance 1 in 8, five samples in a row 1 in 32768.)

    **Outputs**, discrete state written by the update at t_k for t_k+1 from theta and the pose
    then, p_WT + h v_WT and R_WT turned by h w_WT (the samples arrive at the radars' rate, the
    pose at the control rate; over a period the tcp moves 0.1 mm at 0.1 m/s, which this
    predicts to a micrometre): (y0, z0, x0) the tcp in F, the surface's height s and slope
    (s_y, s_z) there, the normal n_F = (1, -s_y, -s_z) / |.| (into the wall), n_T = R_FT^T n_F
    (eq. 21's angles). Radar i would read, on the tangent plane n_T . p = e with
    e = n_F,x (s - x0), plus the curvature's sag h_i = phi(Y_i, Z_i)^T theta's quadratic part
    (Y_i, Z_i its offset in F's y, z)::

        r_i = setback + (e - n_T,y y_i - n_T,z z_i + h_i) / n_T,x

    With three exact returns on a flat wall this is eq. (21) (corrected) and eq. (9) exactly.
    ``theta`` is the normal at (y0, z0) + ``lead_s`` v_WT's projection: the orientation command
    (OrientationCommand) follows theta with a first-order lag of 1 / gain, which lags a normal
    turning at rate w (sliding at v along a column of radius r: w = v / r) by w / gain; fed
    the normal where the tool will be 1 / gain later, it lags none (on the 0.6 m column at
    0.1 m/s, 1.9 deg less at a gain of 5/s). On a flat wall the lead changes nothing.

    **Cost.** One Python callback per period, the update, around compiled kernels
    (``grinding.systems.estimation.wall_fit``): a sample (at the radars' rate) is one 6x6 Cholesky
    factorisation and its solves, a period without one a comparison of the four ranges; then
    the outputs' few scalar operations. ``valid`` is recomputed when the held sample changes.

    Arguments: ``setback`` (m, >= 0) and ``radar_yz`` (4x2, m): the radars' origins in T
    (``grinding.model.robot.radar_geometry``), not all on one line; ``range_noise_std`` (m, >= 0):
    the radars' noise (their data sheet); ``curvature_max`` (1/m, >= 0): the most curved wall
    the task expects (``controller.wall_curvature_max``); ``memory_s`` (s, > 0);
    ``outlier_sigmas`` (> 0); ``reset_samples`` (>= 1); ``feature_samples`` (>= 1);
    ``sample_delay_s`` (s, >= 0): how old a sample is when it is read (the radars' output is
    a held sample read one control period after it was taken); ``lead_s`` (s, >= 0): the
    orientation command's lag, 1 / its gain; ``control_period_s`` (s, > 0); ``min_range``,
    ``max_range`` (m, 0 < min_range < max_range): the readings a radar can give (its data
    sheet's range).
    """

    def __init__(self, setback, radar_yz, range_noise_std=0.0, curvature_max=0.0,
                 memory_s=0.5, outlier_sigmas=4.0, reset_samples=5, sample_delay_s=1e-3,
                 lead_s=0.0, control_period_s=1e-3, feature_samples=5, min_range=MIN_RANGE,
                 max_range=1.0):
        super().__init__()
        setback, yz = radar_mounts(setback, radar_yz)
        planes = np.zeros(16)  # by the mask of the radars that returned: do they span a plane
        for k in (3, 4):
            for subset in itertools.combinations(range(4), k):
                pts = yz[list(subset)]
                sv = np.linalg.svd(pts - pts.mean(axis=0), compute_uv=False)
                if sv[-1] > _COLLINEAR_RTOL * max(sv[0], np.finfo(float).tiny):
                    planes[sum(1 << i for i in subset)] = 1.0
        if not planes[15]:
            raise ValueError(f"radar_yz must not place all four radars on one line, got "
                             f"{yz.tolist()}")
        sigma = max(number(range_noise_std, "range_noise_std", minimum=0.0, unit="m"),
                    MIN_RANGE_STD)
        k0 = max(number(curvature_max, "curvature_max", minimum=0.0, unit="1/m"),
                 MIN_CURVATURE_STD)
        min_range = number(min_range, "min_range", above=0.0, unit="m")
        max_range = number(max_range, "max_range", above=min_range, unit="m")
        h = number(control_period_s, "control_period_s", above=0.0, unit="s")
        self._config = wall_fit.config(
            setback=setback, yz=yz, planes=planes, variance=sigma**2,
            prior=[1e-6] * 3 + [1.0 / k0**2] * 3,
            memory=number(memory_s, "memory_s", above=0.0, unit="s"),
            gate=number(outlier_sigmas, "outlier_sigmas", above=0.0),
            reset=int(number(reset_samples, "reset_samples", minimum=1)),
            feature=int(number(feature_samples, "feature_samples", minimum=1)),
            delay=number(sample_delay_s, "sample_delay_s", minimum=0.0, unit="s"),
            lead=number(lead_s, "lead_s", minimum=0.0, unit="s"), period=h,
            min_range=min_range, max_range=max_range)

        self._ranges_port = self.DeclareVectorInputPort(name="ranges", size=4)
        self._arm_port = self.DeclareAbstractInputPort(
            "arm_state", AbstractValue.Make(ArmState(np.zeros(6), np.zeros(6))))
        self._state = self.DeclareDiscreteState(wall_fit.initial_state(sigma**2))
        # The outputs, written by the update for the next period.
        self._outputs = [self.DeclareDiscreteState(initial) for initial in
                         ([math.inf], [0.0, 0.0], [1.0, 0.0, 0.0], [0.0] * 4, [sigma])]
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=h, offset_sec=0.0,
                                                update=self._update)
        for name, index in zip(("d_wall", "theta", "normal", "feature", "misfit"),
                               self._outputs):
            self.DeclareStateOutputPort(name, index)
        # valid: of the sample itself (recomputed when the held sample changes, 100 Hz).
        self.DeclareVectorOutputPort(
            name="valid", size=1, prerequisites_of_calc={self._ranges_port.ticket()},
            calc=lambda context, output: output.SetAtIndex(0, wall_fit.sees_plane(
                self._config, self._ranges_port.Eval(context).copy())))

    def _update(self, context, discrete_state):
        arm = self._arm_port.Eval(context)
        x = discrete_state.get_mutable_value(self._state)
        out = np.empty(11)
        ranges = self._ranges_port.Eval(context)
        if arm.finite:
            new = wall_fit.update(self._config, x, ranges, context.get_time(), arm.R_WT,
                                  arm.p_WT, arm.v_WT, arm.J_WS, arm.v, out)
        else:
            new = wall_fit.update_blind(self._config, x, ranges, out)
        d, th, n, f, m = self._outputs
        discrete_state.set_value(d, out[:1])
        discrete_state.set_value(th, out[1:3])
        if out[3] == out[3]:  # NaN: hold the normal (no pose to turn it by)
            discrete_state.set_value(n, out[3:6])
        if new:  # the features and the misfit change with a sample only
            discrete_state.set_value(f, out[6:10])
            discrete_state.set_value(m, out[10:])


__all__ = ["WallEstimator", "MIN_RANGE_STD", "MIN_CURVATURE_STD", "MIN_RANGE"]
