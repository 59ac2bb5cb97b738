"""Stability margins of the closed loop in contact (issue 14): model, loops, map, checks.

The closed loop (plant, sensors, controller, the deterministic grinding torque) is
linearized about a settled grinding contact at the control period h by
``grinding.linearize`` (finite differences of the one-period map, as the simulator
steps it): x[k+1] = A x[k] + B u[k]. Two loops are broken at named signals, each by an
injection u = y + d (``loop_diagram``): the force command into the hybrid law
(``FORCE_COMMAND``, eq. 1) and the wrist torques of joints 4-6 (``WRIST_TORQUE``,
eq. 20). With d = 0 the loop is the one simulated, so one settled Context gives the
closed loop (A), and opening an injection gives the loop transfer L = -G at that signal
(unity negative-feedback convention, so the gain and phase margins are the usual ones).

The operating point (``settle``) is the middle of the first segment along the wall:
the force ramp over, the disc sliding at the feed. While it slides, Coulomb friction is
a smooth function of the slip velocity; on the dwell before, the disc sticks, and
friction in stick has no derivative (linearized there, the slow modes moved with the
difference step).
The grinding torque's noise and impacts are off (they are inputs, not part of the loop).

Held, not in the model: the radars between their 100 Hz samples (the map is that of a
tick at which they hold), hence the radar loop (radars -> the wall estimator ->
OrientationCommand's desired axis, 5 1/s) is open, with the wall estimator's state, and
OrientationCommand's desired axis itself (a unit vector, whose update is undefined off the
sphere); see ``Linearization.held`` for every entry.

Variants of a settled contact (``variant``: other gains, F/T filter, an extra sample of
delay on the F/T reading) take its state: at a settled contact the state hardly depends
on K_PF, K_Dn, the filter or a delay (they multiply errors and rates that are nearly
zero: F_d - F is 0.3 N on the paper's contact). Another wall is settled anew
(``on_wall``).
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np
from pydrake.systems.analysis import InitializeParams, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, ZeroOrderHold

from grinding.checks import checked
from grinding.diagram import monitored_port, build_diagram, make_trajectory, read_log
from grinding.linearize import Linearization, copy_state, label_states, leaves, linearize
from grinding.plant.arm import set_arm_positions
from grinding.plant.world import world_plant
from grinding.scenario import Scenario, ScenarioError

FORCE_COMMAND = "force_limiter.f_cmd"
"""The force command F_cmd into the hybrid law (eq. 1), after the safety layer's ceiling."""
WRIST_TORQUE = "wrist_admittance.tau"
"""The wrist torques of joints 4-6 (eq. 20)."""
LOOPS = (FORCE_COMMAND, WRIST_TORQUE)
WRENCH = "world.wrench"
HOLD = ("grinding/controller/orientation_command:axis_W", "grinding/controller/supervisor",
        "grinding/controller/ft_tare", "grinding/controller/radar_orientation")
"""Entries held (``grinding.linearize``): the desired disc axis, a unit vector; the
supervisor's and the F/T tare's state, which healthy do not act on the loop (the last
readings the freeze checks compare, counters, a safe command not selected; the offset, fixed
once tared); the wall estimator's (``WallEstimator``: the fitted surface, its information,
the latest sample, its outputs), the radar loop being open (module docstring). Free, its
information decays by the forgetting factor with no radar sample in the tick, which the
map turns into a spurious growing mode (|z| = 1.0020 on the paper's contact, as
e^(h / wall_memory_s) = 1.0020)."""
STEP = 1e-6
"""Relative difference step (entry v moves by STEP (1 + |v|), a tenth or a hundredth of
it where the map is not linear at that scale, ``grinding.linearize``). On the paper's
contact 1e-7, 1e-6 and 1e-5 give spectral radii within 3e-6 and phase margins within
0.02 deg (``grinding.margins_report.step_study``)."""
STEPS = (1e-7, 1e-6, 1e-5)
FORCE_LOOP = "grinding/controller/force_control_loop"
"""The force loop (ForceLoop), whose integral a validation run kicks."""
INTEGRAL = "force_error_integral[0]"
"""Its integral of F_d - F_res (N s), the state behind K_IF I in F_cmd (eq. 7)."""


