"""Reaction torque of the grinding process on the disc (paper Sec. II-F, eqs. 22-24).

The printed eq. (24) is dimensionally inconsistent; this module implements a corrected form
(U is a specific energy in J/m^3, the normal material removal rate has
no disc-diameter factor) and a seeded, exactly repeatable noise-plus-impact term N(n, delta).
"""

import math
import numbers

import numpy as np

from pydrake.systems.framework import EventStatus, LeafSystem

from grinding.compiled import kernel
from grinding.random_draws import BlockDraws
from grinding.systems.arguments import number

# At most this many impact pulses superpose; a further arrival while all are running replaces
# the oldest (with the default rate and duration two overlapping impacts already have a
# probability of about 2% per impact, four essentially never happen).
_IMPACT_SLOTS = 4

# Discrete-state layout (one vector), see the class docstring.
_K = 0  # number of periodic updates done so far (the random-stream index of the next one)
_NOISE = 1  # held bounded-noise value, N m
_COUNT = 2  # total number of impact arrivals so far
_STARTS_AT = 3  # start times of the impact pulses, s (-inf: unused)
_AMPS_AT = 3 + _IMPACT_SLOTS  # signed pulse amplitudes, N m
_STARTS = slice(_STARTS_AT, _STARTS_AT + _IMPACT_SLOTS)
_AMPS = slice(_AMPS_AT, _AMPS_AT + _IMPACT_SLOTS)
_NEXT = 3 + 2 * _IMPACT_SLOTS  # noise plus impacts at the next sample time, N m
_STATE_SIZE = 4 + 2 * _IMPACT_SLOTS


