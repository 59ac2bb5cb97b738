"""The stability map: how far each gain may go, against the wall's stiffness, the F/T filter
and an extra sample of delay, from the linear model of ``grinding.analysis.margins``
(``boundaries``, ``stability_map``), and its validation by simulation (``validate``: a kicked
run on each side of a predicted boundary, against the same run without the kick)."""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np
from pydrake.systems.analysis import InitializeParams, Simulator

from grinding.analysis.linearize import label_states, leaves
from grinding.analysis.margins import (Operating, linear_model, on_wall, spectral_radius,
                                       variant, with_gains)
from grinding.diagram import read_log

FORCE_LOOP = "grinding/controller/force_control_loop"
"""The force loop (ForceLoop), whose integral a validation run kicks."""
INTEGRAL = "force_error_integral[0]"
"""Its integral of F_d - F_res (N s), the state behind K_IF I in F_cmd (eq. 7)."""


def gain_family(op: Operating, gains=("K_PF", "K_Dn"), relative=0.25, base=None):
    """(A0, {gain: dA/dgain}, base) at ``op`` (A0 on the states every linearization kept:
    ``base.states`` less at most the few that nothing reads). A is affine in K_PF, K_IF and
    K_Dn: each
    multiplies one term of the command the hybrid law computes within a tick (F_cmd of
    eq. 7, its integral, the normal damping), and nothing else in the tick depends on it.
    So A at any gains is A0 + sum dA/dK (K - K0), from one linearization per gain at
    K0 (1 + ``relative``) (``relative`` if K0 = 0); a real linearization at K_PF = 1.5, 3,
    246 and 300 agrees with it to 6e-8 (relative). ``base``: ``linear_model(op)`` where the
    caller has made it already."""
    base = linear_model(op) if base is None else base
    others = {}
    for gain in gains:
        k0 = getattr(op.scenario.controller, gain)
        dk = relative * k0 if k0 > 0 else relative
        others[gain] = (linear_model(with_gains(op, **{gain: k0 + dk})), dk)
    # An entry that nothing reads (the filtered force along the disc axis, which points
    # through the wrist's centre) is dropped or kept by roundoff about the drop threshold,
    # so one linearization can keep it and another not: all are taken on the states that
    # every one kept (a dropped entry cannot act on the loop).
    names = [str(e) for e in base.states]
    kept = set(names).intersection(*({str(e) for e in lin.states} for lin, _ in
                                     others.values()))

    def on_kept(lin):
        index = {str(e): i for i, e in enumerate(lin.states)}
        keep = [index[name] for name in names if name in kept]
        return lin.A[np.ix_(keep, keep)]

    A0 = on_kept(base)
    slopes = {gain: (on_kept(lin) - A0) / dk for gain, (lin, dk) in others.items()}
    return A0, slopes, base


def largest_stable(A0, dA, k0: float, k_max: float = 1e4, samples: int = 400) -> float:
    """The largest K > k0 up to which A0 + (K - k0) dA stays stable (spectral radius < 1);
    NaN if unstable at k0, inf if stable to ``k_max``.

    A geometric grid of ``samples`` points to ``k_max`` starts it: the boundary is the first
    point where the radius reaches 1, found by bisection in the grid's interval before it,
    unless an unstable band lies earlier between two stable grid points. Such a band shows
    on the grid as a dome of the radius (a point above both neighbours, by more than
    ``ROUNDOFF``); each dome's peak is found by golden-section search between the two
    neighbours, and one that reaches 1 puts the boundary by bisection between the left
    neighbour and the peak."""
    rho = lambda k: spectral_radius(A0 + (k - k0) * dA)  # noqa: E731
    if rho(k0) >= 1:
        return float("nan")
    grid = np.r_[k0, np.geomspace(max(k0, 1e-3) * 1.001, k_max, samples)]
    radii = [rho(k0)]
    for i, k in enumerate(grid[1:], start=1):
        radii.append(rho(k))
        if radii[i] >= 1:
            return _boundary(rho, grid[i - 1], k)
        if i >= 2 and radii[i - 1] - max(radii[i - 2], radii[i]) > ROUNDOFF:
            peak = _peak(rho, grid[i - 2], grid[i])
            if rho(peak) >= 1:
                return _boundary(rho, grid[i - 2], peak)
    return float("inf")