def linearization_scenario(scenario: Scenario) -> Scenario:
    """``scenario`` checked against its arm (``grinding.checks.checked``: the start and the
    gains the model gives) with the grinding torque's noise and impacts off (eq. 24
    stays)."""
    scenario = checked(scenario)
    return dc.replace(scenario, disturbance=dc.replace(scenario.disturbance, noise=0.0,
                                                       impact=0.0))


def loop_diagram(scenario: Scenario, extra_delay: int = 0):
    """(diagram, built): ``build_diagram`` with each of LOOPS fed through an injection,
    u = y + d (input ``name`` = d, 0 closes the loop as built; output ``name`` = y through
    a ZeroOrderHold, i.e. the value the updates of a tick read), and ``extra_delay``
    samples of delay on the F/T reading (world.wrench)."""
    h = scenario.controller.control_period
    opened = LOOPS + ((WRENCH,) if extra_delay else ())
    built = build_diagram(scenario, open_signals=opened)
    builder = DiagramBuilder()
    inner = builder.AddNamedSystem("grinding", built.diagram)
    if extra_delay:
        source = inner.GetOutputPort(WRENCH)
        for k in range(extra_delay):
            hold = builder.AddNamedSystem(f"{WRENCH}.delay_{k}", ZeroOrderHold(h, 6))
            builder.Connect(source, hold.get_input_port())
            source = hold.get_output_port()
        builder.Connect(source, inner.GetInputPort(WRENCH))
    for name in LOOPS:
        size = inner.GetOutputPort(name).size()
        add = builder.AddNamedSystem(f"{name}.injection", Adder(2, size))
        builder.Connect(inner.GetOutputPort(name), add.get_input_port(0))
        builder.ExportInput(add.get_input_port(1), name)
        builder.Connect(add.get_output_port(), inner.GetInputPort(name))
        sample = builder.AddNamedSystem(f"{name}.sample", ZeroOrderHold(h, size))
        builder.Connect(inner.GetOutputPort(name), sample.get_input_port())
        builder.ExportOutput(sample.get_output_port(), name)
    return builder.Build(), built


@dc.dataclass
class Operating:
    """A settled contact: the loop diagram and a Context of it at a tick, loops closed."""

    scenario: Scenario
    diagram: object
    built: object
    context: object
    extra_delay: int = 0

    @property
    def period(self) -> float:
        return self.scenario.controller.control_period

    def world_output(self, name: str) -> np.ndarray:
        world = self.built.world
        return world.GetOutputPort(name).Eval(world.GetMyContextFromRoot(self.context)).copy()


def settle_time(scenario: Scenario) -> float:
    """s: the middle of the first segment along the wall (after the approach and its
    dwell), on a tick of the control period at which the radars do not sample."""
    trajectory = make_trajectory(scenario)
    arrivals = trajectory.arrival_times()
    if len(arrivals) < 3:
        raise ScenarioError("task.waypoints: margins need a segment along the wall after "
                            "the approach (two waypoints at least)")
    depart = arrivals[1] + scenario.task.dwell_s[0]
    return _quiet_tick(scenario, 0.5 * (depart + arrivals[2]))


def _quiet_tick(scenario: Scenario, t: float) -> float:
    h = scenario.controller.control_period
    k = round(t / h)
    radar = scenario.sensors.radars.sample_period
    while abs(k * h / radar - round(k * h / radar)) < 1e-9:
        k += 1
    return k * h