class GrindingDisturbance(LeafSystem):
    r"""Reaction torque of the grinding process on the disc about its axle x_T.

    .. pydrake_system::

        name: GrindingDisturbance
        input_ports:
        - v_tool
        - a_tool
        - f_norm
        - contact_area
        output_ports:
        - torque

    **Frames.** Tool frame T: origin at the centre of the disc face (the tool centre point),
    +x_T along the disc axis out of the tool towards the wall (the wall normal direction while
    the disc lies flat on it), y_T and z_T in the disc plane.

    **Ports.**

    - ``v_tool`` (3, m/s): velocity of the tool centre point, expressed in T.
    - ``a_tool`` (3, m/s^2): acceleration of the tool centre point, expressed in T.
    - ``f_norm`` (1, N): normal force of the disc on the wall, positive pushing.
    - ``contact_area`` (1, m^2): the wall-disc contact area A_contact of Table I, as the
      contact is now (a disc that only grazes the wall removes little by plunging).
    - ``torque`` (1, N m): the reaction torque on the disc (acting on the tool) about +x_T.

    **Model** (eqs. 22-24, corrected as listed below)::

        v_norm = max(v_x, 0),  v_tan = |(v_y, v_z)|,  a_tan = |(a_y, a_z)|
        MRR_tan  = v_tan d b                                   [m^3/s]
        MRR_norm = v_norm A_contact                            [m^3/s]
        omega_overload = beta mu (R1 F/2 + R2 F/2 + R3 m a_tan)     [rad/s]   (eq. 22)
        omega = max(omega_0 - omega_overload, min_speed_fraction omega_0)
        tau_grip = mu (R1 F/2 + R2 F/2)                                         [N m]
        tau = sign(F) min(U (MRR_tan + MRR_norm) / omega, tau_grip, max_torque) + N(n, delta)
                                                                                (eq. 24)

    Corrections and choices, against the printed text:

    - U is the specific grinding energy in J/m^3 (Table I says J, which would give eq. 24 the
      units J m^3), so ``U MRR`` is the grinding power in W and ``U MRR / omega`` a torque in
      N m. The printed ``U = K1 / t`` then needs K1 in J/m^2 (Table I: J m);
      :meth:`from_cut_thickness` builds the system that way.
    - The printed ``MRR_norm = v_norm D A_contact`` has units m^4/s; the disc diameter D is
      dropped so that the normal feed sweeps the volume ``v_norm A_contact`` per second.
      Only plunging removes material: a disc moving away from the wall does not grind
      (``max(v_x, 0)``, where ``|v_x|`` would), and A_contact is the real contact area, an
      input (a constant 0.02 m^2 gave 13.5 N m on the axle at the first 0.2 N touch, which
      tipped the wrist on a tilted wall).
    - The process torque is at most ``tau_grip``, the friction torque of eq. (22)'s own
      overload term: the disc's reaction torque is carried by the tangential stresses of the
      contact, at most mu times the pressure, so it cannot exceed mu F at the contact's
      mean radius. The printed eq. (24) has no such bound: at the paper's touch (1.3 N,
      the disc still closing at 0.8 mm/s over its whole face) ``U MRR_norm / omega`` gave
      3.1 N m, the grinder's full power from a push whose grip is 0.04 N m, and its onset
      on the axle joint tilted the disc by 0.04 deg: the centre of pressure 36 mm off
      centre at 3-6 N.
      The noise and impacts N(n, delta) are added as printed (the wheel's unevenness and
      hard inclusions).
    - The process torque is capped at ``max_torque``, the motor's stall torque: near stall
      ``1/omega`` alone multiplied it twenty-fold (2224 N m seen during an impact).
    - ``F^R1_norm`` and ``F^R2_norm`` (the normal force carried at the inner and outer contact
      radii) are not given in the paper; the normal force is split equally between them,
      ``F/2`` each (a uniform split between the two edges of the contact annulus).
    - Eq. (23), ``F = U MRR / v_norm``, is the source model [56] the paper adapts; it is not
      used, because the normal force here is measured (an input), not estimated.
    - Stall: when the overload would bring the disc to (or below) zero speed, the speed is
      clamped to ``min_speed_fraction * omega_0`` so the torque stays finite (it is then the
      largest torque the model gives at that removal rate, a motor near stall).
    - No contact (``F <= 0``): nothing is being ground, so the process torque, the noise and
      the impacts are all zero. A NaN force gives a NaN torque.

    **Noise term N(n, delta).** A bounded noise, uniform on ``[-n, n]``, re-drawn every
    ``sample_period_s`` and held in between, plus random impacts: Poisson arrivals at
    ``impact_rate`` per second, each a half-sine pulse ``+-delta sin(pi (t - t_i) / T_i)`` for
    ``0 <= t - t_i <= T_i = impact_duration`` with a random sign. Overlapping pulses add (up to
    four at once; a fifth replaces the oldest). The arrivals inside each sample period
    ``[t_k, t_k + h)`` are drawn as a Poisson count with mean ``impact_rate h`` and start times
    uniform in the period, which is exactly a Poisson process of that rate.

    **Randomness and state.** No simulation state lives on ``self``. The discrete state vector
    holds ``[k, noise, impact_count, t_start_1..4, amplitude_1..4, next]``: ``k`` counts the
    periodic updates done, and update k takes what it needs from sample k of the seeded
    stream (``grinding.random_draws.BlockDraws``: a noise uniform, a Poisson count and up to
    four arrival offsets and signs), so the whole history is a pure function of
    ``(seed, k)``: the same seed repeats a run exactly, independently of the inputs and of the
    integrator. ``impact_count`` is the number of impact arrivals so far (for diagnostics and
    tests, see :meth:`impact_count`). The noise is 0 until the first update (at t = 0 with a
    simulator starting at 0). The torque is read at the sample times (the plant's steps),
    so the update at t_k also stores ``next``, the noise and impact term at t_k+1: the output
    then depends on the inputs and the state only, never on the context's time.

    Direct feedthrough from all four inputs to ``torque``; the noise and impacts do not depend
    on the inputs (except through the ``F <= 0`` gate).

    Args (defaults: a 180 mm abrasive disc removing a plaster layer, tool about 4 kg):
        U: specific grinding energy, J/m^3 (>= 0). 1e8 J/m^3 = 0.1 J/mm^3, soft mineral
            plaster; metals are 1e10-6e10.
        omega_0: free (no-load) disc speed, rad/s (> 0). 660 rad/s ~ 6300 rpm.
        beta: speed reduction per unit of friction torque, rad/(m N s) (>= 0). 40 gives a ~18 %
            speed drop at the reference 90 N push and a stall near 500 N.
        mu: disc-wall friction coefficient (>= 0). 0.5 for abrasive on plaster.
        R1: inner contact radius, m (>= 0). 0.04 m, the edge of the depressed centre.
        R2: outer contact radius, m (>= 0). 0.09 m, the rim of a 180 mm disc.
        R3: radius at which the tangential inertia force acts, m (>= 0). 0.065 m, the mean
            radius of the contact annulus.
        m: tool mass, kg (>= 0). 4.0 kg, a 180 mm angle grinder.
        d: depth of cut, m (>= 0). 1e-3 m.
        b: width of cut, m (>= 0). 0.18 m, the swept width of the disc face.
        max_torque: the motor's stall torque, N m (> 0). 8 N m, about three times the rated
            torque of a 2 kW angle grinder at 6300 rpm.
        n: bounded-noise amplitude, N m (>= 0). 0.1 N m, ~6 % of the process torque while
            sliding at 0.05 m/s under the reference 90 N push (~1.7 N m).
        delta: impact amplitude, N m (>= 0). 2.0 N m, a hard inclusion roughly doubling the
            torque briefly.
        impact_rate: mean impact arrival rate, 1/s (>= 0). 2 per second.
        impact_duration: duration of each half-sine impact pulse, s (> 0). 0.01 s.
        seed: seed of the random streams, an int >= 0.
        sample_period_s: period of the noise re-draw (and of the impact-arrival draws), s (> 0).
            1e-3 s, the control rate.
        min_speed_fraction: stall clamp on the loaded speed, as a fraction of omega_0,
            in (0, 1]. 0.05.
    """

    def __init__(
        self,
        U=1e8,
        omega_0=660.0,
        beta=40.0,
        mu=0.5,
        R1=0.04,
        R2=0.09,
        R3=0.065,
        m=4.0,
        d=1e-3,
        b=0.18,
        max_torque=8.0,
        n=0.1,
        delta=2.0,
        impact_rate=2.0,
        impact_duration=0.01,
        seed=0,
        sample_period_s=1e-3,
        min_speed_fraction=0.05,
    ):
        super().__init__()
        self._U = number(U, "U", minimum=0.0, unit="J/m^3")
        self._omega_0 = number(omega_0, "omega_0", above=0.0, unit="rad/s")
        self._beta = number(beta, "beta", minimum=0.0, unit="rad/(m N s)")
        self._mu = number(mu, "mu", minimum=0.0)
        self._R1 = number(R1, "R1", minimum=0.0, unit="m")
        self._R2 = number(R2, "R2", minimum=0.0, unit="m")
        self._R3 = number(R3, "R3", minimum=0.0, unit="m")
        self._m = number(m, "m", minimum=0.0, unit="kg")
        self._d = number(d, "d", minimum=0.0, unit="m")
        self._b = number(b, "b", minimum=0.0, unit="m")
        self._max_torque = number(max_torque, "max_torque", above=0.0, unit="N m")
        self._n = number(n, "n", minimum=0.0, unit="N m")
        self._delta = number(delta, "delta", minimum=0.0, unit="N m")
        self._impact_rate = number(impact_rate, "impact_rate", minimum=0.0, unit="1/s")
        self._impact_duration = number(impact_duration, "impact_duration", above=0.0, unit="s")
        if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
            raise ValueError(f"seed must be an int >= 0; got {seed!r}")
        self._seed = int(seed)
        self._h = number(sample_period_s, "sample_period_s", above=0.0, unit="s")
        rate = self._impact_rate * self._h
        self._draws = BlockDraws(self._seed, lambda rng, n: (
            rng.uniform(-1.0, 1.0, n), rng.poisson(rate, n),
            rng.uniform(0.0, 1.0, (n, _IMPACT_SLOTS)),
            rng.choice((-1.0, 1.0), (n, _IMPACT_SLOTS))))
        frac = float(min_speed_fraction) if isinstance(min_speed_fraction, numbers.Real) else np.nan
        if isinstance(min_speed_fraction, bool) or not (0.0 < frac <= 1.0):
            raise ValueError(
                f"min_speed_fraction must be a finite number in (0, 1]; got {min_speed_fraction!r}"
            )
        self._min_speed_fraction = frac
        # The kernels' constants: [U, omega_0, beta mu, R1, R2, R3 m, d, b, max_torque,
        # min_speed_fraction omega_0, mu] and [n, delta, impact_duration, h].
        self._process = np.array([self._U, self._omega_0, self._beta * self._mu, self._R1,
                                  self._R2, self._R3 * self._m, self._d, self._b,
                                  self._max_torque, frac * self._omega_0, self._mu])
        self._noise = np.array([self._n, self._delta, self._impact_duration, self._h])

        self._v_port = self.DeclareVectorInputPort(name="v_tool", size=3)
        self._a_port = self.DeclareVectorInputPort(name="a_tool", size=3)
        self._f_port = self.DeclareVectorInputPort(name="f_norm", size=1)
        self._area_port = self.DeclareVectorInputPort(name="contact_area", size=1)

        x0 = np.zeros(_STATE_SIZE)
        x0[_STARTS] = -np.inf
        self._state_index = self.DeclareDiscreteState(x0)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._h, offset_sec=0.0, update=self._update_noise
        )

        self._torque_port = self.DeclareVectorOutputPort(
            name="torque", size=1, calc=self._calc_torque,
            prerequisites_of_calc={self.xd_ticket()} | {port.ticket() for port in (
                self._v_port, self._a_port, self._f_port, self._area_port)})

    @classmethod
    def from_cut_thickness(cls, K1, t, **kwargs):
        """The system with ``U = K1 / t`` (Table I / eq. 24).

        Args:
            K1: constant relating the cut thickness to the specific energy, J/m^2 (>= 0).
            t: thickness of the cut ahead, m (> 0).
            kwargs: the other constructor arguments.
        """
        if "U" in kwargs:
            raise ValueError("from_cut_thickness computes U = K1 / t; do not pass U as well")
        K1 = number(K1, "K1", minimum=0.0, unit="J/m^2")
        t = number(t, "t", above=0.0, unit="m")
        return cls(U=K1 / t, **kwargs)

    # --- Deterministic part -----------------------------------------------------------------

    def process_torque(self, v_tool, a_tool, f_norm, contact_area):
        """The noise-free torque of eq. (24) for the given inputs, N m; pure function."""
        v = [float(x) for x in v_tool]
        a = [float(x) for x in a_tool]
        if len(v) != 3 or len(a) != 3:
            raise ValueError(f"v_tool and a_tool must be 3-vectors, got {v_tool!r}, {a_tool!r}")
        return _process_torque(v[0], math.hypot(v[1], v[2]), math.hypot(a[1], a[2]),
                               float(f_norm), float(contact_area), self._process)

    # --- Noise and impacts ------------------------------------------------------------------

    def impact_count(self, context):
        """Number of impact arrivals so far in ``context``'s state."""
        return int(context.get_discrete_state(self._state_index).GetAtIndex(_COUNT))

    def impact_pulses(self, context):
        """``(start_times, amplitudes)`` of the (up to four) most recent impact pulses."""
        x = context.get_discrete_state(self._state_index).value()
        return x[_STARTS].copy(), x[_AMPS].copy()

    def _update_noise(self, context, discrete_state):
        # discrete_state enters holding the current state (Drake's); the kernel updates it.
        x = discrete_state.get_mutable_value(self._state_index)
        t = context.get_time()
        # The noise torque is read at the sample times: that of the next one, t_k+1 as
        # Drake's periodic event computes it, is held in the state.
        _advance(x, *self._draws(int(x[_K])), t, (round(t / self._h) + 1) * self._h,
                 self._noise)
        return EventStatus.Succeeded()

    def _calc_torque(self, context, output):
        v, a = self._v_port.Eval(context), self._a_port.Eval(context)
        F = self._f_port.Eval(context)[0]
        tau = _process_torque(v[0], math.hypot(v[1], v[2]), math.hypot(a[1], a[2]), F,
                              self._area_port.Eval(context)[0], self._process)
        if F > 0.0:
            tau += context.get_discrete_state(self._state_index).GetAtIndex(_NEXT)
        output.SetAtIndex(0, tau)


