"""The compiled kernels of ``WallEstimator``: its measurement update and its outputs.

Every function works on plain float arrays (``grinding.compiled.kernel``: numba, cached on disk): the block's
configuration (``config``), its state vector (``initial_state``; the layout below) and the
tool's pose. The equations are the block's docstring's. Written as scalar loops on purpose:
numba compiles array expressions (matmul, ``where``, ``outer``) ten times slower, and a
fresh machine compiles these once.
"""

import math

import numpy as np
from grinding.compiled import kernel

# The configuration's scalars, by index.
SETBACK, VARIANCE, MEMORY, GATE, RESET, FEATURE, DELAY, LEAD, PERIOD, MIN_R, MAX_R = range(11)
PRIOR = 11  # to 17: Lambda_0's diagonal
# The state vector, by index (slices written out in the kernels).
THETA, R_FW, P_WF, READY, LAMBDA, ETA, HELD = 0, 6, 15, 18, 19, 55, 61
REJECTED, T_LAST, S2, COUNT, FLAG = 65, 66, 67, 68, 72
STATE_SIZE = 76


def config(*, setback, yz, planes, variance, prior, memory, gate, reset, feature, delay,
           lead, period, min_range, max_range):
    """The kernels' configuration: (scalars, yz (4x2), planes (16: 1 where the radars of that
    bit mask span a plane))."""
    c = np.zeros(17)
    c[[SETBACK, VARIANCE, MEMORY, GATE, RESET, FEATURE, DELAY, LEAD, PERIOD, MIN_R,
       MAX_R]] = (setback, variance, memory, gate, reset, feature, delay, lead, period,
                  min_range, max_range)
    c[PRIOR:PRIOR + 6] = prior
    return c, np.ascontiguousarray(yz, dtype=float), np.asarray(planes, dtype=float)


def initial_state(variance):
    """The state before any sample: no estimate, no returns held, the misfit at the noise."""
    x = np.zeros(STATE_SIZE)
    x[HELD:HELD + 4] = math.inf
    x[S2] = variance
    return x


def sanitised(c, ranges) -> np.ndarray:
    """``ranges`` with every reading that is no range (not in [c[MIN_R], c[MAX_R]]) as
    +inf (no return)."""
    return _sanitise(c, np.asarray(ranges, dtype=float))


def sees_plane(config, ranges) -> float:
    """1.0 when the readings that are returns (``_sanitise``) are three or more, not on one
    line, else 0.0."""
    c, _, planes = config
    return planes[_mask(_sanitise(c, ranges))]


def update(config, x, ranges, t, R_WT, p_WT, v_WT, J_WS, v, out):
    """The periodic update at time ``t`` (s): a new sample measured into ``x`` (in place),
    then the outputs for the next period written into ``out`` (11: d_wall, theta (2),
    normal (3), feature (4), misfit). Returns whether the sample was new."""
    return _update(*config, x, ranges, t, R_WT, p_WT, v_WT, J_WS, v, out)


def update_blind(config, x, ranges, out):
    """The update without a pose (a non-finite reading of the encoders): a new sample is
    held, not measured; the outputs are the raw ones and the normal NaN (to be held).
    Returns whether the sample was new."""
    return _update_blind(config[0], x, ranges, out)


@kernel
def _sanitise(c, ranges):
    r = np.empty(4)
    for i in range(4):
        ri = ranges[i]
        r[i] = ri if c[MIN_R] <= ri <= c[MAX_R] else math.inf  # NaN fails both
    return r


@kernel
def _mask(r):
    m = 0
    for i in range(4):
        if r[i] < math.inf:
            m |= 1 << i
    return m


@kernel
def _hold_if_new(x, r):
    """True when ``r`` differs from the held sample."""
    new = False
    for i in range(4):
        if r[i] != x[HELD + i]:
            new = True
    return new


@kernel
def _update_blind(c, x, ranges, out):
    r = _sanitise(c, ranges)
    new = _hold_if_new(x, r)
    if new:
        for i in range(4):
            x[HELD + i] = r[i]
    _raw_outputs(x, out)
    for k in range(3, 6):
        out[k] = math.nan
    return new


