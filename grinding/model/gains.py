"""The controller's gains from the arm's model and the scenario: the design formulas.

The position loop's PD from a bandwidth (eq. 8, ``gains_from_bandwidth``); the normal
damping K_Dn from the operational inertia along the disc axis at the start
(``normal_damping``) and the seek force F_0 of eq. (14) (``seek_force``); the wrist admittance of eq. (18) (``admittance_gains``), its exact
discretization (``admittance_zoh``) and how much of a stiff wall's torque it feeds straight
back (``feedthrough_gain``), from which its inertia M_i, so omega_i, follows
(``admittance_frequency``); each wrist joint's share of the stiffness
(``stiffness_shares``); the inner PD's bandwidth from the control period
(``inner_pd_bandwidth``). The design notes (docs/design-notes.md) derive each.
"""

import math

import numpy as np
from pydrake.systems.analysis import DiscreteTimeApproximation
from pydrake.systems.primitives import LinearSystem

from grinding.model.arm_state import ArmState, WristRoles
from grinding.scenario import Controller, ScenarioError, Task, Wrist

_N = 3  # the wrist joints 4, 5, 6


def gains_from_bandwidth(omega_n, zeta=1.0):
    """Returns (K_Pr, K_Dr) = (omega_n^2, 2 zeta omega_n) for eq. (8).

    These place both closed-loop poles of e'' + K_Dr e' + K_Pr e = 0 at natural
    frequency ``omega_n`` (rad/s) with damping ratio ``zeta`` (1 = critically
    damped). Scalars give floats; length-3 vectors give (3,) arrays.
    """
    omega = np.asarray(omega_n, dtype=float)
    damping = np.asarray(zeta, dtype=float)
    if not np.all(np.isfinite(omega)) or not np.all(omega > 0.0):
        raise ValueError(f"omega_n must be finite and positive (rad/s), got {omega_n!r}")
    if not np.all(np.isfinite(damping)) or not np.all(damping > 0.0):
        raise ValueError(f"zeta must be finite and positive, got {zeta!r}")
    omega, damping = np.broadcast_arrays(omega, damping)
    K_Pr = omega**2
    K_Dr = 2.0 * damping * omega
    if K_Pr.ndim == 0:
        return float(K_Pr), float(K_Dr)
    return K_Pr, K_Dr


def admittance_gains(omega_i, zeta_i, M_i):
    """(M_i, D_i, K_i) of eq. (18) for a natural frequency and damping ratio.

    ``K_i = M_i omega_i^2`` and ``D_i = 2 zeta_i sqrt(M_i K_i) = 2 zeta_i M_i omega_i``, with
    ``omega_i`` in rad/s (> 0), ``zeta_i`` dimensionless (>= 0) and ``M_i`` in kg m^2 (> 0);
    D_i in N m s/rad, K_i in N m/rad. Scalars give floats; vectors broadcast to arrays.
    """
    values = {}
    for name, value, allow_zero in (
        ("omega_i", omega_i, False), ("zeta_i", zeta_i, True), ("M_i", M_i, False)
    ):
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be a number or an array of numbers, got {value!r}")
        ok = arr >= 0.0 if allow_zero else arr > 0.0
        if not np.all(np.isfinite(arr)) or not np.all(ok):
            bound = ">= 0" if allow_zero else "> 0"
            raise ValueError(f"{name} must be finite and {bound}, got {value!r}")
        values[name] = arr
    omega, zeta, M = np.broadcast_arrays(values["omega_i"], values["zeta_i"], values["M_i"])
    K = M * omega**2
    D = 2.0 * zeta * np.sqrt(M * K)
    if M.ndim == 0:
        return float(M), float(D), float(K)
    return M.copy(), D, K


def admittance_zoh(M, D, K, h):
    """(A_d, B_d): the exact zero-order-hold discretization of eqs. (16)-(17) per joint,
    state (q_ref (3), qdot_ref (3)), input tau_ext (3); M, D, K of shape (3,)."""
    A = np.block([[np.zeros((_N, _N)), np.eye(_N)], [-np.diag(K / M), -np.diag(D / M)]])
    B = np.vstack([np.zeros((_N, _N)), np.diag(1.0 / M)])
    discrete = DiscreteTimeApproximation(
        LinearSystem(A, B, np.zeros((0, 2 * _N)), np.zeros((0, _N))), h)
    return np.array(discrete.A()), np.array(discrete.B())


