"""Gains from the linear model: the margins a gain set must keep on every wall of a range, the
force loop's bandwidth it maximises, and the search (``grinding.analysis.tune_run`` runs it).

The requirements, on every wall of the range, with the scenario's sensors and one extra
sample of delay on the F/T reading (``grinding.analysis.margins``'s linear model):

- the force loop broken at the force command (eq. 1) and each wrist joint's loop broken at
  its torque (eq. 20): phase margin >= ``PHASE_MARGIN_DEG`` (45 deg) and gain margin >=
  ``GAIN_MARGIN_DB`` (6 dB, above and, where the loop has one, below): the classical
  robust-control margins (Skogestad & Postlethwaite, Multivariable Feedback Control, 2nd ed.,
  Sec. 2.4.3: GM > 2 and PM > 30-45 deg are typical requirements; the stricter ends are
  taken), and on the force loop the peaks M_S <= ``PEAK_S`` and M_T <= ``PEAK_T`` (the same
  source's typical requirements; M_T bounds the overshoot);
- the closed loop's spectral radius <= ``SPECTRAL_RADIUS_MAX``: every mode decays by 1/e
  within the 0.5 s after the force ramp after which the metrics judge the steady force
  (``grinding.analysis.metrics.SETTLE_AFTER_RAMP_S``), rho <= exp(-h / 0.5 s).

The objective is the force loop's bandwidth omega_B, the lowest frequency at which the
sensitivity |S| = 1 / |1 + L| at the force command reaches 1 / sqrt(2) from below
(Skogestad & Postlethwaite, Sec. 2.4.5), its smallest over the walls.

The closed loop's matrices are affine in K_PF, K_IF, K_Dn and in the position loop's gains
K_Pr = omega^2, K_Dr = 2 omega (eq. 8; omega = ``controller.position_bandwidth``): each
multiplies one term that the controller computes within a tick (``Family``), so a family of
linearizations per wall gives every candidate's model exactly. The wrist admittance enters
through the zero-order hold of eq. 18, not affinely: its inner PD's bandwidth omega_pd
(eq. 19) is chosen first, each candidate linearized (``wrist_score``). The admittance's
stiffness K_i, inertia (``feedthrough_gain``) and damping zeta_i are kept: they set how far
and how fast the disc complies to a torque, which the margins do not measure.
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np

from grinding.analysis.linearize import Linearization
from grinding.analysis.margins import FORCE_COMMAND, WRIST_TORQUE, frequencies, loop
from grinding.analysis.metrics import SETTLE_AFTER_RAMP_S
from grinding.scenario import ScenarioError

PHASE_MARGIN_DEG = 45.0
"""deg: Skogestad & Postlethwaite, Sec. 2.4.3 (module docstring)."""
GAIN_MARGIN_DB = 6.0
"""dB (a factor of 2): Skogestad & Postlethwaite, Sec. 2.4.3."""
PEAK_S = 2.0
"""The force loop's sensitivity peak M_S = max |S| (Skogestad & Postlethwaite, Sec. 2.4.3:
M_S < 2 typical)."""
PEAK_T = 1.25
"""The force loop's complementary sensitivity peak M_T = max |L / (1 + L)|, which bounds
the overshoot of its step response (Skogestad & Postlethwaite, Sec. 2.4.3: M_T < 1.25
typical)."""
SETTLE_S = SETTLE_AFTER_RAMP_S
"""s: every mode decays by 1/e within this (module docstring)."""
BOUNDS = {"K_PF": (0.0, 0.95), "K_IF": (0.0, 200.0), "K_Dn": (0.0, 600.0),
          "position_bandwidth": (5.0, 100.0), "omega_pd": (20.0, 200.0)}
"""The search's box per gain (controller fields; omega_pd, rad/s, is controller.wrist's),
within the scenario loader's ranges (K_PF < 1, K_IF <= 0.5 / h, K_Dn < 1 / h,
position_bandwidth <= 0.5 / h at 1 kHz)."""
AFFINE = ("K_PF", "K_IF", "K_Dn", "K_Pr", "K_Dr")
"""The parameters the closed loop's matrices are affine in (module docstring)."""
FORCE_GAINS = ("K_PF", "K_IF", "position_bandwidth")
"""The gains the family's search chooses. Not K_Dn: the settled contact's model does not see
the impact, which K_Dn damps (the arm model's, from ``controller.force_damping_ratio``);
searched too, it fell to 30-34 1/s and the force overshot the paper's 5 N at impact by
15-58 N in the validation runs."""


