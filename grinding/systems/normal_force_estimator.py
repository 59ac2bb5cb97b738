"""The normal contact force from the F/T sensor and the tool's motion: a Kalman estimator with
the wall's contact stiffness estimated online (the force loop's F_res, eq. 7)."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from grinding.systems.arguments import number
from grinding.systems.arm_model import ArmState

NOMINAL_STIFFNESS = 2.0e5
"""N/m: the contact stiffness the controller's gains were derived for (README, "How the
gains follow from the model"): the prior of the stiffness estimate."""


def force_loop_gain(K_PF, L, rho):
    """The force loop's gain on a wall stiff enough that the force follows the command within
    the loop's delay (ForceLoop): K_PF times the estimator's largest gain from the true force
    to its estimate, max over frequency of |G|, G(z) = (L + (1 - L) rho (1 - 1/z)) /
    (1 - (1 - L) / z) for a correction gain L and a stiffness estimate rho times the wall's.
    |G| <= 1 at every frequency when rho <= 1 (the motion path never predicts more force
    than the wall gives): the gain is then K_PF. For rho > 1 the largest |G| is at the
    Nyquist rate, (L + 2 (1 - L) rho) / (2 - L)."""
    peak = max(1.0, (L + 2.0 * (1.0 - L) * rho) / (2.0 - L))
    return K_PF * peak


