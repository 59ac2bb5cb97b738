"""Selection blender: smooth position-to-force transition (paper Sec. II-C, eqs. 9-13)."""

import math

import numpy as np
from pydrake.systems.framework import LeafSystem

from grinding.compiled import kernel
from grinding.systems.arguments import number

_MODES = ("smooth", "direct")


class SelectionBlender(LeafSystem):
    r"""The force-direction element S_f = S(1,1) of the selection matrices and S_v = 1 - S_f.

    Mohy El Dine et al. (ROBIO 2017), Sec. II-C, eqs. (10)-(13) with the sign of k_a
    corrected (below), plus the paper's "direct switching" baseline (Figs. 11a, 12a).

    .. pydrake_system::

        name: SelectionBlender
        input_ports:
        - d_wall
        - normal_force_measured
        - radars_valid
        - blind_hold
        output_ports:
        - s_f
        - s_v
        - wall_seen
        - pause

    Inputs:

    - ``d_wall`` (1, m): D_wall = min of the four radar ranges (eq. 9, computed
      upstream), measured from the radars, which sit behind the disc face, to the wall
      along the tool axis. ``+inf`` or NaN means "no radar return".
    - ``normal_force_measured`` (1, N): normal contact force from the force/torque
      sensor, positive when the tool pushes on the wall. It sets the contact latch
      (below) in both modes.
    - ``radars_valid`` (1): 1 while the radars give the wall's plane (WallEstimator's
      ``valid``: at least three returns not on one line), else 0.
    - ``blind_hold`` (1): 1 where a blind approach holds (PlanClock's: on the path, not on
      the scan at stand-off, parallel to the wall, where a radar past an edge is no
      danger); read only while blind before contact; NaN holds.

    Outputs (dimensionless, in [0, 1]):

    - ``s_f``: S_f, weight of the force-controlled normal direction in eq. (1).
    - ``s_v``: S_v = 1 - S_f (eq. 11), weight of the position-controlled direction.

    **smooth** mode (eqs. 10, 12, 13 corrected). The printed eq. (12) gives k_a > 0,
    so S_f would grow with distance. We implement the reading the paper's text describes::

        S_f = clip(s_f0 * exp(k_a (D_wall - d_initial)), 0, 1),
        k_a = ln(s_f_final / s_f0) / (d_final - d_initial) < 0,

    so S_f = s_f0 at D_wall = d_initial (the range at contact, non-zero because the
    radars sit behind the disc), S_f = s_f_final at D_wall = d_final, and S_f decreases
    strictly between them. Below d_initial S_f keeps growing and is clipped at 1.
    In this mode S_f has direct feedthrough from ``d_wall`` (and ``radars_valid``, below).
    D_wall = +inf gives S_f = 0, and so does a NaN D_wall: a missing reading must never
    put NaN into the control law, and "no return" means "no wall in range".

    **direct** mode: S_f jumps from 0 to 1 the first time the measured normal force
    strictly exceeds ``force_threshold`` (N) and stays 1 afterwards, even if the force
    drops again (a latch in discrete state, sampled by a periodic discrete update every
    ``control_period_s``; ``s_f`` reads only the latch, so it has no direct feedthrough).
    A NaN force never sets the latch. ``d_wall`` is ignored.

    **After first contact** S_f stays 1 in both modes: the normal axis is then force
    controlled whatever the radars read, so a hole or a dusty radar cannot hand it back
    to a position target 2 cm inside the wall (the tool would lunge); the force loop
    decides what to push (``wall_seen`` = 0 and nothing touching: nothing). In smooth
    mode only, once nothing touches and the radars see the wall more than
    ``release_gap`` (m) beyond d_initial but within d_final (the tool is off a wall it
    sees: a step down), S_f returns to the smooth law, which brings the tool back to the
    wall as on the first approach.

    **Blind before contact** (both modes): until the first contact, while
    ``radars_valid`` is 0 (two radars or more without a return: the distance, if any, is
    that of one side of the disc, and the tool's tilt to the wall is unknown), the
    approach holds (where ``blind_hold`` asks it; elsewhere S_f keeps the smooth law at
    the returns left). ``pause`` = 1 stops the trajectory's clock (TrajectorySource), so the
    plan does not run on towards the wall, and in smooth mode S_f = 1 with ``wall_seen``
    = 0: the force loop then commands nothing and the normal axis only damps (the hybrid
    law's K_Dn term), so the tool stops where it is, ~v / K_Dn (0.7 mm at 0.1 m/s and
    150 1/s) further on. Without the hold S_f would fall to 0 with the returns (the
    smooth law at D_wall = +inf) and the position loop would drive the tool along the
    plan into the wall at the full 0.1 m/s (all four radars dark from 0.7 s on the
    paper's scenario: a 108 N impact at 0.90 s). When the plane is seen again S_f
    returns to the smooth law at the distance the tool stopped at and the plan resumes
    from where it paused.
    Once in contact the hold never applies: S_f is latched at 1 and the F/T sensor keeps
    the tool on the wall; OrientationCommand holds the orientation while blind.

    ``wall_seen`` (1): 1 while d_wall <= d_final (the wall is within the blending range)
    and the approach is not blind. ``pause`` (1): 1 while blind before contact, else 0.

    Arguments: ``d_initial`` (m), ``d_final`` (m) with d_final > d_initial >= 0;
    ``s_f_final`` and ``s_f0`` with 0 < s_f_final < s_f0 <= 1 (the paper uses
    s_f0 = 1 and a small s_f_final); ``mode`` "smooth" or "direct";
    ``force_threshold`` > 0 (N); ``control_period_s`` > 0 (s). All are validated in
    both modes.
    """

    def __init__(
        self,
        d_initial,
        d_final,
        s_f_final=0.01,
        s_f0=1.0,
        mode="smooth",
        force_threshold=5.0,
        control_period_s=1e-3,
        release_gap=0.002,
    ):
        super().__init__()
        d_initial = number(d_initial, "d_initial", minimum=0.0, unit="m")
        d_final = number(d_final, "d_final", unit="m")
        if not d_final > d_initial:
            raise ValueError(
                f"d_final must be greater than d_initial, got d_final={d_final}, "
                f"d_initial={d_initial}"
            )
        s_f0 = number(s_f0, "s_f0", above=0.0, maximum=1.0)
        s_f_final = number(s_f_final, "s_f_final", above=0.0, below=s_f0)
        if mode not in _MODES:
            raise ValueError(f"mode must be one of {_MODES}, got {mode!r}")
        force_threshold = number(force_threshold, "force_threshold", above=0.0, unit="N")
        control_period_s = number(control_period_s, "control_period_s", above=0.0, unit="s")

        self._d_initial = d_initial
        self._d_final = d_final
        self._s_f_final = s_f_final
        self._s_f0 = s_f0
        self._mode = mode
        self._force_threshold = force_threshold
        self._release_gap = number(release_gap, "release_gap", above=0.0, unit="m")
        self._k_a = math.log(s_f_final / s_f0) / (d_final - d_initial)  # corrected (12)
        self._log_s_f0 = math.log(s_f0)
        # The kernels' constants: [ln s_f0, k_a, d_initial, d_final, smooth (1/0)].
        self._constants = np.array([self._log_s_f0, self._k_a, d_initial, d_final,
                                    float(mode == "smooth")])

        self._d_wall_port = self.DeclareVectorInputPort(name="d_wall", size=1)
        self._force_port = self.DeclareVectorInputPort(name="normal_force_measured", size=1)
        self._valid_port = self.DeclareVectorInputPort(name="radars_valid", size=1)
        self._hold_port = self.DeclareVectorInputPort(name="blind_hold", size=1)

        # Latch: 0 until the force first exceeds the threshold, then 1 (both modes).
        self._latch_index = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=control_period_s, offset_sec=0.0, update=self._update_latch
        )
        blind = {self.xd_ticket(), self._valid_port.ticket()}
        prerequisites = {self.xd_ticket()}
        if mode == "smooth":
            prerequisites |= blind | {self._d_wall_port.ticket(), self._hold_port.ticket()}
        self._s_f_port = self.DeclareVectorOutputPort(
            name="s_f", size=1, prerequisites_of_calc=prerequisites,
            calc=lambda context, out: out.SetAtIndex(0, self._outputs(context, 0)))
        self._s_v_port = self.DeclareVectorOutputPort(  # eq. (11), from S_f's value
            name="s_v", size=1, prerequisites_of_calc=prerequisites,
            calc=lambda context, out: out.SetAtIndex(0, 1.0 - self._s_f_port.Eval(context)[0]))
        self._wall_seen_port = self.DeclareVectorOutputPort(
            name="wall_seen", size=1,
            calc=lambda context, out: out.SetAtIndex(0, self._outputs(context, 1)),
            prerequisites_of_calc=blind | {self._d_wall_port.ticket()})
        self._pause_port = self.DeclareVectorOutputPort(
            name="pause", size=1,
            calc=lambda context, out: out.SetAtIndex(0, self._outputs(context, 2)),
            prerequisites_of_calc=blind)

    @property
    def k_a(self):
        """Decay rate k_a = ln(s_f_final / s_f0) / (d_final - d_initial) (1/m, negative)."""
        return self._k_a

    @property
    def mode(self):
        """``"smooth"`` or ``"direct"``."""
        return self._mode

    def smooth_s_f(self, d_wall):
        """S_f of the smooth law (corrected eqs. 10-13) for a range ``d_wall`` (m).

        A pure function: +inf and NaN give 0, ranges below d_initial are clipped to 1.
        """
        return _smooth_s_f(float(d_wall), self._constants)

    def _update_latch(self, context, discrete_state):
        latched = discrete_state.get_mutable_value(self._latch_index)
        force = self._force_port.Eval(context)[0]
        if latched[0] < 0.5 and force > self._force_threshold:  # False for NaN
            latched[0] = 1.0
        elif latched[0] > 0.5 and self._mode == "smooth" and not force > self._force_threshold:
            d_wall = self._d_wall_port.Eval(context)[0]
            if self._d_initial + self._release_gap < d_wall <= self._d_final:
                # Off the wall (a step down) with the wall in view: approach it again
                # along the smooth law. A wall out of view (a hole, the edge) keeps S_f.
                latched[0] = 0.0

    def _outputs(self, context, part):
        """(S_f, wall_seen, pause)[part] from the latch, the radars' validity and the range,
        each read only where it matters: the valid flag before the first contact, the range
        for wall_seen and for S_f in smooth mode."""
        latched = context.get_discrete_state(self._latch_index).get_value()[0]
        valid = self._valid_port.Eval(context)[0] if latched < 0.5 else 1.0
        ranged = part == 1 or (part == 0 and self._mode == "smooth")
        d_wall = self._d_wall_port.Eval(context)[0] if ranged else math.inf
        hold = (self._hold_port.Eval(context)[0]
                if part == 0 and ranged and not valid >= 0.5 else 1.0)
        return _outputs(latched, valid, d_wall, hold, self._constants)[part]


