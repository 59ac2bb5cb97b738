"""Stability margins of the closed loop in contact: the linear model and the loops' margins.

The closed loop (plant, sensors, controller, the deterministic grinding torque) is
linearized about a settled grinding contact at the control period h by
``grinding.analysis.linearize`` (finite differences of the one-period map, as the simulator
steps it): x[k+1] = A x[k] + B u[k]. Two loops are broken at named signals, each by an
injection u = y + d (``loop_diagram``): the force command into the hybrid law
(``FORCE_COMMAND``, eq. 1) and the wrist torques of joints 4-6 (``WRIST_TORQUE``,
eq. 20). With d = 0 the loop is the one simulated, so one settled Context gives the
closed loop (A), and opening an injection gives the loop transfer L = -G at that signal
(unity negative-feedback convention, so the gain and phase margins are the usual ones).

The settled contact (``settle``) is the middle of the first segment along the wall:
the force ramp over, the disc sliding at the feed. While it slides, Coulomb friction is
a smooth function of the slip velocity; on the dwell before, the disc sticks, and
friction in stick has no derivative (linearized there, the slow modes moved with the
difference step).
The grinding torque's noise and impacts are off (they are inputs, not part of the loop),
and so are the sensors' noise and rounding in the world (``quiet_sensors``): rounding has a
derivative of 0 almost everywhere and a jump between (differenced, it opens the loops
through the F/T sensor and the encoders), so, as in a quantizer's usual linear model, it is
an additive noise of unit gain, not part of the loop. The controller keeps the noise figures
it is configured from (its estimators' gains), the sensors their sample periods.

Held, not in the model: the radars between their 100 Hz samples (the map is that of a
tick at which they hold), hence the radar loop (radars -> the wall estimator ->
OrientationCommand's desired axis, 5 1/s) is open, with the wall estimator's state, and
OrientationCommand's desired axis itself (a unit vector, whose update is undefined off the
sphere); see ``Linearization.held`` for every entry.

Variants of a settled contact (``variant``: other gains, F/T filter, an extra sample of
delay on the F/T reading) take its state: at a settled contact the state hardly depends
on K_PF, K_Dn, the filter or a delay (they multiply errors and rates that are nearly
zero: F_d - F is 0.3 N on the paper's contact). Another wall is settled anew
(``on_wall``). How far each gain may go, and its check by simulation, is
``grinding.analysis.stability_map``.
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, ZeroOrderHold

from grinding.analysis.linearize import Linearization, copy_state, leaves, linearize
from grinding.diagram import build_diagram, make_trajectory, monitored_port
from grinding.model.operating_point import (OperatingPoint, as_operating_point,
                                           operating_point)
from grinding.model.robot import set_arm_positions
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
"""Entries held (``grinding.analysis.linearize``): the desired disc axis, a unit vector; the
supervisor's and the F/T tare's state, which healthy do not act on the loop (the last
readings the freeze checks compare, counters, a safe command not selected; the offset, fixed
once tared); the wall estimator's (``WallEstimator``: the fitted surface, its information,
the latest sample, its outputs), the radar loop being open (module docstring). Free, its
information decays by the forgetting factor with no radar sample in the tick, which the
map turns into a spurious growing mode (|z| = 1.0020 on the paper's contact, as
e^(h / wall_memory_s) = 1.0020)."""
STEP = 1e-6
"""Relative difference step (entry v moves by STEP (1 + |v|), a tenth or a hundredth of
it where the map is not linear at that scale, ``grinding.analysis.linearize``). On the paper's
contact 1e-7, 1e-6 and 1e-5 give spectral radii within 3e-6 and phase margins within
0.02 deg (``grinding.analysis.margins_report.step_study``)."""
STEPS = (1e-7, 1e-6, 1e-5)
def linearization_point(scenario: Scenario) -> OperatingPoint:
    """The operating point of ``scenario`` (checked against its arm: the start and the gains
    the model gives) with the grinding torque's noise and impacts off (eq. 24 stays), and
    the supervisor's watch of each F/T component off: it needs the sensor's noise (a
    component that repeats is frozen), and the world the loops are linearized in is quiet
    (``quiet_sensors``)."""
    checked = operating_point(scenario)
    s = checked.scenario
    safety = dc.replace(s.safety, supervisor=dc.replace(s.safety.supervisor,
                                                        ft_channel_frozen_samples=0))
    return checked.variant(dc.replace(
        s, disturbance=dc.replace(s.disturbance, noise=0.0, impact=0.0), safety=safety))


def quiet_sensors(scenario: Scenario) -> Scenario:
    """``scenario`` with its sensors' noise and rounding off (their sample periods, the
    F/T bias and the radars' range kept): the world the loops are linearized in."""
    ss = scenario.sensors
    ft, encoders = ss.force_torque, ss.encoders
    sensors = dc.replace(
        ss, force_torque=dc.replace(ft, noise_std=[0.0] * len(ft.noise_std),
                                    resolution=[0.0] * len(ft.resolution)),
        radars=dc.replace(ss.radars, noise_std=0.0),
        encoders=dc.replace(encoders, position_resolution=0.0, velocity_noise_std=0.0))
    return dc.replace(scenario, sensors=sensors)