def spectral_radius_max(period: float) -> float:
    """exp(-h / SETTLE_S)."""
    return math.exp(-period / SETTLE_S)


def parse_range(option: str, text: str, low_limit: float = 0.0) -> tuple:
    """(low, high) from ``LOW:HIGH`` (or one number, ``LOW``), low > ``low_limit`` (>= where
    ``low_limit`` is 0 for a curvature), low <= high; ScenarioError naming ``option``."""
    parts = text.split(":")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) == 1:
        values *= 2
    if len(values) != 2 or not all(math.isfinite(v) for v in values) \
            or values[0] < low_limit or values[0] > values[1]:
        raise ScenarioError(f"{option} {text!r}: expected LOW:HIGH, {low_limit:g} <= LOW <= "
                            "HIGH (finite numbers)")
    return values[0], values[1]


def stiffness_points(low: float, high: float) -> list:
    """The walls of a stiffness range (factors): its ends and one per decade between."""
    if low <= 0:
        raise ScenarioError(f"--stiffness {low:g}: factors are > 0")
    n = 1 + math.ceil(math.log10(high / low) - 1e-9) if high > low else 1
    return [float(v) for v in np.geomspace(low, high, n)]


def position_gains(bandwidth: float) -> tuple:
    """(K_Pr, K_Dr) = (omega^2, 2 omega) of eq. 8."""
    return bandwidth**2, 2.0 * bandwidth


def parameters(gains: dict) -> np.ndarray:
    """The affine parameters (``AFFINE``) of a gain set (K_PF, K_IF, K_Dn,
    position_bandwidth)."""
    return np.array([gains["K_PF"], gains["K_IF"], gains["K_Dn"],
                     *position_gains(gains["position_bandwidth"])])


@dc.dataclass
class Family:
    """The closed loop on one wall about gains ``base``: (A, B, C, D) at any gains is
    base's plus slopes (d/dp per ``AFFINE`` parameter) times the parameters' change."""

    lin: Linearization
    base: dict
    slopes: list
    """[(dA, dB, dC, dD)] per ``AFFINE`` parameter."""

    def at(self, gains: dict) -> Linearization:
        dp = parameters(gains) - parameters(self.base)
        mats = [m + sum(d * s[i] for d, s in zip(dp, self.slopes))
                for i, m in enumerate((self.lin.A, self.lin.B, self.lin.C, self.lin.D))]
        return dc.replace(self.lin, A=mats[0], B=mats[1], C=mats[2], D=mats[3])


def family_points(base: dict, relative: float = 0.25) -> list:
    """The gain sets a ``Family`` is linearized at: ``base``, then one per force gain
    raised by ``relative``, then the position bandwidth raised and lowered (two
    bandwidths separate K_Pr's slope from K_Dr's)."""
    points = [dict(base)]
    for name in ("K_PF", "K_IF", "K_Dn"):
        k = base[name]
        points.append({**base, name: k + (relative * k if k > 0 else relative)})
    w = base["position_bandwidth"]
    points += [{**base, "position_bandwidth": w * (1 + relative)},
               {**base, "position_bandwidth": w / (1 + relative)}]
    return points


def _on_common_states(lins: list) -> list:
    """The matrices of each linearization on the states every one kept (an entry nothing
    reads may be dropped by one linearization and kept by another, by roundoff)."""
    names = [str(e) for e in lins[0].states]
    kept = set(names).intersection(*({str(e) for e in lin.states} for lin in lins[1:]))
    out = []
    for lin in lins:
        index = {str(e): i for i, e in enumerate(lin.states)}
        keep = [index[n] for n in names if n in kept]
        out.append(dc.replace(lin, A=lin.A[np.ix_(keep, keep)], B=lin.B[keep],
                              C=lin.C[:, keep], states=[lin.states[i] for i in keep],
                              x0=lin.x0[keep]))
    return out