@kernel
def _larger(a, b):
    """Python's max(a, b) (a unless b > a: a NaN ``a`` is kept)."""
    return b if b > a else a


@kernel
def _process_torque(v_x, v_tan, a_tan, F, area, p):
    """N m: the noise-free torque of eq. (24) (``process_torque``) from v_x, v_tan = |(v_y,
    v_z)|, a_tan = |(a_y, a_z)| (the norms are Python's ``math.hypot``, in the caller), F and
    A_contact; p: [U, omega_0, beta mu, R1, R2, R3 m, d, b, max_torque, min_speed_fraction
    omega_0, mu]. The operations in the class's order (its docstring's model)."""
    if np.isnan(F):
        return np.nan
    if F <= 0.0:
        return 0.0
    U, omega_0, beta_mu, R1, R2, R3_m, d, b, max_torque, omega_min, mu = (
        p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9], p[10])
    mrr_tan = v_tan * d * b
    mrr_norm = _larger(v_x, 0.0) * _larger(area, 0.0)
    F_r = R1 * F / 2.0 + R2 * F / 2.0  # F times the contact's mean radius (R1 + R2) / 2, N m
    omega_overload = beta_mu * (F_r + R3_m * a_tan)
    omega = _larger(omega_0 - omega_overload, omega_min)
    tau = U * (mrr_tan + mrr_norm) / omega
    grip = mu * F_r
    tau = grip if grip < tau else tau
    return max_torque if max_torque < tau else tau  # F > 0 here