def settle(scenario: Scenario, t: float | None = None, progress=None) -> Operating:
    """Simulates ``linearization_scenario(scenario)`` to ``t`` (default ``settle_time``)
    and returns its Operating point. ScenarioError if the contact is not settled there
    (no contact, or the force ramp of eq. 14 not over), RuntimeError if the run fails."""
    scenario = linearization_scenario(scenario)
    t = settle_time(scenario) if t is None else _quiet_tick(scenario, t)
    diagram, built = loop_diagram(scenario)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    _close_injections(diagram, context)
    plant = world_plant(built.world)
    set_arm_positions(plant, plant.GetMyMutableContextFromRoot(context), scenario.arm.q0)
    simulator.Initialize()
    now = 0.0
    while now < t - 1e-12:
        now = min(t, now + 0.05)
        simulator.AdvanceTo(now)
        if progress:
            progress(now, t)
    op = Operating(scenario, diagram, built, context)
    t_impact = float(_controller_output(op, "t_impact")[0])
    if not math.isfinite(t_impact) or t < t_impact + scenario.task.force_ramp_s:
        raise ScenarioError(f"no settled contact at t = {t:.3f} s (contact at {t_impact:.3f} "
                            f"s, force ramp {scenario.task.force_ramp_s} s): simulate longer")
    return op


def _close_injections(diagram, context) -> None:
    for name in LOOPS:
        port = diagram.GetInputPort(name)
        port.FixValue(context, np.zeros(port.size()))


def _controller_output(op: Operating, name: str) -> np.ndarray:
    """The value of the controller's signal ``name`` (of MONITORED) in ``op``'s context."""
    port = monitored_port(op.built.controller.GetSubsystemByName, name)
    return port.Eval(port.get_system().GetMyContextFromRoot(op.context))


def variant(op: Operating, scenario: Scenario, extra_delay: int | None = None) -> Operating:
    """The loop of ``scenario`` (``op.scenario`` with other gains, filter, wall) in the
    state of ``op``; the delay's samples hold the F/T reading of ``op``. Not checked again:
    ``op.scenario`` was, and the gains past the checks' bounds are what the map explores."""
    extra_delay = op.extra_delay if extra_delay is None else extra_delay
    diagram, built = loop_diagram(scenario, extra_delay)
    context = diagram.CreateDefaultContext()
    _close_injections(diagram, context)
    copy_state(op.diagram, op.context, diagram, context)
    reading = op.world_output("wrench")
    for path, leaf in leaves(diagram):
        if path.startswith(f"{WRENCH}.delay_"):
            leaf.GetMyMutableContextFromRoot(context).SetDiscreteState(0, reading)
    return Operating(scenario, diagram, built, context, extra_delay)


def with_gains(op: Operating, wrist=None, **controller) -> Operating:
    """``variant`` with controller fields replaced (K_PF=..., K_Dn=..., ...) and, with a
    dict ``wrist``, fields of controller.wrist."""
    s = op.scenario
    c = s.controller
    if wrist:
        controller["wrist"] = dc.replace(c.wrist, **wrist)
    return variant(op, dc.replace(s, controller=dc.replace(c, **controller)))


def on_wall(op: Operating, stiffness_factor: float, progress=None) -> Operating:
    """The contact of ``op``'s scenario, settled (``settle``, at the same time) against a
    wall ``stiffness_factor`` times as stiff (contact.pressure_stiffness), with op's extra
    delay. Not ``op``'s state on a moved wall: the disc's slight tilt presses a moment
    proportional to the stiffness, so the wrist settles elsewhere on each wall."""
    s = op.scenario
    stiffer = dc.replace(s, contact=dc.replace(
        s.contact, pressure_stiffness=s.contact.pressure_stiffness * stiffness_factor))
    settled = settle(stiffer, op.context.get_time(), progress)
    return variant(settled, stiffer, op.extra_delay) if op.extra_delay else settled