def make_family(points: list, lins: list) -> Family:
    """The ``Family`` from the linearizations ``lins`` at ``family_points`` ``points``."""
    lins = _on_common_states(lins)
    p = [parameters(g) for g in points]
    mats = [(lin.A, lin.B, lin.C, lin.D) for lin in lins]
    slopes = []
    for i in range(3):  # K_PF, K_IF, K_Dn: one point each
        dk = p[i + 1][i] - p[0][i]
        slopes.append([(m1 - m0) / dk for m1, m0 in zip(mats[i + 1], mats[0])])
    # The two bandwidths: d = a dK_Pr + b dK_Dr at each, solved for a and b.
    dP = np.array([[p[j][3] - p[0][3], p[j][4] - p[0][4]] for j in (4, 5)])
    inv = np.linalg.inv(dP)
    for col in range(2):
        slopes.append([inv[col, 0] * (mats[4][k] - mats[0][k])
                       + inv[col, 1] * (mats[5][k] - mats[0][k]) for k in range(4)])
    return Family(lins[0], dict(points[0]), slopes)


def siso_response(G: Linearization, omega: np.ndarray) -> np.ndarray:
    """L = -G(e^{j omega h}) of a SISO G, through the complex Schur form A = U T U^H (a
    unitary change of basis, well conditioned where the eigenvectors are not): one
    back-substitution in (zI - T) for all frequencies at once."""
    from scipy.linalg import schur

    T_, U = schur(G.A.astype(complex), output="complex")
    b = U.conj().T @ G.B[:, 0]
    c = G.C[0] @ U
    z = np.exp(1j * np.asarray(omega, float) * G.period)
    n = len(b)
    x = np.zeros((n, len(z)), complex)
    for k in range(n - 1, -1, -1):
        x[k] = (b[k] + T_[k, k + 1:] @ x[k + 1:]) / (z - T_[k, k])
    return -(c @ x + G.D[0, 0])


def margins(L: np.ndarray, omega: np.ndarray) -> dict:
    """Gain margins above and below (dB; None without a phase crossover), the smallest phase
    margin (deg; None without a gain crossover) and the sensitivity bandwidth omega_B
    (rad/s) of the loop transfer L on the grid ``omega`` (to the Nyquist rate), crossings
    interpolated linearly between grid points."""
    mag = np.abs(L)
    pm = []
    for i in np.flatnonzero((mag[:-1] - 1) * (mag[1:] - 1) <= 0):
        t = (1 - mag[i]) / (mag[i + 1] - mag[i]) if mag[i + 1] != mag[i] else 0.0
        Lc = L[i] + t * (L[i + 1] - L[i])
        pm.append(180.0 - abs(math.degrees(np.angle(Lc))))
    factors = []
    for i in np.flatnonzero(L.imag[:-1] * L.imag[1:] <= 0):
        t = L.imag[i] / (L.imag[i] - L.imag[i + 1]) if L.imag[i] != L.imag[i + 1] else 0.0
        re = L.real[i] + t * (L.real[i + 1] - L.real[i])
        if re < 0:
            factors.append(-1.0 / re)
    up = [f for f in factors if f > 1]
    down = [f for f in factors if f < 1]
    s = 1.0 / np.abs(1 + L)
    above = np.flatnonzero(s >= 1 / math.sqrt(2))
    if above.size == 0:
        w_b = float(omega[-1])
    elif above[0] == 0:
        w_b = float(omega[0])
    else:
        i = above[0] - 1
        t = (1 / math.sqrt(2) - s[i]) / (s[i + 1] - s[i])
        w_b = float(omega[i] * (omega[i + 1] / omega[i]) ** t)
    return {"peak_S": float(np.max(s)), "peak_T": float(np.max(np.abs(L) * s)),
            "gain_margin_dB": 20 * math.log10(min(up)) if up else None,
            "lower_gain_margin_dB": 20 * math.log10(max(down)) if down else None,
            "phase_margin_deg": min(pm) if pm else None, "bandwidth_rad_s": w_b}


def loop_report(lin: Linearization, omega=None) -> dict:
    """The closed loop's spectral radius, the force loop's margins and bandwidth, each
    wrist joint's margins (``margins``)."""
    omega = frequencies(lin.period, 1500) if omega is None else omega
    force = margins(siso_response(loop(lin, FORCE_COMMAND), omega), omega)
    wrist = [margins(siso_response(loop(lin, WRIST_TORQUE, j), omega), omega)
             for j in range(3)]
    rho = float(np.abs(np.linalg.eigvals(lin.A)).max())
    return {"spectral_radius": rho, "force": force, "wrist": wrist}