def feedthrough_gain(inertia, M_i, D_i, K_i, K_p, K_d, control_period_s):
    """Per joint 4-6, d tau / d tau_ext within one period (eqs. 16-20): how much of the
    environment's torque the wrist puts straight back on its joint,
    I (1 - D_i b_v - K_i b_p) / M_i + I (K_p b_p + K_d b_v), with (b_p, b_v) the
    zero-order-hold input column of eqs. (16)-(17) (~ (h^2 / 2 M_i, h / M_i)) and I the
    joint's own inertia (kg m^2, the diagonal of H[3:6, 3:6]). Against a stiff wall the
    torque comes straight back: above 1 the wrist oscillates at half the control rate."""
    M, D, K, K_p, K_d, inertia = (np.broadcast_to(np.asarray(x, dtype=float), (_N,))
                                  for x in (M_i, D_i, K_i, K_p, K_d, inertia))
    B_d = admittance_zoh(M, D, K, float(control_period_s))[1]
    b_p, b_v = np.diag(B_d[:_N]), np.diag(B_d[_N:])
    return inertia * ((1.0 - D * b_v - K * b_p) / M + K_p * b_p + K_d * b_v)


def axis_inertia(start: ArmState) -> float:
    """kg: Lambda_nn, the operational inertia of eq. (2) (joints 1-3) along the disc axis
    at ``start``."""
    J_a, H_a = start.J_WT[:, :3], start.H[:3, :3]
    Lambda = np.linalg.inv(J_a @ np.linalg.solve(H_a, J_a.T))
    n = start.R_WT[:, 0]
    return float(n @ Lambda @ n)


def seek_force(c: Controller, task: Task, start: ArmState, K_Dn: float) -> float:
    """N: F_0 of eq. (14), ``controller.seek_force`` if given, else the push that closes
    the last gap at the speed the force ramp asks of the design wall: (1 + K_PF) F_0 =
    Lambda_nn K_Dn v with v = F_final / (w k), k the design wall's stiffness (the hybrid
    law's normal damping turns the push into that speed, ForceLoop). ScenarioError if the
    push is not above the contact threshold (the ramp starts when it is measured)."""
    if c.seek_force is not None:
        return float(c.seek_force)
    speed = task.force / (task.force_ramp_s * c.design_contact_stiffness)
    push = axis_inertia(start) * K_Dn * speed
    if not push > c.contact_force_threshold:
        raise ScenarioError(
            f"controller.seek_force: the arm's model gives a push of {push:.3g} N, not above "
            f"controller.contact_force_threshold = {c.contact_force_threshold} N: give it")
    return float(push / (1 + c.K_PF))


def normal_damping(c: Controller, start: ArmState) -> float:
    """K_Dn (1/s): ``controller.K_Dn`` if given, else from the model at the start:
    K_Dn = 2 zeta_f omega_f - d / Lambda_nn with omega_f = sqrt((1 + K_PF) k / Lambda_nn),
    Lambda_nn the operational inertia of eq. (2) along the disc axis (``start``: the arm's
    state at the start, at rest), k and d the design wall's (``controller``). ScenarioError
    if it would be negative."""
    if c.K_Dn is not None:
        return float(c.K_Dn)
    lam = axis_inertia(start)
    omega_f = math.sqrt((1 + c.K_PF) * c.design_contact_stiffness / lam)
    K_Dn = 2 * c.force_damping_ratio * omega_f - c.design_contact_damping / lam
    if K_Dn < 0:
        raise ScenarioError(
            f"controller.force_damping_ratio = {c.force_damping_ratio!r}: too low for "
            f"this arm (Lambda_nn = {lam:.3g} kg): the wall's own damping gives more, "
            f"K_Dn would be {K_Dn:.3g} 1/s")
    return float(K_Dn)


INNER_PD = (100.0, 1e-3)
"""(rad/s, s): the wrist's inner PD bandwidth at the period it was designed for."""


def inner_pd_bandwidth(c: Controller) -> float:
    """rad/s: the wrist's inner PD (eq. 19), ``controller.wrist.omega_pd`` if given, else
    100 rad/s at a 1 ms control period h and 100 sqrt(1 ms / h) at another: omega h grows
    as sqrt(h) (0.1, 0.14, 0.2 at 1, 2, 4 ms). At a fixed 100 rad/s the discrete PD's phase
    lag rings the wrist at 2 ms and destabilises it at 4 ms with the joint observer's
    velocity; at a fixed omega h = 0.1 (25 rad/s at 4 ms) the wrist is too soft to hold
    the disc flat against the grinding torque. Between the two, the paper's scenario meets
    its bounds at 1, 2 and 4 ms with ideal and with realistic sensors (``scripts/rates.py``)."""
    if c.wrist.omega_pd is not None:
        return float(c.wrist.omega_pd)
    omega, period = INNER_PD
    return omega * math.sqrt(period / c.control_period)


