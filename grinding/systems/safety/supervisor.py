"""The supervisor: a sustained sensor fault ends in a defined, latched safe state."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import InputPortIndex, LeafSystem
from pydrake.systems.primitives import PortSwitch

from grinding.compiled import kernel
from grinding.model.arm_state import ArmState
from grinding.model.robot import NUM_JOINTS
from grinding.systems.arguments import number

CAUSES = ("ft_nonfinite", "ft_frozen", "encoders_nonfinite", "encoders_frozen", "radars_dark",
          "blind_hold")
"""What tripped the supervisor; its ``status`` gives the cause's number, 1 + its index."""
FT_CAUSES = (1, 2)
ENCODER_CAUSES = (3, 4)
HEALTHY, SAFE = InputPortIndex(1), InputPortIndex(2)
"""The inputs of a ``safe_switch``: the controller's own signal, and the supervisor's."""
COMMAND = ("r_d", "dr_d", "ddr_d", "f_cmd", "s_f", "s_v")
"""The command the supervisor takes over on a trip, stacked in this order (sizes 3, 3, 3,
1, 1, 1): the position loop's reference and the hybrid law's force and selection."""
COMMAND_SIZES = (3, 3, 3, 1, 1, 1)
_N = NUM_JOINTS


def safe_switch(size: int) -> PortSwitch:
    """A PortSwitch of ``size`` whose input ``healthy`` (HEALTHY) passes the controller's
    signal and ``safe`` (SAFE) the supervisor's, as the supervisor's selector says."""
    switch = PortSwitch(size)
    ports = [switch.DeclareInputPort(name).get_index() for name in ("healthy", "safe")]
    if ports != [HEALTHY, SAFE]:
        raise RuntimeError(f"PortSwitch numbered its inputs {ports}, not [1, 2]")
    return switch


def quintic_stop(v0, a0, a_max, j_max, T_min=0.0):
    """(T (s), coefficients (6 x 3)): a quintic p(tau) = sum c_i tau^i from p = 0 with
    velocity ``v0`` and acceleration ``a0`` (3, m/s and m/s^2) to rest, at
    v0 T / 2 + a0 T^2 / 12 (the rest-to-rest S-curve of the speed when a0 = 0), over the
    shortest T >= ``T_min`` at which |a| <= max(a_max, |a0|) and |jerk| <= j_max."""
    v0, a0 = np.asarray(v0, float), np.asarray(a0, float)
    a_limit = max(a_max, float(np.linalg.norm(a0)))
    speed = float(np.linalg.norm(v0))
    T = max(T_min, 1.875 * speed / a_limit, math.sqrt(5.78 * speed / j_max),
            float(np.linalg.norm(a0)) / j_max, 1e-3)
    tau = np.linspace(0.0, 1.0, 201)
    for _ in range(200):
        c = _quintic(v0, a0, v0 * T / 2 + a0 * T**2 / 12, T)
        s = tau * T
        a = np.outer(np.ones_like(s), 2 * c[2]) + np.outer(6 * s, c[3]) \
            + np.outer(12 * s**2, c[4]) + np.outer(20 * s**3, c[5])
        j = np.outer(np.ones_like(s), 6 * c[3]) + np.outer(24 * s, c[4]) \
            + np.outer(60 * s**2, c[5])
        if (np.linalg.norm(a, axis=1).max() <= a_limit * (1 + 1e-9)
                and np.linalg.norm(j, axis=1).max() <= j_max * (1 + 1e-9)):
            return T, c
        T *= 1.05
    raise RuntimeError("quintic_stop: no stop within 200 tries")  # not reached