ROUNDOFF = 1e-12
"""The spectral radius's rounding on the ~50-state loop (``largest_stable``: a dome lower
than this over its neighbours is noise, not a band)."""


def _boundary(rho, stable: float, unstable: float, steps: int = 40) -> float:
    """The stable end of [stable, unstable] after ``steps`` bisections of rho = 1."""
    for _ in range(steps):
        mid = 0.5 * (stable + unstable)
        stable, unstable = (mid, unstable) if rho(mid) < 1 else (stable, mid)
    return stable


def _peak(rho, low: float, high: float, steps: int = 60) -> float:
    """Where rho peaks in [low, high] (golden-section search, rho unimodal there); stops at
    the first point where rho reaches 1."""
    g = (math.sqrt(5.0) - 1.0) / 2.0
    a, b = low + (1 - g) * (high - low), low + g * (high - low)
    ra, rb = rho(a), rho(b)
    for _ in range(steps):
        if max(ra, rb) >= 1:
            break
        if ra >= rb:
            high, b, rb = b, a, ra
            a = low + (1 - g) * (high - low)
            ra = rho(a)
        else:
            low, a, ra = a, b, rb
            b = low + g * (high - low)
            rb = rho(b)
    return a if ra >= rb else b


def boundaries(op: Operating, base=None) -> dict:
    """The largest stable K_PF and K_Dn at ``op`` (each with the other at the scenario's),
    the spectral radius there, and the reflex's: the largest stable K_PF with K_IF at the
    reflex's integral gain (``reflex_bound``). ``base``: as ``gain_family``'s."""
    A0, slopes, _ = gain_family(op, gains=("K_PF", "K_Dn", "K_IF"), base=base)
    c, safety = op.scenario.controller, op.scenario.safety
    reflex = A0 + (safety.reflex_integral_gain - c.K_IF) * slopes["K_IF"]
    return {"K_PF": largest_stable(A0, slopes["K_PF"], c.K_PF),
            "K_Dn": largest_stable(A0, slopes["K_Dn"], c.K_Dn),
            "reflex_K_r": largest_stable(reflex, slopes["K_PF"], c.K_PF),
            "spectral_radius": spectral_radius(A0)}


def smallest_stable_K_i(op: Operating, low: float = 1.0, tolerance: float = 0.02) -> float:
    """The smallest wrist admittance stiffness K_i (N m/rad, omega_i as the scenario's, so
    M_i = K_i / omega_i^2) down to which the loop at ``op`` stays stable, by bisection
    with one linearization per step (K_i is not affine in A); ``low`` if stable there.
    The admittance's state is op's, as settled with the scenario's K_i."""
    wrist = op.scenario.controller.wrist

    def stable(k):
        return spectral_radius(linear_model(with_gains(op, wrist={"K_i": k})).A) < 1

    hi = wrist.K_i
    if not stable(hi):
        return float("nan")
    if stable(low):
        return low
    lo = low
    while hi - lo > tolerance * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if stable(mid) else (mid, hi)
    return hi


STIFFNESS_FACTORS = (0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0)
"""The map's walls, times the scenario's contact.pressure_stiffness."""
FILTER_HZ = (10.0, 25.0, 50.0, 100.0, 200.0, 400.0)
"""The map's F/T filter cut-offs, Hz (below the 500 Hz Nyquist rate of 1 kHz)."""