@kernel
def _update(c, yz, planes, x, ranges, t, R_WT, p_WT, v_WT, J_WS, v, out):
    w = np.zeros(3)
    for i in range(3):
        for j in range(6):
            w[i] += J_WS[i, j] * v[j]
    r = _sanitise(c, ranges)
    new = _hold_if_new(x, r)
    if new:
        _measure(c, yz, planes, x, r, t, R_WT, p_WT, v_WT, w)
    _outputs(c, yz, x, R_WT, p_WT, v_WT, w, out)
    return new


@kernel
def _turned(R, w, s):
    """R turned by the small rotation s w (rad): R + s [w]x R."""
    M = np.empty((3, 3))
    for j in range(3):
        a, b, d = R[0, j], R[1, j], R[2, j]
        M[0, j] = a + s * (w[1] * d - w[2] * b)
        M[1, j] = b + s * (w[2] * a - w[0] * d)
        M[2, j] = d + s * (w[0] * b - w[1] * a)
    return M


@kernel
def _phi(y, z, out):
    out[0], out[1], out[2] = 1.0, y, z
    out[3], out[4], out[5] = 0.5 * y * y, y * z, 0.5 * z * z


@kernel
def _cholesky(A):
    L = np.zeros((6, 6))
    for j in range(6):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            raise ValueError("WallEstimator: information matrix not positive definite")
        L[j, j] = math.sqrt(s)
        for i in range(j + 1, 6):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / L[j, j]
    return L


@kernel
def _forward(L, b):
    """y with L y = b."""
    y = np.empty(6)
    for i in range(6):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * y[k]
        y[i] = s / L[i, i]
    return y


@kernel
def _store(x, Lam, eta):
    """Lambda and eta into the state, and theta = Lambda^-1 eta."""
    for a in range(6):
        x[ETA + a] = eta[a]
        for b in range(6):
            x[LAMBDA + 6 * a + b] = Lam[a, b]
    L = _cholesky(Lam)
    y = _forward(L, eta)
    for i in range(5, -1, -1):  # L^T theta = y
        s = y[i]
        for k in range(i + 1, 6):
            s -= L[k, i] * x[THETA + k]
        x[THETA + i] = s / L[i, i]


@kernel
def _add(Lam, eta, phi, value, weight):
    for a in range(6):
        eta[a] += weight * value * phi[a]
        for b in range(6):
            Lam[a, b] += weight * phi[a] * phi[b]


@kernel
def _start(c, yz, x, r, R_WT, p_WT):
    """The estimate from one sample's returns alone, in F = T at the sample's time."""
    Lam, eta, phi = np.zeros((6, 6)), np.zeros(6), np.empty(6)
    for a in range(6):
        Lam[a, a] = c[PRIOR + a]
    for i in range(4):
        if r[i] < math.inf:
            _phi(yz[i, 0], yz[i, 1], phi)
            _add(Lam, eta, phi, r[i] - c[SETBACK], 1.0 / x[S2])
    for a in range(3):
        x[P_WF + a] = p_WT[a]
        for b in range(3):
            x[R_FW + 3 * a + b] = R_WT[b, a]
    x[READY] = 1.0
    for k in range(8):
        x[COUNT + k] = 0.0
    _store(x, Lam, eta)


@kernel
def _measure(c, yz, planes, x, r, t, R_WT, p_WT, v_WT, w):
    """Sample ``r`` (returns finite) into the state ``x``, at time ``t``."""
    mask = _mask(r)
    valid = planes[mask] > 0.5
    if mask != 0:
        delay = c[DELAY]
        p = np.empty(3)
        for a in range(3):
            p[a] = p_WT[a] - delay * v_WT[a]  # the pose when the sample was taken
        R = _turned(R_WT, w, -delay)
        if x[READY] < 0.5:
            if valid:
                _start(c, yz, x, r, R, p)
                x[REJECTED], x[T_LAST] = 0.0, t
        else:
            _fit(c, yz, planes, x, r, t, R, p, valid)
    for i in range(4):
        x[HELD + i] = r[i]


@kernel
def _features(c, x, returned, off, e):
    """The features' counts and flags in x: a radar off the fit one way (nearer, or no
    return: beyond), ``c[FEATURE]`` samples in a row, while two others fit."""
    on_wall = 0
    for i in range(4):
        if returned[i] and not off[i]:
            on_wall += 1
    for i in range(4):
        if returned[i] and not off[i]:
            x[COUNT + i], x[FLAG + i] = 0.0, 0.0
            continue
        sign = 1.0 if returned[i] and e[i] < 0.0 else -1.0  # nearer; no return: beyond
        count = x[COUNT + i]
        x[COUNT + i] = count + sign if count * sign > 0.0 else sign
        if abs(x[COUNT + i]) >= c[FEATURE] and on_wall >= 2:
            x[FLAG + i] = sign