def _quintic(v0, a0, p1, T):
    """Coefficients (6 x 3) of the quintic from (0, v0, a0) at 0 to (p1, 0, 0) at T."""
    A = np.array([[T**3, T**4, T**5], [3 * T**2, 4 * T**3, 5 * T**4],
                  [6 * T, 12 * T**2, 20 * T**3]])
    rhs = np.array([p1 - v0 * T - a0 * T**2 / 2, -v0 - a0 * T, -a0])
    return np.vstack([np.zeros(3), v0, a0 / 2, np.linalg.solve(A, rhs)])


def backoff_duration(distance, v_max, a_max, j_max):
    """s: the shortest rest-to-rest quintic over ``distance`` (m) within the speed,
    acceleration and jerk limits: its peaks are 1.875 d / T, 5.7735 d / T^2, 60 d / T^3."""
    return max(1.875 * distance / v_max, math.sqrt(5.7735 * distance / a_max),
               (60.0 * distance / j_max) ** (1.0 / 3.0))


def safe_state_s(op) -> float:
    """s: at most how long from a trip until the safe state holds, at the operating point
    ``op`` (``grinding.model.operating_point``): the release (the ForceLimiter's highest
    command, ``op.trip_force``, or the longest stop from the task's top speed and
    acceleration, within its limits) and the back-off."""
    t, v = op.scenario.task, op.scenario.safety.supervisor
    release = op.trip_force / v.release_rate
    stop = quintic_stop([t.v_max, 0, 0], [t.a_max, 0, 0], t.a_max, t.j_max, release)[0]
    return stop + backoff_duration(v.backoff, t.v_max, t.a_max, t.j_max)


def _at(c, tau):
    """(p, v, a) of the quintic of coefficients ``c`` (6 x 3) at ``tau``."""
    powers = tau ** np.arange(6)
    return (powers @ c, (np.arange(1, 6) * powers[:5]) @ c[1:],
            (np.array([2.0, 6.0, 12.0, 20.0]) * powers[:4]) @ c[2:])


