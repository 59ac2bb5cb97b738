"""Safety layer on the joints: effort, position and velocity limits between the
controller's torques and the arm's actuation."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from grinding.compiled import kernel
from grinding.model import arm_terms
from grinding.model.arm_state import ArmState
from grinding.model.robot import joint_limits
from grinding.systems.arguments import number

_N = 6  # the arm's joints, base to flange


class JointLimitGuard(LeafSystem):
    r"""Passes the controller's joint torques to the actuators unless a joint nears a
    position limit, nears its velocity limit or is asked for more than its effort limit
    (the safety layer; not in the paper).

    .. pydrake_system::

        name: JointLimitGuard
        input_ports:
        - tau
        - arm_state
        output_ports:
        - tau
        - active

    - ``tau`` in (6, N m): the controller's torques, joints 1-6 (the hybrid law's and
      the wrist admittance's).
    - ``arm_state`` (abstract ``ArmState``): the model of the arm at the encoders' reading
      (``ArmModel``): q (rad), v (rad/s) and H(q), joints 1-6.
    - ``tau`` out (6, N m): to the plant's ``actuation``.
    - ``active`` (3): 1 while [a torque is clipped to its effort limit (or replaced, being
      non-finite), a joint is inside its position margin, a joint's speed is guarded].

    The output is direct feedthrough of both inputs and the system has no state: it acts
    on the encoder sample the actuators are about to use, without adding a sample of
    delay to the controller. Far from every limit it is the identity.

    **Per joint** i (limits from the controller's model ``plant``, or the narrower
    ``position_limits``), with m_i = 1 / (H(q)^-1)_ii the joint's effective inertia
    (kg m^2; the inertia it shows to its own torque with the other joints free, from
    the model at the measured q):

    1. A non-finite torque is replaced by 0. Without a finite encoder reading only this
       and step 4 apply.
    2. *Position.* Inside the margin d of a limit (penetration p = q - (q_upper - d) > 0,
       or (q_lower + d) - q > 0), the controller's torque towards the limit fades
       linearly to zero across the margin, times (1 - p / d)+, and a spring-damper pushes
       back: -(k_i p + c_i max(v_toward, 0)) with k_i = effort_i / d (the spring alone
       reaches the effort limit at the limit) and c_i = 2 sqrt(k_i m_i) (critically
       damped). So no torque drives the joint further once it is at the limit, a push at
       full effort is balanced half way into the margin, and the fade, not a switch,
       avoids chattering at the margin's edge. (A spring sized by the inertia instead,
       m_i omega^2, would hold the light wrist, m_4 = 0.019 kg m^2, with a few N m
       against its 120 N m actuator: a driven wrist joint would reach its stop.)
    3. *Velocity.* Above ``velocity_fraction`` f x v_max, damping
       -sign(v) (m_i / T_v)(|v| - f v_max) opposes the motion (the excess decays with time
       constant T_v = ``velocity_time_constant_s``). And at every speed the torque is kept
       in [m_i (-v_max - v) / h, m_i (v_max - v) / h], so that one control period h cannot
       carry the joint past +-v_max (beyond it, this brakes): the wrist joints are so light
       (m_4 = 0.019 kg m^2) that one period at full effort (120 N m) adds 6.2 rad/s, and a
       damper alone, acting after the fact, cannot hold their 4 rad/s. On joints 1-3 the
       bound is below the effort limit only within 0.05-0.2 rad/s of v_max.
    4. The sum is clipped to the actuator's effort limit.

    Gravity, external torques and the coupling to the other joints are not predicted
    (step 3's bound uses the joint's own inertia): a torque T from outside carries a joint
    up to h T / m_i past v_max (the grinding impacts: at 5 x nominal joint 4 stays below
    1.7 rad/s; at 20 x, 40 N m, it reached 5.6 rad/s). T_v = 10 ms keeps the damping
    stable when all joints damp at once: per period the excess speeds are multiplied by
    I - (h / T_v) H^-1 diag(m), and the eigenvalues of H^-1 diag(m) stay below 2.75 over
    the joint range (2000 random configurations), so by factors in [0.72, 1); a
    deadbeat T_v = h would give -1.75 and grow.

    Arguments: ``plant``, the controller's finalized model of the arm
    (``make_arm_model()``: its joint limits); ``position_margin`` d
    (rad, > 0, less than half of each joint's range); ``velocity_fraction`` in (0, 1);
    ``velocity_time_constant_s`` T_v (s, > 0); ``control_period_s`` h (s, > 0);
    ``position_limits`` (6 x 2, rad, within the model's; None = the model's).
    """

    def __init__(self, plant, position_margin=0.1, velocity_fraction=0.8,
                 velocity_time_constant_s=0.01, control_period_s=1e-3,
                 position_limits=None):
        super().__init__()
        arm = joint_limits(plant)
        lower, upper = arm["lower"], arm["upper"]
        if position_limits is not None:
            limits = np.asarray(position_limits, dtype=float)
            if (limits.shape != (_N, 2) or not np.all(limits[:, 0] < limits[:, 1])
                    or np.any(limits[:, 0] < lower) or np.any(limits[:, 1] > upper)):
                raise ValueError(
                    f"position_limits must be {_N} pairs [lower, upper] (rad), lower < upper, "
                    f"within the model's {np.c_[lower, upper].tolist()}; got {position_limits!r}")
            lower, upper = limits[:, 0], limits[:, 1]
        self._lower, self._upper = lower, upper
        self._v_max, self._effort = arm["velocity"], arm["effort"]
        half_range = float(np.min(upper - lower)) / 2
        self._d = number(position_margin, "position_margin", above=0.0, below=half_range,
                         unit="rad")
        self._k = self._effort / self._d  # N m/rad
        self._fraction = number(velocity_fraction, "velocity_fraction", above=0.0, below=1.0)
        self._T_v = number(velocity_time_constant_s, "velocity_time_constant_s", above=0.0,
                           unit="s")
        self._h = number(control_period_s, "control_period_s", above=0.0, unit="s")
        self._limits = np.array([lower + self._d, upper - self._d, self._k, self._v_max,
                                 self._fraction * self._v_max, np.full(_N, self._d)])

        self._tau_in = self.DeclareVectorInputPort(name="tau", size=_N)
        self._state = self.DeclareAbstractInputPort(
            "arm_state", AbstractValue.Make(ArmState(np.zeros(_N), np.zeros(_N))))
        # Each output computes the guard (a few microseconds in one compiled call) rather
        # than share a cache entry: only ``tau`` is read every period.
        inputs = {self._tau_in.ticket(), self._state.ticket()}
        self.DeclareVectorOutputPort(
            name="tau", size=_N, prerequisites_of_calc=inputs,
            calc=lambda c, out: self._guard(c, out.get_mutable_value(), np.empty(3)))
        self.DeclareVectorOutputPort(
            name="active", size=3, prerequisites_of_calc=inputs,
            calc=lambda c, out: self._guard(c, np.empty(_N), out.get_mutable_value()))

    @property
    def position_limits(self):
        """(6 x 2, rad): the [lower, upper] limits the guard keeps; a copy."""
        return np.c_[self._lower, self._upper]

    def _guard(self, context, tau, flags):
        """Writes the guarded torques (6, N m) into ``tau`` and the active flags into
        ``flags`` (3)."""
        arm = self._state.Eval(context)
        if arm.finite:
            _guard(self._tau_in.Eval(context), arm.terms, self._limits, self._effort,
                   self._T_v, self._h, tau, flags)
        else:  # no encoder reading: only the torques can be checked
            _check_effort(self._tau_in.Eval(context), self._effort, tau, flags)


@kernel
def _check_effort(tau, effort, out, flags):
    """Steps 1 and 4 alone: out = tau, finite or 0, clipped to effort; flags = [the effort
    flag (set where a torque was replaced), 0, 0]."""
    clipped = False
    for i in range(_N):
        t = tau[i] if np.isfinite(tau[i]) else 0.0
        clipped |= not np.isfinite(tau[i]) or abs(t) > effort[i]
        out[i] = min(max(t, -effort[i]), effort[i])
    flags[0], flags[1], flags[2] = 1.0 if clipped else 0.0, 0.0, 0.0


@kernel
def _guard(tau, a, limits, effort, T_v, h, out, flags):
    """Steps 1-4 of the class's docstring at the ArmState's ``terms`` a: out = the guarded
    tau, flags = [effort, position, velocity]. limits: rows [q_lower + d, q_upper - d, k,
    v_max, f v_max, d] per joint."""
    q, v, H = arm_terms.q(a), arm_terms.v(a), arm_terms.H(a)
    lower_inner, upper_inner, k, v_max, v_guarded, d = (limits[0], limits[1], limits[2],
                                                        limits[3], limits[4], limits[5])
    m = 1.0 / np.diag(np.linalg.inv(H))  # each joint's effective inertia (kg m^2)
    far = True
    for i in range(_N):
        low, high = m[i] * (-v_max[i] - v[i]) / h, m[i] * (v_max[i] - v[i]) / h
        far &= (q[i] - upper_inner[i] <= 0.0 and lower_inner[i] - q[i] <= 0.0
                and abs(v[i]) - v_guarded[i] <= 0.0 and low <= tau[i] <= high
                and abs(tau[i]) <= effort[i])  # (False for a NaN tau)
    if far:  # far from every limit: the identity
        out[:] = tau
        flags[:] = 0.0
        return
    near_any, guarded_any, clipped_any = False, False, False
    for i in range(_N):
        finite = np.isfinite(tau[i])
        t = tau[i] if finite else 0.0
        # Position: fade the push into the limit, spring-damper back out.
        p_up, p_low = q[i] - upper_inner[i], lower_inner[i] - q[i]
        s = 1.0 if p_up > p_low else -1.0
        p = max(max(p_up, p_low), 0.0)
        near = p > 0
        t = t - s * max(s * t, 0.0) * min(p / d[i], 1.0)
        t -= s * (k[i] * p + 2 * np.sqrt(k[i] * m[i]) * (max(s * v[i], 0.0) if near else 0.0))
        # Velocity: damping above the fraction, and no period that overshoots v_max.
        excess = abs(v[i]) - v_guarded[i]
        t -= np.sign(v[i]) * m[i] / T_v * max(excess, 0.0)
        low, high = m[i] * (-v_max[i] - v[i]) / h, m[i] * (v_max[i] - v[i]) / h
        capped = t < low or t > high
        t = min(max(t, low), high)
        near_any |= near
        guarded_any |= excess > 0 or capped
        clipped_any |= not finite or abs(t) > effort[i]
        out[i] = min(max(t, -effort[i]), effort[i])
    flags[0] = 1.0 if clipped_any else 0.0
    flags[1] = 1.0 if near_any else 0.0
    flags[2] = 1.0 if guarded_any else 0.0


__all__ = ["JointLimitGuard"]