@kernel
def _fit(c, yz, planes, x, r, t, R_WT, p_WT, valid):
    """The gate, the features, the step test, the misfit and the fit of one sample."""
    Lam = np.empty((6, 6))
    for a in range(6):
        for b in range(6):
            Lam[a, b] = x[LAMBDA + 6 * a + b]
    L = _cholesky(Lam)
    s2, gate = x[S2], c[GATE]
    e, g, xs, phis = np.zeros(4), np.zeros(4), np.zeros(4), np.zeros((4, 6))
    returned, off = np.zeros(4, np.bool_), np.zeros(4, np.bool_)
    q, p_F = np.empty(3), np.empty(3)
    for i in range(4):
        if not r[i] < math.inf:
            continue
        returned[i] = True
        p_T = (r[i] - c[SETBACK], yz[i, 0], yz[i, 1])
        for a in range(3):  # the point in W, less F's origin
            q[a] = (R_WT[a, 0] * p_T[0] + R_WT[a, 1] * p_T[1] + R_WT[a, 2] * p_T[2]
                    + p_WT[a] - x[P_WF + a])
        for a in range(3):
            p_F[a] = (x[R_FW + 3 * a] * q[0] + x[R_FW + 3 * a + 1] * q[1]
                      + x[R_FW + 3 * a + 2] * q[2])
        _phi(p_F[1], p_F[2], phis[i])
        y = _forward(L, phis[i])
        fit, spread = 0.0, 0.0
        for a in range(6):
            fit += phis[i, a] * x[THETA + a]
            spread += y[a] * y[a]
        xs[i], e[i] = p_F[0], p_F[0] - fit
        # A feature's radar is back on the wall when it reads as the wall's noise and
        # misfit say, not merely within the fit's uncertainty where nothing was taken in.
        g[i] = gate * math.sqrt(s2 if x[FLAG + i] != 0.0 else s2 + spread)
        off[i] = abs(e[i]) > g[i]
    _features(c, x, returned, off, e)
    # A step: three returns or more of the surface off it, all the same way.
    n_pos, n_neg, n_wall, u = 0, 0, 0, 0.0
    for i in range(4):
        if returned[i] and x[FLAG + i] == 0.0:
            n_wall += 1
            u += min(e[i] * e[i], g[i] * g[i])  # the misfit: residuals clipped (Huber)
            if off[i] and e[i] > 0.0:
                n_pos += 1
            elif off[i] and e[i] < 0.0:
                n_neg += 1
    moved = (n_pos >= 3 and n_neg == 0) or (n_neg >= 3 and n_pos == 0)
    x[REJECTED] = x[REJECTED] + 1.0 if moved else 0.0
    if x[REJECTED] >= c[RESET] and valid:
        _start(c, yz, x, r, R_WT, p_WT)
        x[REJECTED], x[T_LAST] = 0.0, t
        return
    forget = math.exp(-(t - x[T_LAST]) / c[MEMORY])
    if n_wall > 0:
        x[S2] = max(forget * s2 + (1.0 - forget) * u / n_wall, c[VARIANCE])
    mask = 0
    for i in range(4):
        if returned[i] and x[FLAG + i] == 0.0 and not off[i]:
            mask |= 1 << i
    if mask == 0:
        return
    if planes[mask] < 0.5:
        forget = 1.0  # returns on a line: they replace nothing of what they cannot see
    eta = np.empty(6)
    for a in range(6):
        eta[a] = forget * x[ETA + a]
        for b in range(6):
            Lam[a, b] = forget * Lam[a, b] + ((1.0 - forget) * c[PRIOR + a] if a == b else 0.0)
    for i in range(4):
        if mask & (1 << i):
            _add(Lam, eta, phis[i], xs[i], 1.0 / x[S2])
    _store(x, Lam, eta)
    x[T_LAST] = t