def stability_map(op: Operating, stiffness_factors=STIFFNESS_FACTORS, filter_hz=FILTER_HZ,
                  filter_walls=(1.0, 10.0), progress=None):
    """(table, walls): the largest stable K_PF, K_Dn and reflex K_r (``boundaries``)
    against the wall's stiffness, with the scenario's F/T delay and with one extra sample
    of it, and the largest stable K_PF against the F/T filter's cut-off on
    ``filter_walls``; ``walls`` maps each stiffness factor to its settled contact."""
    walls = {1.0: op}

    def wall(factor):
        if factor not in walls:
            walls[factor] = on_wall(op, factor)
        return walls[factor]

    say = progress or (lambda message: None)
    rows = []
    for factor in stiffness_factors:
        for delay in (0, 1):
            w = wall(factor)
            b = boundaries(variant(w, w.scenario, extra_delay=delay) if delay else w)
            rows.append({"stiffness_factor": factor, "extra_delay": delay, **b})
            say(f"wall x{factor:g}, +{delay} sample: K_PF < {b['K_PF']:.4g}, "
                f"K_Dn < {b['K_Dn']:.4g}, reflex K_r < {b['reflex_K_r']:.4g}")
    filters = []
    for factor in filter_walls:
        for hz in filter_hz:
            v = with_gains(wall(factor), wrench_filter_hz=hz)
            A0, slopes, _ = gain_family(v, gains=("K_PF",))
            k = largest_stable(A0, slopes["K_PF"], v.scenario.controller.K_PF)
            filters.append({"stiffness_factor": factor, "wrench_filter_hz": hz, "K_PF": k})
            say(f"wall x{factor:g}, F/T filter {hz:g} Hz: K_PF < {k:.4g}")
    return {"stiffness": rows, "filter": filters}, walls


@dc.dataclass
class Trial:
    """A closed-loop run from a settled contact after a kick of the force command, against
    the same loop's run without the kick."""

    middle: float
    """N: the largest deviation of the true normal force from the run without the kick in
    the run's second quarter."""
    late: float
    """N: the same in its last quarter."""
    kick: float
    """N: the kick."""
    failure: str | None = None

    @property
    def unstable(self) -> bool:
        """The run failed, or the deviation did not decay from the second quarter to the
        last, or it outgrew the kick that started it (a stable loop's decays, whatever its
        frequency; a divergence that saturates into a steady oscillation keeps its size)."""
        return self.failure is not None or self.late >= self.middle or self.late > self.kick


def kicked_context(op: Operating, kick: float):
    """A Context of ``op`` with the force loop's integral raised by kick / K_IF (F_cmd
    steps up by ``kick``, eq. 7)."""
    K_IF = op.scenario.controller.K_IF
    if not K_IF > 0:
        raise ValueError("trial: the kick goes through the force loop's integral, K_IF > 0")
    context = op.context.Clone()
    # The integral's state entry, found by its label, not by its index in the block.
    entry = next(e for e in label_states(op.diagram, context)
                 if e.system == FORCE_LOOP and e.meaning.lstrip("-> ") == INTEGRAL)
    sub = dict(leaves(op.diagram))[FORCE_LOOP].GetMyMutableContextFromRoot(context)
    x = sub.get_discrete_state(entry.group).CopyToVector()
    x[entry.index] += kick / K_IF
    sub.SetDiscreteState(entry.group, x)
    return context


def normal_force(op: Operating, context, duration: float):
    """(t from the start (s), the true normal force (N)) of ``op``'s loop run from
    ``context`` for ``duration``; RuntimeError if the simulation fails."""
    simulator = Simulator(op.diagram, context)
    simulator.Initialize(InitializeParams(suppress_initialization_events=True))
    t0 = context.get_time()
    simulator.AdvanceTo(t0 + duration)
    times, logs = read_log(op.built.logger, op.built.signals, context)
    keep = times > t0 + 1e-9
    return times[keep] - t0, logs["f_norm"][keep, 0]


def trial(op: Operating, duration: float = 0.4, kick: float = 1.0) -> Trial:
    """Runs ``op`` for ``duration`` s after a ``kick`` (N) of the force command and
    compares its true normal force with that of the same run without the kick: their
    difference is the deviation from the operating point the kick causes, at every
    frequency (``Trial``). A divergence at a growth rate sigma (1/s) shows over a duration
    of a few 1 / sigma (``validation_duration``)."""
    try:
        t, force = normal_force(op, kicked_context(op, kick), duration)
        _, settled = normal_force(op, op.context.Clone(), duration)
    except RuntimeError as error:
        return Trial(float("inf"), float("inf"), kick, str(error).strip().splitlines()[0])
    deviation = np.abs(force - settled)
    quarter = [deviation[(t > a * duration / 4) & (t <= (a + 1) * duration / 4)].max()
               for a in (1, 3)]
    return Trial(float(quarter[0]), float(quarter[1]), kick)


def least_stable_mode(op: Operating) -> complex:
    """The eigenvalue of largest modulus of the loop at ``op``."""
    z = np.linalg.eigvals(linear_model(op).A)
    return complex(z[np.argmax(np.abs(z))])