class NormalForceEstimator(LeafSystem):
    r"""The normal contact force F_res (N, positive pushing on the wall) and the contact
    stiffness k (N/m), from the F/T reading and the tool's motion along its axis.

    .. pydrake_system::

        name: NormalForceEstimator
        input_ports:
        - wrench
        - arm_state
        output_ports:
        - f_normal
        - stiffness

    **Ports.** ``wrench`` (6): the F/T reading [torque (N m); force (N)] at So in S, the tool's
    weight and inertia removed; the wall pushes along -x_S (the disc axis), so the reading's
    normal force is F_m = -f_x. NaN: a dropped sample. ``arm_state`` (abstract ``ArmState``):
    the model at the estimated joint state: the disc axis n = x_T and the tcp's velocity, so
    the tool's speed into the wall is v_n = n . v_WT (m/s). ``f_normal`` (1, N): the estimate,
    for the selection blender and the force loop; ``stiffness`` (1, N/m): the stiffness
    estimate k^. Never NaN.

    **Model.** Pressed on the wall, the force follows the penetration: over a period h the
    tool moves dx = h (v_n,k-1 + v_n,k) / 2 into the wall (trapezoid) and

        F_k = F_k-1 + k dx_k + w_F,      k_k = k_k-1 + w_k

    (an extended Kalman filter on x = (F, k), A = [[1, dx], [0, 1]], process noise
    Q = diag(q_F, q_k), q_F = (k^ h sigma_v)^2 from the speed reading's noise ``speed_std``,
    q_k = (``stiffness_drift`` h)^2 ... per period); measured F_m = F + v, R = ``force_std``^2.
    Out of contact (F^ below ``contact_force``) the force is not tied to the motion: the
    prediction holds F and the correction follows the sensor at once (q_F = R x 100). The
    correction is the Kalman update; an innovation beyond ``gate_sigmas`` standard
    deviations (a hole under the disc, an impact, the disc lifting off) restarts F from the
    reading (P_FF = R). k^ is kept in [k_0 / 100, 100 k_0]; the prediction uses the lower
    two-sigma bound k^ - 2 sigma_k, at least 0: the motion path does not predict more force
    than the wall gives (rho <= 1 below, with 97.7 % confidence).

    **Why the force loop stays stable** (``force_loop_gain``): the correction is a convex
    blend of the prediction and the reading (gain K_F in [0, 1]); the prediction's motion
    term is rho times the true force's change, rho = k_used / k. For a gain L the estimate
    answers the true force with G(z) = (L + (1 - L) rho (1 - 1/z)) / (1 - (1 - L)/z), whose
    modulus is at most 1 for rho <= 1, so the loop gain stays K_PF < 1 on any wall, as with
    the low-pass it replaces.

    The output at t_k is the correction with the reading at t_k (direct feedthrough from
    ``wrench`` and ``arm_state``); the update stores it. A dropped sample: the prediction
    alone. Ideal sensors (``force_std`` = 0): the reading passes through.

    Arguments: ``force_std`` (N, >= 0, the F/T's noise with its rounding, from the data
    sheet); ``speed_std`` (m/s, >= 0): the noise of the tool's speed from the encoders;
    ``contact_force`` (N, > 0); ``nominal_stiffness`` k_0 (N/m, > 0) and
    ``stiffness_std`` (N/m, > 0): the prior; ``stiffness_drift`` (N/m/s, >= 0);
    ``gate_sigmas`` (> 0); ``control_period_s`` h (s, > 0).
    """

    def __init__(self, force_std=0.0, speed_std=0.0, contact_force=1.0,
                 nominal_stiffness=NOMINAL_STIFFNESS, stiffness_std=NOMINAL_STIFFNESS,
                 stiffness_drift=1.0e5, gate_sigmas=6.0, control_period_s=1e-3):
        super().__init__()
        self._R = number(force_std, "force_std", minimum=0.0, unit="N")**2
        self._speed_std = number(speed_std, "speed_std", minimum=0.0, unit="m/s")
        self._contact = number(contact_force, "contact_force", above=0.0, unit="N")
        k0 = number(nominal_stiffness, "nominal_stiffness", above=0.0, unit="N/m")
        self._k_range = (k0 / 100.0, 100.0 * k0)
        k_std = number(stiffness_std, "stiffness_std", above=0.0, unit="N/m")
        self._h = h = number(control_period_s, "control_period_s", above=0.0, unit="s")
        self._q_k = (number(stiffness_drift, "stiffness_drift", minimum=0.0,
                            unit="N/m/s") * h)**2
        self._gate = number(gate_sigmas, "gate_sigmas", above=0.0)**2

        self._wrench_port = self.DeclareVectorInputPort(name="wrench", size=6)
        self._arm_port = self.DeclareAbstractInputPort(
            "arm_state", AbstractValue.Make(ArmState(np.zeros(6), np.zeros(6))))
        # [F, k, P_FF, P_Fk, P_kk, v_n of the last period]
        self._state = self.DeclareDiscreteState([0.0, k0, 0.0, 0.0, k_std**2, 0.0])
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=h, offset_sec=0.0,
                                                update=self._update)
        self._estimate = self.DeclareCacheEntry(
            description="[F, k, P_FF, P_Fk, P_kk, v_n]",
            value_producer=ValueProducer(allocate=AbstractValue.Make(BasicVector(6)).Clone,
                                         calc=self._calc),
            prerequisites_of_calc={self.xd_ticket(), self._wrench_port.ticket(),
                                   self._arm_port.ticket()})
        prerequisites = {self._estimate.ticket()}
        self.DeclareVectorOutputPort(
            name="f_normal", size=1, prerequisites_of_calc=prerequisites,
            calc=lambda context, output: output.SetAtIndex(
                0, self._estimate.Eval(context).GetAtIndex(0)))
        self.DeclareVectorOutputPort(
            name="stiffness", size=1, prerequisites_of_calc=prerequisites,
            calc=lambda context, output: output.SetAtIndex(
                0, self._estimate.Eval(context).GetAtIndex(1)))

    def _calc(self, context, value):
        F, k, P_FF, P_Fk, P_kk, v_last = context.get_discrete_state(self._state) \
            .get_value().tolist()
        arm = self._arm_port.Eval(context)
        v_n = float(arm.R_WT[:, 0] @ arm.v_WT) if arm.finite else v_last
        reading = -self._wrench_port.Eval(context)[3]
        if self._R == 0.0:  # ideal sensor: the reading is the force
            value.get_mutable_value().SetFromVector(
                [reading if math.isfinite(reading) else F, k, 0.0, 0.0, P_kk, v_n])
            return
        if F >= self._contact:
            dx = 0.5 * self._h * (v_last + v_n)
            k_used = max(k - 2.0 * math.sqrt(P_kk), 0.0)
            F += k_used * dx
            # P- = A P A^T + Q, A = [[1, dx], [0, 1]]
            P_FF += 2.0 * dx * P_Fk + dx * dx * P_kk + (k * self._h * self._speed_std)**2
            P_Fk += dx * P_kk
            P_kk += self._q_k
        else:
            P_FF += 100.0 * self._R
        if math.isfinite(reading):
            innovation, S = reading - F, P_FF + self._R
            if innovation * innovation > self._gate * S:
                F, P_FF, P_Fk = reading, self._R, 0.0  # the contact changed: restart F
            else:
                K_F, K_k = P_FF / S, P_Fk / S
                F += K_F * innovation
                k += K_k * innovation
                P_FF, P_Fk, P_kk = ((1.0 - K_F) * P_FF, (1.0 - K_F) * P_Fk,
                                    P_kk - K_k * P_Fk)
        k = min(max(k, self._k_range[0]), self._k_range[1])
        value.get_mutable_value().SetFromVector([F, k, P_FF, P_Fk, P_kk, v_n])

    def _update(self, context, discrete_state):
        discrete_state.set_value(self._state, self._estimate.Eval(context).value())


__all__ = ["NormalForceEstimator", "force_loop_gain", "NOMINAL_STIFFNESS"]