@kernel
def _surface_at(x, y, z, n):
    """The height s (m) of the quadric theta at (y, z) in F, returned, and its unit normal
    into the wall written into ``n``."""
    a, b, cc, k_yy, k_yz, k_zz = x[0], x[1], x[2], x[3], x[4], x[5]
    s = a + b * y + cc * z + 0.5 * k_yy * y * y + k_yz * y * z + 0.5 * k_zz * z * z
    s_y, s_z = b + k_yy * y + k_yz * z, cc + k_yz * y + k_zz * z
    norm = math.sqrt(1.0 + s_y * s_y + s_z * s_z)
    n[0], n[1], n[2] = 1.0 / norm, -s_y / norm, -s_z / norm
    return s


@kernel
def _raw_outputs(x, out):
    d_wall = math.inf
    for i in range(4):
        d_wall = min(d_wall, x[HELD + i])  # eq. (9), raw
    out[0], out[1], out[2] = d_wall, 0.0, 0.0
    for i in range(4):
        out[6 + i] = x[FLAG + i]
    out[10] = math.sqrt(x[S2])


@kernel
def _in_T(R_FT, n_F, n_T):
    for a in range(3):
        n_T[a] = R_FT[0, a] * n_F[0] + R_FT[1, a] * n_F[1] + R_FT[2, a] * n_F[2]


@kernel
def _outputs(c, yz, x, R_WT, p_WT, v_WT, w, out):
    """The outputs at t_k+1 from the estimate and the pose then (p_WT + h v_WT, R_WT turned
    by h w_WT: the tool's motion over a period)."""
    _raw_outputs(x, out)
    if x[READY] < 0.5:
        for a in range(3):
            out[3 + a] = R_WT[a, 0]
        return
    h = c[PERIOD]
    R = _turned(R_WT, w, h)
    R_FT, q, a_F, d = np.empty((3, 3)), np.empty(3), np.empty(3), np.empty(3)
    for a in range(3):
        d[a] = p_WT[a] + h * v_WT[a] - x[P_WF + a]
        for b in range(3):
            R_FT[a, b] = (x[R_FW + 3 * a] * R[0, b] + x[R_FW + 3 * a + 1] * R[1, b]
                          + x[R_FW + 3 * a + 2] * R[2, b])
    for a in range(3):
        q[a] = x[R_FW + 3 * a] * d[0] + x[R_FW + 3 * a + 1] * d[1] + x[R_FW + 3 * a + 2] * d[2]
        a_F[a] = c[LEAD] * (x[R_FW + 3 * a] * v_WT[0] + x[R_FW + 3 * a + 1] * v_WT[1]
                            + x[R_FW + 3 * a + 2] * v_WT[2])
    x0, y0, z0 = q[0], q[1], q[2]
    n_F, n_T = np.empty(3), np.empty(3)
    s = _surface_at(x, y0, z0, n_F)
    for a in range(3):  # the normal in W: R_FW^T n_F
        out[3 + a] = x[R_FW + a] * n_F[0] + x[R_FW + 3 + a] * n_F[1] + x[R_FW + 6 + a] * n_F[2]
    _in_T(R_FT, n_F, n_T)
    nx, ny, nz = n_T[0], n_T[1], n_T[2]
    if nx <= 0.0:  # the wall behind the radars' plane: no usable estimate
        out[0], out[1], out[2] = math.inf, 0.0, 0.0
        for a in range(3):
            out[3 + a] = R[a, 0]
        return
    # eq. (9): the nearest of the radars that see the wall, on the tangent plane at the
    # tcp (n_T . p = e) plus the curvature's sag under each radar.
    e = (s - x0) * n_F[0]
    d_wall = math.inf
    for i in range(4):
        if x[HELD + i] < math.inf:
            y, z = yz[i, 0], yz[i, 1]
            Y = R_FT[1, 1] * y + R_FT[1, 2] * z
            Z = R_FT[2, 1] * y + R_FT[2, 2] * z
            sag = 0.5 * x[3] * Y * Y + x[4] * Y * Z + 0.5 * x[5] * Z * Z
            d_wall = min(d_wall, c[SETBACK] + (e - ny * y - nz * z + sag) / nx)
    # eq. (21): the normal where the tool will be once the orientation command, a lag of
    # lead_s, has followed it (on a flat wall the normal at the tcp).
    if c[LEAD] > 0.0:
        _surface_at(x, y0 + a_F[1], z0 + a_F[2], n_F)
        _in_T(R_FT, n_F, n_T)
        nx, ny, nz = n_T[0], n_T[1], n_T[2]
    out[0], out[1], out[2] = d_wall, math.atan(-nz / nx), math.atan(ny / nx)