class Supervisor(LeafSystem):
    r"""Watches the encoders, the F/T sensor and the radars as the controller reads them and,
    when one of them fails for longer than the scenario allows, takes the arm to a safe
    state and keeps it there. Latched: it never returns to grinding by itself.

    .. pydrake_system::

        name: Supervisor
        input_ports:
        - measured_state
        - wrench
        - ranges
        - t_impact
        - command
        - arm_state
        - blind_hold
        output_ports:
        - wrench_select
        - command_select
        - drive_stop
        - command
        - status

    **Inputs**, the controller's: ``measured_state`` (12, the encoders [q (rad); v (rad/s)]),
    ``wrench`` (6, the F/T reading as it comes), ``ranges`` (4, m, the radars), ``t_impact``
    (1, s, the force loop's contact time, NaN out of contact), ``command`` (12: the
    controller's own r_d, dr_d, ddr_d (m, m/s, m/s^2 in W), F_cmd (N), S_f, S_v;
    ``COMMAND``), ``arm_state`` (``ArmModel``: the tool's pose) and ``blind_hold`` (1: the
    plan clock's ``pause``, 1 while the plan is held because the radars cannot give the
    wall's plane before contact).

    **Trips** (sample by sample, at the control period h; the first latches). In the
    controller the readings come through the SensorGate: one outside its sensor's range
    (an F/T saturated, an encoder past its counter) is NaN here, a non-finite one:

    - ``ft_nonfinite``: the F/T reading non-finite for longer than ``ft_timeout_s``;
    - ``ft_frozen``: ``ft_frozen_samples`` readings in a row each bit for bit the one
      before, or ``ft_channel_frozen_samples`` in which one watched component
      (``ft_channels``) repeats, counted while the encoders change (a resting arm's
      noiseless reading may repeat: the count holds then); 0 = off;
    - ``encoders_nonfinite`` / ``encoders_frozen``: ``encoder_frozen_samples`` readings in a
      row non-finite, or bit for bit the one before while the reading's own velocity or the
      plan's dr_d is not zero, or in which one joint's [q_j; v_j] repeats while its own
      velocity is not zero (a healthy reading then always changes). A non-finite reading is
      non-finite from the first sample on, never "frozen";
    - ``radars_dark``: no radar return at all, in contact (t_impact finite), for longer than
      ``radars_dark_s`` (the caller's: the distance the tool may travel blind at the path's
      top speed);
    - ``blind_hold``: the plan held blind before contact for longer than ``radars_dark_s``
      (the same spell): nothing ends such a hold but the radars seeing again, and the tool
      stands in front of a wall it cannot see (an edge, an opening, a fouled radar).

    **Safe state, F/T and radars.** The controller keeps the arm (the encoders are sound);
    its command switches to the supervisor's (``command_select``):

    1. Release, from the trip for T_1 = max(|F_0| / ``release_rate``, T_stop): F_cmd ramps
       from its value at the trip, F_0, to 0 at ``release_rate``; S_f stays as it was; the
       reference stops from the plan's position, velocity and acceleration at the trip on a
       quintic within the task's a_max and j_max (``quintic_stop``).
    2. Back-off: S_f = 0 (the normal axis back under position control), F_cmd = 0, and the
       reference moves from the stop point, its normal component at the tool's, by
       ``backoff`` along -n, n the disc axis at the trip (the wrist holds it normal to the
       wall: the controller's estimate of the wall normal), on a rest-to-rest quintic within
       v_max, a_max and j_max (``backoff_duration``).
    3. Hold: there, held by the position loop's critically damped PD.

    On an F/T trip the tared wrench the wrist admittance and the force blocks read switches
    to zero as well (``wrench_select``: no contact is measured any more; the wrist servoes
    its orientation command instead of holding a stale torque).

    **Safe state, encoders.** Without the encoders no controller can hold an arm (a model
    driven by its own torques and the F/T, tried: the wrist's roll, the tool's weight above
    its axis, diverges from it with a time constant of ~0.15 s, in contact faster). So, as a
    real cell's controller, it hands the arm to the drives' own safe stop (``drive_stop``:
    SAFE), which runs on the drives' own encoders: gravity compensation and joint damping,
    the tool limp against the wall, held where it stops
    (``grinding.systems.safety.drive_safe_stop``).

    ``status`` (2): [cause (0 = none, else 1 + its index in CAUSES), t_trip (s, NaN)]. The
    selectors (abstract ``InputPortIndex``, HEALTHY or SAFE) drive ``safe_switch`` es.

    **Timing.** One periodic *unrestricted* update every h (the selectors are abstract
    state), which runs, as the plant's own step, before the controller's discrete updates
    of the same time: it sees the sensors of the step before (one sample late for the
    detection) and writes the command those updates then read. Healthy, it compares the
    readings with the last ones and stores them; it reads ``command`` only on a trip and
    when the encoders repeat bit for bit with every joint's velocity zero (whether the plan
    moves, dr_d), so the command's blocks are evaluated in the discrete updates, once, and
    not before its update as well; its outputs are state, switched in C++.

    Arguments: ``control_period_s`` h (s), ``ft_timeout_s`` (s), ``ft_frozen_samples``,
    ``encoder_frozen_samples``, ``radars_dark_s`` (s), ``release_rate`` (N/s), ``backoff``
    (m) and the task's ``v_max`` (m/s), ``a_max`` (m/s^2), ``j_max`` (m/s^3), each > 0 (the
    frozen counts >= 2; ``ft_frozen_samples`` 0 = off); ``ft_channel_frozen_samples`` (0 =
    off) and ``ft_channels`` (6 booleans: the components watched one by one, those with
    noise; default none).
    """

    def __init__(self, control_period_s, ft_timeout_s, ft_frozen_samples,
                 encoder_frozen_samples, radars_dark_s, release_rate, backoff, v_max, a_max,
                 j_max, ft_channel_frozen_samples=0, ft_channels=None):
        super().__init__()
        self._h = h = number(control_period_s, "control_period_s", above=0.0, unit="s")
        self._ft_samples = round(number(ft_timeout_s, "ft_timeout_s", above=0.0, unit="s")
                                 / h)
        self._ft_frozen = int(number(ft_frozen_samples, "ft_frozen_samples", minimum=0))
        if self._ft_frozen == 1:
            raise ValueError("ft_frozen_samples must be 0 (off) or >= 2, got 1")
        self._enc_frozen = int(number(encoder_frozen_samples, "encoder_frozen_samples",
                                      minimum=2))
        self._dark_samples = round(number(radars_dark_s, "radars_dark_s", above=0.0,
                                          unit="s") / h)
        self._rate = number(release_rate, "release_rate", above=0.0, unit="N/s")
        self._backoff = number(backoff, "backoff", above=0.0, unit="m")
        self._limits = [number(v_max, "v_max", above=0.0, unit="m/s"),
                        number(a_max, "a_max", above=0.0, unit="m/s^2"),
                        number(j_max, "j_max", above=0.0, unit="m/s^3")]
        self._T_b = backoff_duration(self._backoff, *self._limits)
        channel = int(number(ft_channel_frozen_samples, "ft_channel_frozen_samples",
                             minimum=0))
        if channel == 1:
            raise ValueError("ft_channel_frozen_samples must be 0 (off) or >= 2, got 1")
        watched = np.zeros(6) if ft_channels is None else np.asarray(ft_channels, float)
        if watched.shape != (6,):
            raise ValueError(f"ft_channels must be 6 booleans, got {ft_channels!r}")
        # The watch's limits: [F/T non-finite samples, F/T frozen samples (0: off), encoder
        # frozen samples, dark samples, one F/T component frozen samples (0: off), the
        # components watched (6, 1/0)].
        self._watch_limits = np.r_[self._ft_samples, self._ft_frozen, self._enc_frozen,
                                   self._dark_samples, channel, watched != 0].astype(float)

        self._x = self.DeclareVectorInputPort("measured_state", 2 * _N)
        self._u = self.DeclareVectorInputPort("wrench", 6)
        self._ranges = self.DeclareVectorInputPort("ranges", 4)
        self._t_impact = self.DeclareVectorInputPort("t_impact", 1)
        self._command_in = self.DeclareVectorInputPort("command", sum(COMMAND_SIZES))
        self._arm = self.DeclareAbstractInputPort(
            "arm_state", AbstractValue.Make(ArmState(np.zeros(_N), np.zeros(_N))))
        self._blind = self.DeclareVectorInputPort("blind_hold", 1)

        self._selects = {name: self.DeclareAbstractState(AbstractValue.Make(HEALTHY))
                         for name in ("wrench_select", "command_select", "drive_stop")}
        self._status = self.DeclareDiscreteState([0.0, math.nan])
        self._command = self.DeclareDiscreteState(sum(COMMAND_SIZES))
        # [the cause (0 while healthy); F/T non-finite, F/T repeated, encoders bad, dark in
        #  contact: samples in a row; the last readings, bit for bit: encoders (12), F/T (6);
        #  held blind, each F/T component repeated (6), each joint repeated (6): samples in a
        #  row]
        self._memory = self.DeclareDiscreteState(np.r_[np.zeros(5), np.full(2 * _N + 6, np.nan),
                                                       np.zeros(1 + 6 + _N)])
        # [n (3), F_0, S_f, S_v, T_1, t_2 (NaN until the back-off starts), r_2 (3),
        #  the stop's quintic coefficients (18)]
        self._plan = self.DeclareDiscreteState(np.full(29, np.nan))
        self.DeclarePeriodicUnrestrictedUpdateEvent(h, 0.0, self._update)

        for name, index in self._selects.items():
            self.DeclareStateOutputPort(name, index)
        self.DeclareStateOutputPort("command", self._command)
        self.DeclareStateOutputPort("status", self._status)

    def _update(self, context, state):
        memory = state.get_mutable_discrete_state(self._memory).get_mutable_value()
        if memory[0] != 0.0:
            if memory[0] not in ENCODER_CAUSES:
                self._safe(context, state,
                           context.get_discrete_state(self._status).get_value()[1])
            return
        readings = (self._x.Eval(context), self._u.Eval(context), self._ranges.Eval(context),
                    self._t_impact.Eval(context)[0])
        blind = self._blind.Eval(context)[0]
        cause = _watch(*readings, _NO_COMMAND, blind, memory, self._watch_limits)
        if cause < 0:  # the encoders repeat at rest: the plan's dr_d decides
            cause = _watch(*readings, self._command_in.Eval(context), blind, memory,
                           self._watch_limits)
        if cause:
            self._trip(context, state, cause)

    def _trip(self, context, state, cause):
        t = context.get_time()
        state.get_mutable_discrete_state(self._status).SetFromVector([cause, t])
        select = state.get_mutable_abstract_state
        if cause in ENCODER_CAUSES:
            select(self._selects["drive_stop"]).set_value(SAFE)
            return
        if cause in FT_CAUSES:
            select(self._selects["wrench_select"]).set_value(SAFE)
        select(self._selects["command_select"]).set_value(SAFE)
        command = self._command_in.Eval(context)
        f_0 = float(command[9])
        T_1, coefficients = quintic_stop(command[3:6], command[6:9], self._limits[1],
                                         self._limits[2], abs(f_0) / self._rate)
        coefficients[0] = command[:3]
        plan = np.r_[self._arm.Eval(context).R_WT[:, 0], f_0, command[10], command[11], T_1,
                     math.nan, np.full(3, math.nan), coefficients.ravel()]
        state.get_mutable_discrete_state(self._plan).SetFromVector(plan)
        self._write_command(state, plan, t, 0.0)

    def _safe(self, context, state, t_trip):
        plan = context.get_discrete_state(self._plan).get_value()
        t = context.get_time()
        if t - t_trip >= plan[6] and math.isnan(plan[7]):  # the back-off starts here
            n, r_1 = plan[:3], _at(plan[11:].reshape(6, 3), plan[6])[0]
            p = self._arm.Eval(context).p_WT
            plan = plan.copy()
            plan[7], plan[8:11] = t, r_1 + n * float(n @ (p - r_1))
            state.get_mutable_discrete_state(self._plan).SetFromVector(plan)
        self._write_command(state, plan, t, t - t_trip)

    def _write_command(self, state, plan, t, tau):
        n, f_0, s_f, s_v, T_1, t_2 = plan[:3], plan[3], plan[4], plan[5], plan[6], plan[7]
        if math.isnan(t_2):  # 1. release: F_cmd ramps to 0, the reference stops
            r, v, a = _at(plan[11:].reshape(6, 3), min(tau, T_1))
            f = math.copysign(max(abs(f_0) - self._rate * tau, 0.0), f_0)
        else:  # 2. back off along -n, 3. hold
            sigma = min((t - t_2) / self._T_b, 1.0)
            s = sigma**3 * (10 - 15 * sigma + 6 * sigma**2)
            ds = 30 * sigma**2 * (1 - sigma)**2 / self._T_b
            dds = 60 * sigma * (1 - sigma) * (1 - 2 * sigma) / self._T_b**2
            d = -self._backoff * n
            r, v, a, f, s_f, s_v = plan[8:11] + s * d, ds * d, dds * d, 0.0, 0.0, 1.0
        state.get_mutable_discrete_state(self._command).SetFromVector(
            np.r_[r, v, a, f, s_f, s_v])