def linear_model(op: Operating, step: float = STEP) -> Linearization:
    """The closed loop at ``op``, inputs and outputs the injections of LOOPS."""
    return linearize(op.diagram, op.context, op.period, inputs=LOOPS, outputs=LOOPS,
                     hold=HOLD, step=step)


def loop(lin: Linearization, name: str, channel: int | None = None) -> Linearization:
    """G, the loop broken at ``name`` (one ``channel`` of it, the others closed) from the
    command it receives to the one it sends; the loop transfer is L = -G."""
    inputs, outputs = lin.input_indices(name), lin.output_indices(name)
    if channel is not None:
        inputs, outputs = [inputs[channel]], [outputs[channel]]
    return lin.select(inputs, outputs).opened()


def frequencies(period: float, n: int = 4000) -> np.ndarray:
    """rad/s: log-spaced from 0.1 rad/s to the Nyquist rate pi / h (where a discrete
    loop's response is real: a phase crossover there is a margin too)."""
    return np.logspace(-1, math.log10(math.pi / period), n)


def loop_margins(G: Linearization, omega=None) -> dict:
    """The margins of L = -G (SISO) by python-control's ``stability_margins`` on its
    frequency response at ``omega`` (an FRD; from the state space directly, its 'poly'
    method, the ~40-state loop is too ill-conditioned): the gain margins above and below
    (factors by which the loop gain may grow, or shrink, before a phase crossover
    reaches -1; the lower one exists where the loop broken there is open-loop unstable),
    the smallest phase margin (deg), the stability margin min |1 + L| over ``omega``, with their
    frequencies (rad/s), and the open-loop poles outside the unit circle (Nyquist: the
    closed loop is stable when L encircles -1 that many times anticlockwise)."""
    import control

    omega = frequencies(G.period) if omega is None else omega
    L = -G.frequency_response(omega)[0, 0]
    gm, pm, _, w_gm, w_pm, _ = control.stability_margins(
        control.frd(L, omega, dt=G.period), returnall=True)
    gm, pm, w_gm, w_pm = (np.atleast_1d(np.asarray(v, float)) for v in (gm, pm, w_gm, w_pm))
    if omega[-1] >= math.pi / G.period * (1 - 1e-9) and L[-1].real < 0:
        # At the Nyquist rate a discrete loop's response is real: a phase of -180 deg
        # there is a crossover that the FRD's interpolation does not see.
        gm, w_gm = np.r_[gm, -1.0 / L[-1].real], np.r_[w_gm, omega[-1]]
    up, down = gm > 1, (gm < 1) & (gm > 0)
    i_up = np.flatnonzero(up)[np.argmin(gm[up])] if up.any() else None
    i_down = np.flatnonzero(down)[np.argmax(gm[down])] if down.any() else None
    i_pm = int(np.argmin(np.abs(pm))) if pm.size else None
    poles = np.abs(np.linalg.eigvals(G.A))
    distance = np.abs(1 + L)  # min |1 + L| on the grid (python-control's may be empty)

    def db(i):
        return None if i is None else 20 * math.log10(gm[i])

    return {
        "signal": G.inputs[0],
        "gain_margin_dB": db(i_up),
        "gain_margin_rad_s": None if i_up is None else _number(w_gm[i_up]),
        "lower_gain_margin_dB": db(i_down),
        "lower_gain_margin_rad_s": None if i_down is None else _number(w_gm[i_down]),
        "phase_margin_deg": None if i_pm is None else _number(pm[i_pm]),
        "gain_crossover_rad_s": None if i_pm is None else _number(w_pm[i_pm]),
        "stability_margin": _number(np.min(distance)),
        "stability_margin_rad_s": _number(omega[np.argmin(distance)]),
        "open_loop_poles_outside_unit_circle": int(np.sum(poles > 1 + 1e-9)),
        "open_loop_poles_on_unit_circle": int(np.sum(np.abs(poles - 1) <= 1e-9)),
    }


def _number(x):
    x = float(x)
    return x if math.isfinite(x) else None


