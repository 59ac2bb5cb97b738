"""Force control loop and force reference (paper Fig. 2, green; eqs. 7 and 14)."""

import math

from pydrake.systems.framework import LeafSystem

from grinding.systems.arguments import number



class ForceLoop(LeafSystem):
    r"""Normal-force reference (eq. 14, corrected) and force loop (eq. 7, plus an
    optional integral term) of Mohy El Dine et al. (ROBIO 2017), Sec. II-B/II-C.

    .. pydrake_system::

        name: ForceLoop
        input_ports:
        - normal_force_measured
        - s_f
        - wall_seen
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
    - ``s_f`` (1): S_f from the SelectionBlender.
    - ``wall_seen`` (1): 1 while the radars see the wall within reach (SelectionBlender).

    Outputs:

    - ``f_cmd`` (1, N): F_cmd, for the hybrid law's S_f F_cmd term (eq. 1).
    - ``f_d`` (1, N): the force reference F_d(t) of eq. (14).
    - ``t_impact`` (1, s): the latched contact time, NaN until contact is established.
    - ``force_error_integral`` (1, N s): the anti-windup-clamped integral of
      F_d - F_res since contact (0 before), i.e. the rest of the discrete state.

    **Contact** (t_impact of eq. 14). DESIGN.md section 2 asks which criterion: we use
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

    **Force law** (eq. 7, plus integral action)::

        F_cmd = F_d + K_PF (F_d - F_res) + K_IF * I,    I = integral of (F_d - F_res) dt

    K_IF = 0 (the default) is the paper's proportional law. The integral term is our
    addition (DESIGN.md 4b: friction while sliding leaks into the normal axis and the
    proportional law leaves a steady error). I accumulates only once the ramp is over
    (t >= t_impact + w: the ramp's tracking lag, ~2 N with K_PF = 0.8, stored in I came back
    as a 2.4 N overshoot at its end) and while the measured force is at least
    ``force_threshold`` (the tool is on the wall: no windup across a hole): at each such
    update, I <- clip(I + h (F_final - F_res(t_k)), -integral_limit, +integral_limit) with
    h = ``control_period_s`` (a backward rectangle rule); the clamp is the anti-windup.
    Before contact F_cmd = 0: in free space F_res = 0 and F_cmd = (1 + K_PF) F_d would
    drive the tool into the wall (DESIGN.md 4b), which is why the ramp starts only at
    contact.

    **Losing the wall.** When the measured force stays below ``force_threshold`` for
    ``contact_loss_s`` in contact (a hole, a step down, the tool leaving the wall), the loop
    goes back to seeking at F_0 (the integral reset): it does not push F_final into
    nothing. While the radars see no wall in reach (``wall_seen`` = 0) and nothing
    touches, F_d = F_cmd = 0: the force axis only damps (the hybrid law), so the tool holds
    its distance and never drives blind.

    **Seeking the wall with F_0** (our reading of eq. 14's F_0). With ``f_0`` = 0 the
    ramp starts when S_f reaches ``s_f_contact`` (the paper). With ``f_0`` > 0, from
    that moment F_d = F_0, a gentle constant push that closes the last gap (the
    force-axis damping of the hybrid law turns it into a constant approach speed), and
    t_impact, where the ramp starts from F_0, is the moment the measured force reaches
    ``force_threshold``: contact as the F/T sensor sees it, not as the radars guess it.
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
    ``control_period_s`` > 0 (s).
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
        self._r_f = (self._f_final - self._f_0) / self._w  # corrected rate of eq. (14)

        self._force_port = self.DeclareVectorInputPort(name="normal_force_measured", size=1)
        self._s_f_port = self.DeclareVectorInputPort(name="s_f", size=1)
        self._wall_seen_port = self.DeclareVectorInputPort(name="wall_seen", size=1)

        # t_impact (s, NaN = not in contact); integral of F_d - F_res (N s);
        # [t_seek (s, NaN until S_f reaches s_f_contact), t_lost (s, when the measured force
        #  last fell below the threshold in contact, NaN: not), gone (1 while the radars see
        #  no wall in reach and nothing touches: hold, F_d = 0)]; F_d at the next sample (N).
        self._t_impact_index = self.DeclareDiscreteState([math.nan])
        self._integral_index = self.DeclareDiscreteState(1)
        self._memo_index = self.DeclareDiscreteState([math.nan, math.nan, 0.0])
        self._f_d_index = self.DeclareDiscreteState(1)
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
        if math.isnan(t_impact) or t < t_impact:
            return 0.0
        elapsed = t - t_impact
        if elapsed <= self._w:
            return self._f_0 + self._r_f * elapsed
        return self._f_final

    def _update(self, context, discrete_state):
        t = context.get_time()
        state = context.get_discrete_state
        t_impact = state(self._t_impact_index).GetAtIndex(0)
        integral = state(self._integral_index).GetAtIndex(0)
        t_seek, t_lost, _ = state(self._memo_index).get_value()
        force = self._force_port.Eval(context)[0]
        touching = math.isfinite(force) and force >= self._force_threshold
        gone = not touching and self._wall_seen_port.Eval(context)[0] < 0.5
        if gone and math.isnan(t_impact):
            # The wall out of the radars' view before contact (the blender's blind hold
            # gives S_f = 1 then): seek only once S_f, from the radars, puts it at the disc.
            t_seek = math.nan
        elif math.isnan(t_seek):
            if self._s_f_port.Eval(context)[0] >= self._s_f_contact or touching:
                t_seek = t
        if math.isnan(t_impact):
            # With F_0 = 0 nothing would close the last gap: the ramp starts with S_f = 1
            # (the paper). With F_0 > 0 the tool seeks the wall at F_0 and the ramp starts
            # when the measured force shows contact. The integral starts from 0 here.
            if not math.isnan(t_seek) and not gone and (self._f_0 == 0.0 or touching):
                t_impact, t_lost = t, math.nan
        elif touching:
            t_lost = math.nan
            if t - t_impact >= self._w:  # not the ramp's lag: it would overshoot at its end
                error = self._f_final - force
                integral = min(max(integral + self._h * error, -self._integral_limit),
                               self._integral_limit)
        elif math.isnan(t_lost):
            t_lost = t  # the force fell away: a hole, a step, a sensor glitch
        elif t - t_lost >= self._loss_s:
            # Contact lost: seek again at F_0 rather than push with F_final into nothing
            # (the tool would lunge); the ramp restarts from F_0 at the next contact.
            t_impact, t_lost, integral = math.nan, math.nan, 0.0
        # The integral holds while nothing is measured or nothing resists (no windup).
        set_value = discrete_state.set_value
        set_value(self._t_impact_index, [t_impact])
        set_value(self._integral_index, [integral])
        set_value(self._memo_index, [t_seek, t_lost, float(gone)])
        # F_d at the next sample time as Drake's periodic event computes it (offset 0).
        t_next = (round(t / self._h) + 1) * self._h
        set_value(self._f_d_index, [self._f_d(t_next, t_impact, t_seek, gone)])

    def _f_d(self, t, t_impact, t_seek, gone):
        if math.isnan(t_seek) or gone:
            return 0.0  # free space, or the wall is gone: no push, the axis holds (damped)
        if math.isnan(t_impact):
            return self._f_0  # seeking the wall
        return self.force_reference(t, t_impact)

    def _calc_f_cmd(self, context, output):
        state = context.get_discrete_state
        t_seek, _, gone = state(self._memo_index).get_value()
        if math.isnan(t_seek) or gone > 0.5:
            output.SetAtIndex(0, 0.0)  # no force command in free space (DESIGN 4b)
            return
        f_d = state(self._f_d_index).GetAtIndex(0)
        f_cmd = f_d + self._K_IF * state(self._integral_index).GetAtIndex(0)
        force = self._force_port.Eval(context)[0]
        if math.isfinite(force):
            f_cmd += self._K_PF * (f_d - force)  # eq. (7)
        output.SetAtIndex(0, f_cmd)


__all__ = ["ForceLoop"]