_NO_COMMAND = np.empty(0)
"""``_watch``'s ``command`` when the controller's command has not been read."""


@kernel
def _watch(x, u, ranges, t_impact, command, blind, memory, limits):
    """The cause that trips (1-6, ``CAUSES``; 0: healthy), the counts and the last finite
    readings updated in ``memory`` [cause; F/T non-finite, F/T repeated, encoders bad, dark
    in contact: samples in a row; encoders (12), F/T (6), bit for bit; held blind (``blind``
    >= 0.5), each F/T component repeated (6), each joint repeated (6): samples in a row]. The
    whole reading repeated bit for bit while the joints should move (their own velocity or
    the plan's) is frozen, and so is one joint's [q_j; v_j] repeated while its own velocity
    is not zero (a joint the plan leaves still may read the same exactly); the F/T's
    repeats, whole or per watched component, count while the arm's reading changes. A
    non-finite reading is never compared (the memory starts as NaN).

    The plan's dr_d (``command``, ``COMMAND``) decides only a reading repeated whole with
    every joint's velocity zero: with ``command`` empty (not read) that case returns -1,
    ``memory`` untouched, for a call with the command."""
    x_finite = np.isfinite(np.sum(x))
    u_finite = np.isfinite(np.sum(u))
    x_same = x_finite and _same_bits(x, memory[5:17])
    u_same = u_finite and _same_bits(u, memory[17:23])
    moving = False
    for j in range(_N):
        moving |= x[_N + j] != 0.0
    if x_same and not moving:
        if command.size == 0:
            return -1
        moving = command[3] != 0.0 or command[4] != 0.0 or command[5] != 0.0  # the plan's
    joint_frozen = 0.0
    for j in range(_N):
        k = 30 + j
        # (finite values: equal is the same bits but for -0.0 and 0.0)
        same = x_finite and x[j] == memory[5 + j] and x[_N + j] == memory[5 + _N + j]
        memory[k] = memory[k] + 1.0 if same and x[_N + j] != 0.0 else 0.0  # its own v
        joint_frozen = max(joint_frozen, memory[k])
    channel_frozen = 0.0
    for i in range(6):
        k = 24 + i
        if limits[5 + i] != 0.0 and u_finite and u[i] == memory[17 + i]:
            memory[k] += 0.0 if x_same else 1.0  # holds while the arm rests
        else:
            memory[k] = 0.0
        channel_frozen = max(channel_frozen, memory[k])
    seen = False
    for r in ranges:
        seen |= r < np.inf
    ft_nan = 0.0 if u_finite else memory[1] + 1
    ft_same = memory[2] + (0.0 if x_same else 1.0) if u_same else 0.0
    enc_bad = memory[3] + 1 if not x_finite or (x_same and moving) else 0.0
    enc_count = enc_bad if not x_finite else max(enc_bad, joint_frozen)
    dark = 0.0 if seen else memory[4] + (1.0 if np.isfinite(t_impact) else 0.0)  # in contact
    held = memory[23] + 1.0 if blind >= 0.5 else 0.0
    cause = (1 if ft_nan > limits[0]
             else 2 if ((limits[1] and ft_same >= limits[1])
                        or (limits[4] and channel_frozen >= limits[4]))
             else (3 if not x_finite else 4) if enc_count >= limits[2]
             else 5 if dark > limits[3]
             else 6 if held > limits[3] else 0)
    memory[0], memory[1], memory[2], memory[3], memory[4] = cause, ft_nan, ft_same, enc_bad, dark
    memory[23] = held
    if x_finite:
        memory[5:17] = x
    if u_finite:
        memory[17:23] = u
    return cause


@kernel
def _same_bits(a, b):
    """Whether a and b hold the same floats bit for bit (NaN equal to the same NaN)."""
    return np.all(a.view(np.int64) == b.view(np.int64))


__all__ = ["CAUSES", "COMMAND", "COMMAND_SIZES", "HEALTHY", "SAFE", "Supervisor",
           "backoff_duration", "quintic_stop", "safe_state_s", "safe_switch"]