def modes(lin: Linearization, count: int = 6, top: int = 4) -> dict:
    """The eigenvalues of A: spectral radius, the ``count`` slowest modes (largest |z|)
    and the ``count`` least-damped oscillatory ones, each with its frequency (Hz), damping
    ratio (of s = ln z / h) and the ``top`` states it lives in by participation factor
    |v_i w_i| (right and left eigenvectors: unit-free), normalised to sum 1."""
    z, V = np.linalg.eig(lin.A)
    W = np.linalg.inv(V)
    s = np.log(z.astype(complex) + 1e-300) / lin.period
    wn = np.abs(s)
    zeta = np.where(wn > 0, -s.real / np.maximum(wn, 1e-300), 1.0)

    def describe(k):
        p = np.abs(V[:, k] * W[k, :])
        p /= p.sum()
        return {"z": [float(z[k].real), float(z[k].imag)], "abs": float(abs(z[k])),
                "frequency_Hz": float(abs(s[k].imag) / (2 * math.pi)),
                "damping_ratio": float(zeta[k]),
                "states": [[str(lin.states[i]), round(float(p[i]), 3)]
                           for i in np.argsort(-p)[:top]]}

    upper = [k for k in range(len(z)) if z[k].imag >= 0]  # one of each conjugate pair
    slow = sorted(upper, key=lambda k: -abs(z[k]))[:count]
    oscillatory = [k for k in upper if abs(s[k].imag) > 1e-6 and abs(z[k]) > 1e-9]
    least = sorted(oscillatory, key=lambda k: zeta[k])[:count]
    return {"spectral_radius": float(np.abs(z).max()), "states": len(z),
            "slowest": [describe(k) for k in slow],
            "least_damped": [describe(k) for k in least]}


# --- The stability map ------------------------------------------------------------------

def gain_family(op: Operating, gains=("K_PF", "K_Dn"), relative=0.25):
    """(A0, {gain: dA/dgain}, base) at ``op`` (A0 on the states every linearization kept:
    ``base.states`` less at most the few that nothing reads). A is affine in K_PF, K_IF and K_Dn: each
    multiplies one term of the command the hybrid law computes within a tick (F_cmd of
    eq. 7, its integral, the normal damping), and nothing else in the tick depends on it.
    So A at any gains is A0 + sum dA/dK (K - K0), from one linearization per gain at
    K0 (1 + ``relative``) (``relative`` if K0 = 0); a real linearization at K_PF = 1.5, 3,
    246 and 300 agrees with it to 6e-8 (relative)."""
    base = linear_model(op)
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


def spectral_radius(A) -> float:
    return float(np.abs(np.linalg.eigvals(A)).max())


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


def boundaries(op: Operating) -> dict:
    """The largest stable K_PF and K_Dn at ``op`` (each with the other at the scenario's),
    the spectral radius there, and the reflex's: the largest stable K_PF with K_IF at the
    reflex's integral gain (``reflex_bound``)."""
    A0, slopes, _ = gain_family(op, gains=("K_PF", "K_Dn", "K_IF"))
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


# --- Validation by simulation -----------------------------------------------------------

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
                        growth: float = 4.0) -> float:
    """s: how long a ``trial`` runs to see a mode z_max (the least stable eigenvalue of the
    loop the model calls unstable, per ``period`` h) grow by e^growth: growth h / ln|z|, at
    least ``shortest``."""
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


__all__ = ["FORCE_COMMAND", "LOOPS", "Operating", "Trial", "WRIST_TORQUE", "boundaries",
           "gain_family", "kicked_context", "largest_stable", "least_stable_mode",
           "linear_model", "loop", "loop_diagram", "loop_margins", "modes", "normal_force",
           "on_wall", "settle", "settle_time", "smallest_stable_K_i", "spectral_radius",
           "stability_map", "trial", "validate", "validation_duration", "variant",
           "with_gains"]
