"""Force control loop and force reference (paper Fig. 2, green; eqs. 7 and 14)."""

import math

import numpy as np
from pydrake.systems.framework import LeafSystem

from grinding.compiled import kernel
from grinding.systems.arguments import number



class ForceLoop(LeafSystem):
    r"""Normal-force reference (eq. 14, corrected) and force loop (eq. 7, plus an
    optional integral term) of Mohy El Dine et al. (ROBIO 2017), Sec. II-B/II-C.

    .. pydrake_system::

        name: ForceLoop
        input_ports:
        - normal_force_measured
        - normal_force_reading
        - s_f
        - wall_seen
        - cop_offset
        - f_task
        output_ports:
        - f_cmd
        - f_d
        - t_impact
        - force_error_integral

    All forces are scalars along the wall normal (the force-controlled direction of
    the hybrid law, eq. 1), positive when the tool pushes into the wall.

    Inputs:

    - ``normal_force_measured`` (1, N): F_res, from the wrist force/torque sensor
      (compensated for the tool's weight and inertia upstream). NaN = no measurement.
    - ``normal_force_reading`` (1, N): the F/T sensor's own reading of it (-f_x of the tared
      wrench), for the ramp's lead only; NaN = a dropped sample.
    - ``s_f`` (1): S_f from the SelectionBlender.
    - ``wall_seen`` (1): 1 while the radars see the wall within reach (SelectionBlender).
    - ``cop_offset`` (1, m): the contact's centre of pressure, its distance from the disc
      centre (CentreOfPressure); NaN: not known.
    - ``f_task`` (1, N): the task's force at this point of the path (ForceSchedule), at most
      ``f_final``: F_d never exceeds it, after the ramp it follows it, and the integral
      counts the error from it (a constant ``f_final``: eq. 14 as below).

    Outputs:

    - ``f_cmd`` (1, N): F_cmd, for the hybrid law's S_f F_cmd term (eq. 1).
    - ``f_d`` (1, N): the force reference F_d(t) of eq. (14).
    - ``t_impact`` (1, s): the latched contact time, NaN until contact is established.
    - ``force_error_integral`` (1, N s): the anti-windup-clamped integral of
      F_d - F_res since contact (0 before).

    **Contact** (t_impact of eq. 14). The paper leaves the criterion open: we use
    *either*: t_impact is latched to the current time at the first periodic update at
    which ``s_f >= s_f_contact`` (the paper's "when S_f reaches 1"; with the smooth
    blender this is the radar saying the disc is at the wall) **or** the measured force
    ``>= force_threshold`` (the sensor saying so; this is what closes the loop in the
    direct-switching mode, where S_f only becomes 1 on a force threshold, and covers a
    radar that reads short of d_initial). Once latched it never resets.

    **Force reference** (eq. 14 with the corrected rate r_f = (F_final - F_0) / w, so
    the ramp ends exactly at F_final and does not jump at t_impact + w when F_0 != 0)::

        F_d = 0                                before contact (t_impact NaN, or t < t_impact)
        F_d = F_0 + r_f (t - t_impact)         for t_impact <= t <= t_impact + w
        F_d = F_final                          for t > t_impact + w

    with t the context time. At t = t_impact itself we take the ramp's value F_0 (eq. 14
    prints 0 there; the two agree for the paper's F_0 = 0). F_d is computed from the
    context time and the t_impact held in the state, never from a hard-coded time.

    **The ramp waits for the contact** (our addition): its reference never runs more than
    ``ramp_lead`` (N) ahead of the sensor's reading. Eq. (14) assumes the force follows a
    ramp of F_final / w; a disc that lands on its rim (a crest, a fillet, a dome's slope)
    does not: the rim's force rises only as the wrist lays the disc flat, and a ramp run
    by the clock alone leaves it tens of N behind while F_cmd (eq. 7) grows with the gap,
    drives the tool in at up to 10 mm/s and, once the disc lies flat, into a force peak.
    So at each update F_d at the next sample is eq. (14)'s but at most F_m + ramp_lead
    (F_m the reading; at least F_0): the ramp's clock stops (t in eq. 14 becomes t -
    ``ramp_lag``, in the state) until the force catches up, and F_cmd - F_res stays about
    (1 + K_PF) ramp_lead: the tool closes on the wall at a bounded speed (the force axis'
    damping K_Dn turns the push into a speed). A force that falls (the disc bouncing off its
    first touch, a rim unloading as the wrist lays the disc flat, a wall receding) takes F_d
    down with it, the push staying ramp_lead ahead. The gate reads the sensor, not F_res:
    F_d only ever rising, it would ratchet up on every upward swing of its input and stay
    there, and the estimate swings most where the ramp waits (a disc rocking on its rim
    moves the tcp as a penetration would: in the inside corner with realistic sensors,
    0.32 N rms from the true force against the reading's 0.10 N). Once the ramp has reached
    F_final it holds there (the band then is the integral's to keep). With ``ramp_lead`` =
    inf, eq. (14) as printed; a dropped reading gates on F_res, and with neither the clock
    runs.

    **The ramp waits while the disc bears on its rim** (our addition): while the contact's
    centre of pressure is more than ``rim_cop`` off the disc centre, F_d holds where it is
    (at F_0 when the touch has just latched the contact; the ramp's clock stops, as above),
    for at most w of held clock in all. A disc that
    lands on its rim (a residual tilt of a tenth of a degree is a rim landing on a stiff
    wall) is laid flat by the wrist's admittance under the rim's moment; when the face
    seats, the contact stiffens tenfold within a few ms and the force jumps by what the
    ramp asked meanwhile: held at the few N of the first touch, the jump stays small. A
    disc that cannot seat (bridging a crest) still gets its ramp after w.

    **Force law** (eq. 7, plus integral action)::

        F_cmd = F_d + K_PF (F_d - F_res) + K_IF * I,    I = integral of (F_d - F_res) dt

    K_IF = 0 (the default) is the paper's proportional law. The integral term is our
    addition (friction while sliding leaks into the normal axis and the
    proportional law leaves a steady error). I accumulates only once the ramp is over
    (t >= t_impact + w + ramp_lag: the ramp's tracking lag, ~2 N with K_PF = 0.8, stored in
    I came back as a 2.4 N overshoot at its end) and while the measured force is at least
    ``force_threshold`` (the tool is on the wall: no windup across a hole): at each such
    update, I <- clip(I + h (F_final - F_res(t_k)), -integral_limit, +integral_limit) with
    h = ``control_period_s`` (a backward rectangle rule); the clamp is the anti-windup.
    **The integral holds while the disc is not seated**: ``cop_offset`` above
    ``integral_cop_max`` (the disc bearing on part of its face: riding over a step, a hole
    under its rim). The force error then comes from the disc rocking as the wrist lays it
    flat, not from the steady leak the integral is there for, and an integral wound up
    against it comes back as a force peak once the face seats again (the disc pivoting over
    a 5 mm step: 10 N of integral, 7 N over F_final on landing).
    Before contact F_cmd = 0: in free space F_res = 0 and F_cmd = (1 + K_PF) F_d would
    drive the tool into the wall, which is why the ramp starts only at
    contact.

    **Losing the wall.** When the measured force stays below ``force_threshold`` for
    ``contact_loss_s`` in contact (a hole, a step down, the tool leaving the wall), the loop
    goes back to seeking at F_0 (the integral reset): it does not push F_final into
    nothing. While the radars see no wall in reach (``wall_seen`` = 0) and nothing
    touches, F_d = F_cmd = 0: the force axis only damps (the hybrid law), so the tool holds
    its distance and never drives blind.

    **Seeking the wall with F_0** (our reading of eq. 14's F_0). With ``f_0`` = 0 the
    ramp starts when S_f reaches ``s_f_contact`` (the paper). With ``f_0`` > 0, from
    that moment F_d = F_0 and F_cmd = (1 + K_PF) F_0, eq. (7) with F_res = 0, held until
    the contact is established: a gentle constant push that closes the last gap (the
    force-axis damping of the hybrid law turns it into a constant approach speed), and
    t_impact, where the ramp starts from F_0, is the moment the measured force reaches
    ``force_threshold``: contact as the F/T sensor sees it, not as the radars guess it.
    The push does not fall as the force rises towards the threshold: eq. (7)'s feedback
    would take K_PF F_res off it and, on a soft first contact (a disc touching a column
    along a line), slow the tool to half its speed before the threshold is reached.
    The seek start is latched only while the wall is in view (``wall_seen``) and dropped
    when it leaves the view before contact: the blender's blind hold sets S_f = 1 with
    ``wall_seen`` = 0, and a latch set then would push F_0 once the radars see the wall
    again still centimetres away.

    **Missing measurements.** A non-finite ``normal_force_measured`` (NaN, or +-inf)
    is treated as "no new measurement": it cannot latch contact, the integral is held
    (not updated), and the command drops the proportional feedback term,
    F_cmd = F_d + K_IF * I with the held I (exactly F_d for the paper's K_IF = 0). We
    keep the held integral in the command because it is memory of earlier
    measurements, and dropping it would make F_cmd jump by K_IF I on each missing
    sample. F_cmd is never NaN.

    ``f_cmd`` is direct-feedthrough from ``normal_force_measured`` only; ``s_f`` acts
    only through the periodic update (it sets the latch), so it has no direct
    feedthrough. The other outputs are discrete state: ``t_impact`` and
    ``force_error_integral`` as updated, ``f_d`` written by the update at t_k for the next
    sample t_k+1 (eq. 14 is known ahead), so no output depends on the context's time.

    Arguments: ``f_final`` >= 0 (N), ``ramp_duration_s`` = w > 0 (s), ``K_PF`` >= 0,
    ``f_0`` >= 0 (N), ``K_IF`` >= 0 (1/s), ``integral_limit`` > 0 (N s, may be inf
    for no clamp), ``s_f_contact`` in (0, 1], ``force_threshold`` > 0 (N),
    ``control_period_s`` > 0 (s), ``contact_loss_s`` > 0 (s), ``ramp_lead`` > 0 (N, may be
    inf: eq. 14's ramp by the clock alone), ``integral_cop_max`` > 0 (m, may be inf: the
    integral runs wherever the disc bears), ``rim_cop`` > 0 (m, may be inf: the ramp runs
    wherever the disc bears).
    """

    def __init__(
        self,
        f_final,
        ramp_duration_s,
        K_PF,
        f_0=0.0,
        K_IF=0.0,
        integral_limit=10.0,
        s_f_contact=0.99,
        force_threshold=5.0,
        control_period_s=1e-3,
        contact_loss_s=0.02,
        ramp_lead=math.inf,
        integral_cop_max=math.inf,
        rim_cop=math.inf,
    ):
        super().__init__()
        self._f_final = number(f_final, "f_final", minimum=0.0, unit="N")
        self._w = number(ramp_duration_s, "ramp_duration_s", above=0.0, unit="s")
        self._K_PF = number(K_PF, "K_PF", minimum=0.0)
        self._f_0 = number(f_0, "f_0", minimum=0.0, unit="N")
        self._K_IF = number(K_IF, "K_IF", minimum=0.0, unit="1/s")
        self._integral_limit = number(
            integral_limit, "integral_limit", above=0.0, allow_inf=True, unit="N s"
        )
        self._s_f_contact = number(s_f_contact, "s_f_contact", above=0.0, maximum=1.0)
        self._force_threshold = number(force_threshold, "force_threshold", above=0.0, unit="N")
        self._h = number(control_period_s, "control_period_s", above=0.0, unit="s")
        self._loss_s = number(contact_loss_s, "contact_loss_s", above=0.0, unit="s")
        self._lead = number(ramp_lead, "ramp_lead", above=0.0, allow_inf=True, unit="N")
        self._cop_max = number(integral_cop_max, "integral_cop_max", above=0.0,
                               allow_inf=True, unit="m")
        self._rim_cop = number(rim_cop, "rim_cop", above=0.0, allow_inf=True, unit="m")
        self._r_f = (self._f_final - self._f_0) / self._w  # corrected rate of eq. (14)
        self._constants = np.array([
            self._f_0, self._f_final, self._w, self._r_f, self._integral_limit,
            self._s_f_contact, self._force_threshold, self._h, self._loss_s, self._lead])

        self._force_port = self.DeclareVectorInputPort(name="normal_force_measured", size=1)
        self._reading_port = self.DeclareVectorInputPort(name="normal_force_reading", size=1)
        self._s_f_port = self.DeclareVectorInputPort(name="s_f", size=1)
        self._wall_seen_port = self.DeclareVectorInputPort(name="wall_seen", size=1)
        self._cop_port = self.DeclareVectorInputPort(name="cop_offset", size=1)
        self._f_task_port = self.DeclareVectorInputPort(name="f_task", size=1)

        # t_impact (s, NaN = not in contact); integral of F_d - F_res (N s);
        # [t_seek (s, NaN until S_f reaches s_f_contact), t_lost (s, when the measured force
        #  last fell below the threshold in contact, NaN: not), gone (1 while the radars see
        #  no wall in reach and nothing touches: hold, F_d = 0)]; F_d at the next sample (N);
        # ramp_lag (s): how long the ramp's clock has been held for the force to follow.
        self._t_impact_index = self.DeclareDiscreteState([math.nan])
        self._integral_index = self.DeclareDiscreteState(1)
        self._memo_index = self.DeclareDiscreteState([math.nan, math.nan, 0.0])
        self._f_d_index = self.DeclareDiscreteState(1)
        self._lag_index = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._h, offset_sec=0.0, update=self._update
        )
        self._f_cmd_port = self.DeclareVectorOutputPort(
            name="f_cmd", size=1, calc=self._calc_f_cmd,
            prerequisites_of_calc={self.xd_ticket(), self._force_port.ticket()})
        self.DeclareStateOutputPort("f_d", self._f_d_index)
        self.DeclareStateOutputPort("t_impact", self._t_impact_index)
        self.DeclareStateOutputPort("force_error_integral", self._integral_index)

    @property
    def r_f(self):
        """Force rate r_f = (F_final - F_0) / w of eq. (14), corrected (N/s)."""
        return self._r_f

    def force_reference(self, t, t_impact):
        """F_d(t) of eq. (14) (corrected) for a contact time ``t_impact`` (NaN = none)."""
        return _force_reference(t, t_impact, self._constants)

    def _update(self, context, discrete_state):
        state = discrete_state.get_mutable_value  # (the state as it is, written in place)
        memo = state(self._memo_index)
        force = self._force_port.Eval(context)[0]
        # The blender's outputs only where the law reads them (NaN: not read).
        touching = math.isfinite(force) and force >= self._force_threshold
        wall_seen = 1.0 if touching else self._wall_seen_port.Eval(context)[0]
        s_f = self._s_f_port.Eval(context)[0] if math.isnan(memo[0]) else math.nan
        # The centre of pressure, read in contact (NaN: not known): seated unless known to
        # be off centre, on the rim only when known to be beyond rim_cop.
        cop = self._cop_port.Eval(context)[0] if touching else math.nan
        seated = not cop > self._cop_max
        on_rim = cop > self._rim_cop
        # The ramp's gate: the sensor's reading (read only where the ramp has a lead).
        gate = force
        if math.isfinite(self._lead):
            reading = self._reading_port.Eval(context)[0]
            gate = reading if math.isfinite(reading) else force
        _step(context.get_time(), force, gate, wall_seen, s_f, seated, on_rim,
              self._f_task_port.Eval(context)[0], state(self._t_impact_index),
              state(self._integral_index), memo, state(self._f_d_index), state(self._lag_index),
              self._constants)

    def _calc_f_cmd(self, context, output):
        state = context.get_discrete_state()
        output.SetAtIndex(0, _f_cmd(
            state.get_value(self._memo_index), state.get_value(self._t_impact_index)[0],
            state.get_value(self._f_d_index),
            state.get_value(self._integral_index), self._force_port.Eval(context)[0],
            self._K_IF, self._K_PF))