@kernel
def _advance(x, noise, arrivals, offsets, signs, t, t_next, c):
    """Update k at time t, in place on the state ``x`` (the class's docstring): the held
    noise from the uniform ``noise``, the ``arrivals`` (Poisson count) pulses started at t +
    h sorted(``offsets``) with ``signs``, k + 1, and the noise plus impacts at ``t_next``.
    c: [n, delta, impact_duration, h]."""
    n, delta, duration, h = c[0], c[1], c[2], c[3]
    x[_NOISE] = n * noise
    if arrivals:
        arrivals = min(arrivals, _IMPACT_SLOTS)  # more in one period: p ~ 1e-16
        starts = t + h * np.sort(offsets[:arrivals])
        for i in range(arrivals):
            slot = -1
            for j in range(_IMPACT_SLOTS):  # the first free slot, else the oldest pulse's
                if x[_STARTS_AT + j] + duration <= starts[i]:
                    slot = j
                    break
            if slot < 0:
                slot = np.argmin(x[_STARTS_AT:_STARTS_AT + _IMPACT_SLOTS])
            x[_STARTS_AT + slot] = starts[i]
            x[_AMPS_AT + slot] = signs[i] * delta
        x[_COUNT] += arrivals
    x[_K] += 1.0
    tau = x[_NOISE]  # the bounded noise plus the impacts' half-sines at t_next
    for j in range(_IMPACT_SLOTS):
        elapsed = t_next - x[_STARTS_AT + j]
        if 0.0 <= elapsed <= duration:
            tau += x[_AMPS_AT + j] * math.sin(math.pi * elapsed / duration)
    x[_NEXT] = tau


