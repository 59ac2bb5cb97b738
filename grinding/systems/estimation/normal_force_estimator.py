"""The normal contact force from the F/T sensor and the tool's motion into the wall: a Kalman
estimator with the contact's stiffness estimated online (the force loop's F_res, eq. 7)."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from grinding.model.arm_state import ArmState
from grinding.model.estimation import SECANT_FORCE, model_noise
from grinding.scenario import Controller
from grinding.systems.arguments import number

class NormalForceEstimator(LeafSystem):
    r"""The normal contact force F_res (N, positive pushing on the wall) and the contact's
    stiffness k (N/m), from the F/T reading and the tool's motion into the wall.

    .. pydrake_system::

        name: NormalForceEstimator
        input_ports:
        - wrench
        - normal
        - arm_state
        output_ports:
        - f_normal
        - stiffness

    **Ports.** ``wrench`` (6): the F/T reading [torque (N m); force (N)] at So in S, the tool's
    weight and inertia removed; the wall pushes along -x_S (the disc axis), the reading's
    normal force is F_m = -f_x; NaN: a dropped sample. ``normal`` (3): the wall's unit inward
    normal n at the tool, in W (the wall estimator's); non-finite: the disc axis x_T.
    ``arm_state`` (abstract ``ArmState``): the model at the
    estimated joint state (R_WT, v_WT). ``f_normal`` (1, N): the estimate, for the selection
    blender and the force loop; ``stiffness`` (1, N/m): k^ (state: as of the last period).
    Never NaN.

    **Model.** Pressed on the wall the force follows the penetration: over a period h the tool
    moves dx = h (v_n,k-1 + v_n,k) / 2 into the wall, v_n = n . v_WT (the wall's normal, so
    that sliding along a tilted or curved wall is no penetration), and

        F_k- = F_k-1 + k^ dx,      P- = P + (k^ h sigma_v)^2

    plus ``model_noise`` (the force changes the motion does not predict: with exact motion the
    gain is ``min_gain``, the low-pass's it replaces), with sigma_v = ``speed_std`` the speed
    reading's noise; then the Kalman correction with the reading, R = ``force_std``^2:
    K = P- / (P- + R), F = F- + K (F_m - F-), P = (1 - K) P-.
    Below ``contact_force`` the force is not tied to the motion: F- = F, P- = P + 100 R (the
    estimate follows the sensor at once, so the touch is seen without lag). An innovation
    beyond ``gate_sigmas`` standard deviations (a hole under the disc, an impact, the disc
    lifting off) restarts F at the reading (P = R).

    **Stiffness**, online, from secants: the estimate F and the tcp's position p_WT are kept at
    a reference point; in contact, once F has moved ``secant_force`` from it, the secant
    k_s = (F - F_ref) / (n . (p_WT - p_ref)) (when the tool moved the same way) updates
    k^ <- k^ + (k_s - k^) / 2, within [k_0 / 100, 100 k_0], and the reference moves there.
    Positions, not the integrated speed, over a secant: their error does not grow with its
    length (the encoders' count), where the speed's would; per period the speed is the better
    (h sigma_v against a count). In steady grinding the force hardly changes, so k^ holds (a
    per-period regression would drift towards zero with the speed's noise); the force ramp of
    eq. (14) and every push change it. Out of contact the reference follows the estimate.

    The commanded force acts on the estimate through the motion it causes, which the encoders
    measure every period (the hybrid law's normal axis, eq. 1, is the arm's model driven by
    F_cmd: modelling it again here would predict what is measured anyway).

    **Why the force loop stays stable** (``force_loop_gain``): the correction blends the
    prediction and the reading (K in [0, 1]); the prediction's motion term is rho times the
    true force's change, rho = k^ / k. The estimate answers the true force with G(z) = (L +
    (1 - L) rho (1 - 1/z)) / (1 - (1 - L)/z), |G| <= 1 for rho <= 1: the loop gain stays
    K_PF < 1 on any wall, as with the low-pass it replaces; a stiffness overestimated by rho
    keeps it below 1 while K_PF (L + 2 (1 - L) rho) / (2 - L) < 1 (the scenario's check). On
    a stiffer wall L grows with k^ (the motion predicts less well than the sensor reads), so
    the estimate leans on the reading and the margin grows.

    The output at t_k is the correction with the reading at t_k (direct feedthrough from
    ``wrench``, ``normal`` and ``arm_state``); the update stores it. A dropped sample: the
    prediction alone. An ideal sensor (``force_std`` = 0): the reading is the estimate.

    Arguments: ``force_std`` (N, >= 0: the F/T's noise with its rounding, from its data sheet);
    ``speed_std`` (m/s, >= 0: the noise of the tool's speed from the encoders);
    ``min_gain`` (in [0, 1): the correction's gain with exact motion, the F/T low-pass's step
    1 - exp(-2 pi f_c h)); ``contact_force`` (N, > 0); ``nominal_stiffness`` k_0 (N/m, > 0:
    the wall the gains were designed for, ``controller.design_contact_stiffness``);
    ``secant_force`` (N, > 0); ``gate_sigmas`` (> 0); ``control_period_s`` h (s, > 0).
    """

    def __init__(self, force_std=0.0, speed_std=0.0, min_gain=0.0, contact_force=1.0,
                 nominal_stiffness=Controller.design_contact_stiffness,
                 secant_force=SECANT_FORCE, gate_sigmas=6.0, control_period_s=1e-3):
        super().__init__()
        self._R = number(force_std, "force_std", minimum=0.0, unit="N")**2
        self._speed_std = number(speed_std, "speed_std", minimum=0.0, unit="m/s")
        self._q_model = model_noise(math.sqrt(self._R),
                                    number(min_gain, "min_gain", minimum=0.0, below=1.0))
        self._contact = number(contact_force, "contact_force", above=0.0, unit="N")
        k0 = number(nominal_stiffness, "nominal_stiffness", above=0.0, unit="N/m")
        self._k_range = (k0 / 100.0, 100.0 * k0)
        self._secant = number(secant_force, "secant_force", above=0.0, unit="N")
        self._gate = number(gate_sigmas, "gate_sigmas", above=0.0)**2
        self._h = h = number(control_period_s, "control_period_s", above=0.0, unit="s")

        self._wrench_port = self.DeclareVectorInputPort(name="wrench", size=6)
        self._normal_port = self.DeclareVectorInputPort(name="normal", size=3)
        self._arm_port = self.DeclareAbstractInputPort(
            "arm_state", AbstractValue.Make(ArmState(np.zeros(6), np.zeros(6))))
        # [F, P, k, v_n of the last period, F_ref, p_ref (3)]; k again, for its output
        self._state = self.DeclareDiscreteState([0.0, 0.0, k0, 0.0, 0.0, 0.0, 0.0, 0.0])
        self._k_index = self.DeclareDiscreteState([k0])
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=h, offset_sec=0.0,
                                                update=self._update)
        self._estimate = self.DeclareCacheEntry(
            description="the estimator's state after this period's reading",
            value_producer=ValueProducer(allocate=AbstractValue.Make(BasicVector(8)).Clone,
                                         calc=self._calc),
            prerequisites_of_calc={self.xd_ticket(), self._wrench_port.ticket(),
                                   self._normal_port.ticket(), self._arm_port.ticket()})
        self.DeclareVectorOutputPort(
            name="f_normal", size=1, prerequisites_of_calc={self._estimate.ticket()},
            calc=lambda context, output: output.SetAtIndex(
                0, self._estimate.Eval(context).GetAtIndex(0)))
        self.DeclareStateOutputPort("stiffness", self._k_index)  # slow: a period old

    def _calc(self, context, value):
        state = context.get_discrete_state(self._state).get_value()
        F, P, k, v_last, F_ref = state[:5].tolist()
        p_ref = state[5:8]
        reading = -float(self._wrench_port.Eval(context)[3])
        arm = self._arm_port.Eval(context)
        n, v_n, p = None, v_last, p_ref
        if arm.finite:
            n = self._normal_port.Eval(context)
            if not all(map(math.isfinite, n.tolist())):
                n = arm.R_WT[:, 0]
            v_n, p = float(n @ arm.v_WT), arm.p_WT
        if self._R == 0.0:  # an ideal sensor: the reading is the force
            F = reading if math.isfinite(reading) else F
        else:
            if F >= self._contact:
                F += k * 0.5 * self._h * (v_last + v_n)
                P += (k * self._h * self._speed_std)**2 + self._q_model
            else:
                P += 100.0 * self._R
            if math.isfinite(reading):
                innovation, S = reading - F, P + self._R
                if innovation * innovation > self._gate * S:
                    F, P = reading, self._R  # the contact changed: restart at the reading
                else:
                    gain = P / S
                    F += gain * innovation
                    P *= 1.0 - gain
        if F < self._contact or n is None:
            F_ref, p_ref = F, p
        elif abs(F - F_ref) >= self._secant:
            dx = float(n @ (p - p_ref))
            if (F - F_ref) * dx > 0.0:
                k = min(max(k + 0.5 * ((F - F_ref) / dx - k), self._k_range[0]),
                        self._k_range[1])
            F_ref, p_ref = F, p
        value.get_mutable_value().SetFromVector([F, P, k, v_n, F_ref, *p_ref])

    def _update(self, context, discrete_state):
        estimate = self._estimate.Eval(context).value()
        discrete_state.set_value(self._state, estimate)
        discrete_state.set_value(self._k_index, estimate[2:3])


__all__ = ["NormalForceEstimator"]