@kernel
def _force_reference(t, t_impact, constants):
    """F_d(t) of eq. (14), corrected: from F_0 at t_impact to F_final over the ramp's
    duration w (constants: the class's, ``ForceLoop._constants``)."""
    f_0, f_final, w, r_f = constants[0], constants[1], constants[2], constants[3]
    if np.isnan(t_impact) or t < t_impact:
        return 0.0
    elapsed = t - t_impact
    if elapsed <= w:
        return f_0 + r_f * elapsed
    return f_final


@kernel
def _step(t, force, gate, wall_seen, s_f, seated, on_rim, f_task, t_impact, integral, memo,
          f_d, lag, constants):
    """The update at t (the class's docstring), in place: t_impact, the integral (held
    unless ``seated``), memo [t_seek, t_lost, gone], F_d at the next sample (at most
    ``gate`` + the ramp's lead, held while ``on_rim``, at most ``f_task``) and the ramp's
    lag. constants: [F_0, F_final, w, r_f, integral limit, s_f in contact, force threshold,
    h, contact loss time, ramp lead]."""
    f_0, w = constants[0], constants[2]
    target = min(constants[1], f_task)  # N: F_final here (the task's force, at most f_final)
    limit, s_f_contact, threshold = constants[4], constants[5], constants[6]
    h, loss_s = constants[7], constants[8]
    t_0, t_seek, t_lost = t_impact[0], memo[0], memo[1]
    touching = np.isfinite(force) and force >= threshold
    gone = not touching and wall_seen < 0.5
    if gone and np.isnan(t_0):
        # The wall out of the radars' view before contact (the blender's blind hold
        # gives S_f = 1 then): seek only once S_f, from the radars, puts it at the disc.
        t_seek = np.nan
    elif np.isnan(t_seek):
        if s_f >= s_f_contact or touching:
            t_seek = t
    if np.isnan(t_0):
        # With F_0 = 0 nothing would close the last gap: the ramp starts with S_f = 1
        # (the paper). With F_0 > 0 the tool seeks the wall at F_0 and the ramp starts
        # when the measured force shows contact. The integral starts from 0 here.
        if not np.isnan(t_seek) and not gone and (f_0 == 0.0 or touching):
            t_0, t_lost, lag[0] = t, np.nan, 0.0
    elif touching:
        t_lost = np.nan
        # Not the ramp's lag (it would overshoot at its end), not a disc off its seat.
        if seated and t - t_0 - lag[0] >= w:
            integral[0] = min(max(integral[0] + h * (target - force), -limit), limit)
    elif np.isnan(t_lost):
        t_lost = t  # the force fell away: a hole, a step, a sensor glitch
    elif t - t_lost >= loss_s:
        # Contact lost: seek again at F_0 rather than push with F_final into nothing
        # (the tool would lunge); the ramp restarts from F_0 at the next contact.
        t_0, t_lost, integral[0], lag[0] = np.nan, np.nan, 0.0, 0.0
    # The integral holds while nothing is measured or nothing resists (no windup).
    t_impact[0], memo[0], memo[1], memo[2] = t_0, t_seek, t_lost, 1.0 if gone else 0.0
    # F_d at the next sample time as Drake's periodic event computes it (offset 0).
    t_next = (np.round(t / h) + 1) * h
    if np.isnan(t_seek) or gone:
        f_d[0] = 0.0  # free space, or the wall is gone: no push, the axis holds (damped)
    elif np.isnan(t_0):
        f_d[0] = f_0  # seeking the wall
    else:
        f_d[0] = _paced_reference(t_next, t_0, gate, f_d[0], on_rim, f_task, lag, constants)