def admittance_frequency(c: Controller, start: ArmState, shares, *,
                         check: bool = True) -> float:
    """omega_i (rad/s): ``controller.wrist.omega_i`` if given, else sqrt(K_i / M_i) with
    M_i the admittance inertia at which the wrist's feedthrough (``wrist_feedthrough``,
    largest over joints 4-6, each joint's own inertia H_ii at the start, the stiffness
    ``shares``) is ``controller.wrist.feedthrough_gain``, by bisection. ScenarioError if,
    with ``check``, a given omega_i feeds back with a gain of 1 or more (the operating
    point checks; the margins explore past the check)."""
    w, omega_pd = c.wrist, inner_pd_bandwidth(c)
    inertia = start.H.diagonal()[3:6]

    def gain(M_i):
        M, D, K = admittance_gains(math.sqrt(w.K_i / M_i) * np.sqrt(shares), w.zeta_i, M_i)
        return float(np.max(feedthrough_gain(inertia, M, D, K, omega_pd**2, 2 * omega_pd,
                                             c.control_period)))

    if w.omega_i is None:
        lo, hi = 1e-3 * inertia.max(), 1e3 * inertia.max()  # gain(lo) > 1 > gain(hi)
        for _ in range(100):  # bisection in log M_i: the gain falls as M_i grows
            mid = math.sqrt(lo * hi)
            if mid in (lo, hi):  # neighbouring floats: no step can move hi again
                break
            lo, hi = (mid, hi) if gain(mid) > w.feedthrough_gain else (lo, mid)
        return float(math.sqrt(w.K_i / hi))
    M_i = w.K_i / w.omega_i**2
    g = gain(M_i)
    if check and g >= 1.0:
        joint = int(np.argmax(inertia))
        raise ScenarioError(
            f"controller.wrist.K_i = {w.K_i!r}: above about {g * w.K_i:.0f} N m/rad with "
            f"omega_i = {w.omega_i} rad/s: K_i / omega_i^2 = {M_i:.3g} kg m^2 is the "
            f"admittance's inertia, and against joint {joint + 4}'s own "
            f"{inertia[joint]:.3g} kg m^2 it feeds the wall's torque back with gain "
            f"{g:.2f} (it must be < 1; or lower omega_i)")
    return float(w.omega_i)


def stiffness_shares(start: ArmState, roles: WristRoles) -> np.ndarray:
    """(3,): each wrist joint's stiffness as a share of ``controller.wrist.K_i``: 1 on the
    axle joint; on a pointing joint sin^2 of its axis's angle to the disc axis at the start
    (``start``), so that the disc yields to a moment in its plane by moment / K_i whatever
    the wrist. A pointing joint turns the disc axis about the part of its axis in the disc
    plane, of length sin(angle): a joint stiffness k there gives the disc k / sin^2 (1 on
    the project arm, whose pointing joints are square to the disc axis; 0.59 on the KUKA's
    A4, 50 deg from it at the start)."""
    u, axes = start.R_WT[:, 0], start.J_WS[:3, 3:]
    shares = np.ones(3)
    for i in roles.pointing:
        cross = np.cross(axes[:, i], u)
        shares[i] = float(cross @ cross)
    return shares


def wrist_admittance_gains(w: Wrist, omega_i: float, shares) -> tuple:
    """(M_i, D_i, K_i), (3,) each, of eq. (18) per wrist joint: M_i = K_i / omega_i^2 on
    every joint (the feedthrough's bound), K_i times the joint's ``shares``
    (``stiffness_shares``), D_i = 2 zeta_i sqrt(M_i K_i)."""
    M_i = w.K_i / omega_i**2
    return admittance_gains(omega_i * np.sqrt(shares), w.zeta_i, np.full(3, M_i))


def wrist_feedthrough(c: Controller, start: ArmState, gains) -> np.ndarray:
    """(3,): how much of a stiff wall's torque the wrist admittance of ``gains`` (M_i, D_i,
    K_i: ``wrist_admittance_gains``) feeds straight back within one period
    (``feedthrough_gain``), against the wrist joints' own inertia H_ii at the start."""
    omega_pd = inner_pd_bandwidth(c)
    return feedthrough_gain(start.H.diagonal()[3:6], *gains, omega_pd**2, 2 * omega_pd,
                            c.control_period)