@kernel
def _smooth_s_f(d_wall, constants):
    """S_f of the smooth law: ln S_f = ln s_f0 + k_a (d - d_initial), evaluated in log space
    so that very short (even negative) ranges cannot overflow exp(); 0 for NaN."""
    if np.isnan(d_wall):
        return 0.0  # no radar return
    exponent = constants[0] + constants[1] * (d_wall - constants[2])
    if exponent >= 0.0:
        return 1.0
    return np.exp(exponent)  # exp(-inf) = 0 for d_wall = +inf


@kernel
def _outputs(latched, valid, d_wall, hold, constants):
    """(S_f, wall_seen, pause): blind (before the first contact, the radars' plane not
    valid) pauses the path and, where ``hold`` (not < 0.5: NaN holds), holds S_f = 1 (the
    force loop only damps the normal axis)."""
    blind = latched < 0.5 and not valid >= 0.5  # (NaN: blind)
    seen = 1.0 if d_wall <= constants[3] and not blind else 0.0
    if constants[4] == 0.0:  # direct switching
        s_f = latched
    elif blind and not hold < 0.5:
        s_f = 1.0
    else:
        s_f = max(latched, _smooth_s_f(d_wall, constants))
    return s_f, seen, 1.0 if blind else 0.0


__all__ = ["SelectionBlender"]