@kernel
def _paced_reference(t_next, t_0, gate, f_d_now, on_rim, f_task, lag, constants):
    """F_d at the next sample t_next: eq. (14) with its clock held by ``lag`` (s, in place),
    at most ``f_task``, at most ``gate`` + the ramp's lead (at least F_0) while the ramp
    runs, and held at ``f_d_now`` (at least F_0) while the disc bears ``on_rim`` (for at
    most w of lag in all)."""
    f_0, w, r_f, lead = constants[0], constants[2], constants[3], constants[9]
    f_next = min(_force_reference(t_next - lag[0], t_0, constants), f_task)
    ramping = t_next - t_0 - lag[0] <= w and r_f > 0.0
    if ramping and on_rim and lag[0] < w:
        f_held = max(f_d_now, f_0)  # the ramp's start, at the latch (F_d was 0 or F_0)
    elif ramping and np.isfinite(gate) and f_next > gate + lead:
        f_held = max(f_0, gate + lead)
    else:
        f_held = f_next
    if f_held < f_next:
        lag[0] = t_next - t_0 - (f_held - f_0) / r_f  # the ramp's time at f_held
        f_next = f_held
    return f_next


@kernel
def _f_cmd(memo, t_impact, f_d, integral, force, K_IF, K_PF):
    """F_cmd, eq. (7) with the integral: no force command in free space, the seek's
    (1 + K_PF) F_0 until contact."""
    if np.isnan(memo[0]) or memo[2] > 0.5:
        return 0.0
    if np.isnan(t_impact):
        return (1.0 + K_PF) * f_d[0]  # seeking: eq. (7) with F_res = 0
    f_cmd = f_d[0] + K_IF * integral[0]
    if np.isfinite(force):
        f_cmd += K_PF * (f_d[0] - force)  # eq. (7)
    return f_cmd


__all__ = ["ForceLoop"]