def slacks(report: dict, period: float) -> dict:
    """Each requirement's margin on one wall, scaled by its bound (>= 0: met): name ->
    value. A loop without a crossover has no margin to lose there (1)."""
    rho_max = spectral_radius_max(period)
    out = {"spectral_radius": (rho_max - report["spectral_radius"]) / (1 - rho_max),
           "force_peak_S": (PEAK_S - report["force"]["peak_S"]) / PEAK_S,
           "force_peak_T": (PEAK_T - report["force"]["peak_T"]) / PEAK_T}
    for name, m in [("force", report["force"])] + [(f"wrist_joint_{4 + j}", m)
                                                   for j, m in enumerate(report["wrist"])]:
        pm, gm, low = m["phase_margin_deg"], m["gain_margin_dB"], m["lower_gain_margin_dB"]
        out[f"{name}_phase_margin"] = (1.0 if pm is None
                                       else (pm - PHASE_MARGIN_DEG) / PHASE_MARGIN_DEG)
        out[f"{name}_gain_margin"] = 1.0 if gm is None else (gm - GAIN_MARGIN_DB) / GAIN_MARGIN_DB
        out[f"{name}_lower_gain_margin"] = (1.0 if low is None
                                            else (-low - GAIN_MARGIN_DB) / GAIN_MARGIN_DB)
    return {k: min(v, 1.0) for k, v in out.items()}


def wrist_score(reports: list, period: float) -> float:
    """The wrist's smallest scaled margin over walls and joints (``slacks``; >= 0: met)."""
    return min(v for r in reports for k, v in slacks(r, period).items()
               if k.startswith("wrist"))


def search(families: list, start: dict, names=FORCE_GAINS, maxiter: int = 20,
           seed: int = 0, wrist_floor: float = 0.0) -> dict:
    """The gains ``names`` (of ``start``'s K_PF, K_IF, K_Dn, position_bandwidth) that
    maximise the smallest force bandwidth over ``families`` (one per wall) subject to every
    ``slacks`` >= 0 on every wall (the wrist's >= ``wrist_floor``, < 0 where the wrist
    cannot meet them: no worse than that), by scipy's differential evolution (seeded with
    ``start``). Returns the gains, the objective, whether the requirements are met and the
    evaluations made."""
    from scipy.optimize import NonlinearConstraint, differential_evolution
    from threadpoolctl import threadpool_limits

    period = families[0].lin.period
    omega = frequencies(period, 600)
    cache = {}

    def evaluate(x):
        key = tuple(np.round(x, 12))
        if key not in cache:
            gains = {**start, **dict(zip(names, x))}
            reports = [loop_report(f.at(gains), omega) for f in families]
            worst = [min(slacks(r, period)[k] for r in reports)
                     - (wrist_floor if k.startswith("wrist") else 0.0)
                     for k in slacks(reports[0], period)]
            cache[key] = (min(r["force"]["bandwidth_rad_s"] for r in reports), worst)
        return cache[key]

    bounds = [BOUNDS[n] for n in names]
    x0 = np.clip([start[n] for n in names], [b[0] for b in bounds], [b[1] for b in bounds])
    # ~70-state matrices: one BLAS thread is faster, and leaves the other cores alone.
    with threadpool_limits(1):
        result = differential_evolution(
            lambda x: -math.log(evaluate(x)[0]), bounds, x0=x0, seed=seed, maxiter=maxiter,
            popsize=6, polish=False, tol=1e-3, init="sobol",
            constraints=NonlinearConstraint(lambda x: evaluate(x)[1], 0.0, np.inf))
    bandwidth, worst = evaluate(result.x)
    return {"gains": {**start, **{n: float(v) for n, v in zip(names, result.x)}},
            "bandwidth_rad_s": bandwidth, "feasible": bool(min(worst) >= 0),
            "evaluations": len(cache), "message": str(result.message)}


__all__ = ["AFFINE", "BOUNDS", "FORCE_GAINS", "Family", "GAIN_MARGIN_DB", "PEAK_S", "PEAK_T",
           "PHASE_MARGIN_DEG",
           "SETTLE_S", "family_points", "loop_report", "make_family", "margins",
           "parse_range", "search", "siso_response", "slacks", "spectral_radius_max",
           "stiffness_points", "wrist_score"]