def loop_diagram(point: OperatingPoint, extra_delay: int = 0):
    """(diagram, built): ``build_diagram`` at ``point`` with each of LOOPS fed through an
    injection, u = y + d (input ``name`` = d, 0 closes the loop as built; output ``name`` =
    y through a ZeroOrderHold, i.e. the value the updates of a tick read), and
    ``extra_delay`` samples of delay on the F/T reading (world.wrench); the world's sensors
    are ``quiet_sensors``."""
    h = point.scenario.controller.control_period
    opened = LOOPS + ((WRENCH,) if extra_delay else ())
    built = build_diagram(point, open_signals=opened,
                          world_scenario=quiet_sensors(point.scenario))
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

    point: OperatingPoint
    """The operating point the contact settled at (its scenario, checked)."""
    diagram: object
    built: object
    context: object
    extra_delay: int = 0

    @property
    def scenario(self) -> Scenario:
        """The scenario (``point.scenario``)."""
        return self.point.scenario

    @property
    def period(self) -> float:
        return self.scenario.controller.control_period

    def world_output(self, name: str) -> np.ndarray:
        world = self.built.world
        return world.GetOutputPort(name).Eval(world.GetMyContextFromRoot(self.context)).copy()


def settle_time(op_or_scenario) -> float:
    """s: the middle of the first segment along the wall (after the approach and its
    dwell), on a tick of the control period at which the radars do not sample (of an
    operating point, or a scenario's)."""
    point = as_operating_point(op_or_scenario)
    scenario = point.scenario
    trajectory = make_trajectory(point)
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
    """Simulates ``scenario`` at its ``linearization_point`` to ``t`` (default
    ``settle_time``) and returns its settled contact (``Operating``). ScenarioError if the
    contact is not settled there (no contact, or the force ramp of eq. 14 not over),
    RuntimeError if the run fails."""
    point = linearization_point(scenario)
    scenario = point.scenario
    t = settle_time(point) if t is None else _quiet_tick(scenario, t)
    diagram, built = loop_diagram(point)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    _close_injections(diagram, context)
    plant = world_plant(built.world)
    set_arm_positions(plant, plant.GetMyMutableContextFromRoot(context), point.q0)
    simulator.Initialize()
    now = 0.0
    while now < t - 1e-12:
        now = min(t, now + 0.05)
        simulator.AdvanceTo(now)
        if progress:
            progress(now, t)
    op = Operating(point, diagram, built, context)
    t_impact = float(_controller_output(op, "t_impact")[0])
    f_d = float(_controller_output(op, "f_d")[0])
    if not math.isfinite(t_impact) or f_d < scenario.task.force:
        raise ScenarioError(f"no settled contact at t = {t:.3f} s (contact at {t_impact:.3f} "
                            f"s, the force ramp at {f_d:.1f} of {scenario.task.force:g} N): "
                            "simulate longer")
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
    state of ``op``; the delay's samples hold the F/T reading of ``op``. Not checked again
    (``OperatingPoint.variant``): ``op.scenario`` was, and the gains past the checks' bounds
    are what the map explores."""
    extra_delay = op.extra_delay if extra_delay is None else extra_delay
    point = op.point.variant(scenario)
    diagram, built = loop_diagram(point, extra_delay)
    context = diagram.CreateDefaultContext()
    _close_injections(diagram, context)
    copy_state(op.diagram, op.context, diagram, context)
    reading = op.world_output("wrench")
    for path, leaf in leaves(diagram):
        if path.startswith(f"{WRENCH}.delay_"):
            leaf.GetMyMutableContextFromRoot(context).SetDiscreteState(0, reading)
    return Operating(point, diagram, built, context, extra_delay)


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


def spectral_radius(A) -> float:
    """The largest |z| of A's eigenvalues: the discrete loop is stable below 1."""
    return float(np.abs(np.linalg.eigvals(A)).max())


__all__ = ["FORCE_COMMAND", "LOOPS", "Operating", "WRIST_TORQUE", "linear_model",
           "linearization_point", "loop", "loop_diagram", "loop_margins", "modes", "on_wall",
           "quiet_sensors", "settle", "settle_time", "spectral_radius", "variant", "with_gains"]