def validation_duration(z_max: complex, period: float, shortest: float = 0.4,
                        growth: float = 8.0) -> float:
    """s: how long a ``trial`` runs to see a mode z_max (the least stable eigenvalue of the
    loop the model calls unstable, per ``period`` h) grow by e^growth: growth h / ln|z|, at
    least ``shortest``. A kick of the force command excites a slow mode weakly, under the
    decaying rest at first: e^8 (~3000 times) lets it stand out by the trial's last quarter
    (at e^4 a 3.8 Hz mode growing at 5 1/s still hid under the rest there)."""
    rate = math.log(abs(z_max)) / period
    return max(shortest, growth / rate) if rate > 0 else shortest


VALIDATION = (("K_PF", 1.0, 0, None), ("K_Dn", 1.0, 0, None), ("K_PF", 1.0, 1, None),
              ("K_PF", 10.0, 0, None), ("K_Dn", 100.0, 0, None), ("K_PF", 1.0, 0, 200.0))
"""(gain, stiffness factor, extra delay, F/T filter Hz or None) of the map's points that
``validate`` simulates."""


def validate(table: dict, walls: dict, points=VALIDATION, margin: float = 0.15,
             progress=None) -> list:
    """At each of ``points`` on the map's predicted boundary K*, a ``trial`` at
    (1 - margin) K*, which the model calls stable, and at (1 + margin) K*, unstable, both
    as long as the model's growth at (1 + margin) K* needs to show
    (``validation_duration``)."""
    say = progress or (lambda message: None)
    results = []
    for gain, factor, delay, hz in points:
        base = walls[factor]
        if delay:
            base = variant(base, base.scenario, extra_delay=delay)
        if hz is None:
            row = next(r for r in table["stiffness"]
                       if r["stiffness_factor"] == factor and r["extra_delay"] == delay)
        else:
            base = with_gains(base, wrench_filter_hz=hz)
            row = next(r for r in table["filter"]
                       if r["stiffness_factor"] == factor and r["wrench_filter_hz"] == hz)
        k_star = row[gain]
        if not (math.isfinite(k_star) and k_star > 0):
            say(f"{gain} on wall x{factor:g} (+{delay}): no finite boundary to validate")
            continue
        point = {"gain": gain, "stiffness_factor": factor, "extra_delay": delay,
                 "wrench_filter_hz": base.scenario.controller.wrench_filter_hz,
                 "axis": "stiffness" if hz is None else "filter",
                 "boundary": k_star, "runs": []}
        sides = {side: with_gains(base, **{gain: f * k_star})
                 for side, f in (("inside", 1 - margin), ("outside", 1 + margin))}
        modes = {side: least_stable_mode(v) for side, v in sides.items()}
        duration = validation_duration(modes["outside"], base.period)
        for side, v in sides.items():
            z = modes[side]
            rho, hz = float(abs(z)), float(abs(np.angle(z)) / (2 * math.pi * v.period))
            result = trial(v, duration)
            point["runs"].append({"side": side, gain: getattr(v.scenario.controller, gain),
                                  "spectral_radius": rho, "mode_Hz": hz,
                                  "duration_s": duration, "deviation_middle_N": result.middle,
                                  "deviation_late_N": result.late,
                                  "failure": result.failure, "unstable": result.unstable})
            say(f"{gain} = {point['runs'][-1][gain]:.4g} on wall x{factor:g} (+{delay}, "
                f"{point['wrench_filter_hz']:g} Hz): spectral radius {rho:.4f} ({hz:.0f} Hz), "
                f"deviation {result.middle:.3g} -> {result.late:.3g} N over {duration:.2g} s "
                f"-> {'unstable' if result.unstable else 'stable'}")
        inside, outside = point["runs"]
        point["agrees"] = (not inside["unstable"]) and outside["unstable"]
        results.append(point)
    return results


__all__ = ["FILTER_HZ", "ROUNDOFF", "STIFFNESS_FACTORS", "Trial", "VALIDATION", "boundaries",
           "gain_family", "kicked_context", "largest_stable", "least_stable_mode",
           "normal_force", "smallest_stable_K_i", "stability_map", "trial", "validate",
           "validation_duration"]
