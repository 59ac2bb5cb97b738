"""The fault matrix's requirements and how a run is judged against them (``evaluate``).

A run of a fault of the matrix (``grinding.analysis.faults``) is judged against
``REQUIREMENTS``, the same for every fault:
- ``completed``: the run reaches its end without a solver failure (else nothing below is
  shown).
- ``force_limit``: after the impact window (``grinding.analysis.metrics.IMPACT_WINDOW_S`` from the
  first contact) the true normal force never exceeds ``safety.force_limit_factor`` x
  F_final (1.5 x 90 = 135 N): the scenario's safety limit (``Scenario.safety``).
- ``finite_actuation``: every actuation sample is finite: a NaN or inf torque sent to a
  drive is undefined behaviour.
- ``force_recovery``: the force error |F - F_d| (F the true normal force, F_d the force
  loop's reference as it holds it) below ``RECOVERY_BAND_N`` = 5 N no later than
  ``RECOVERY_DEADLINE_S`` = 1.0 s after the fault ends, and below it from then to the end
  of the run (fault-free the paper holds 2 N, Fig. 12b). A run lasts at least
  ``HOLD_S`` past that deadline, or the requirement is not shown (and fails).
- ``position_along_wall``: the tool's position error in the plane normal to the disc axis
  (the position-controlled directions, |(I - x_T x_T^T)(r_d - p_tcp)|) at most
  ``POSITION_ERROR_MAX_M`` = 10 mm from the first contact to the end (twice the
  5 mm the paper shows in contact without faults, Fig. 8).
- ``joint_limits``: no joint past its position limit (the arm's, or the narrower
  ``safety.joint_position_limits``) or its velocity limit, and no actuator at its effort
  limit (urdf/grinding_arm.urdf, as ``grinding.analysis.metrics.limits`` reports them).

When a fault ends (``fault_window``), by its nature: a sensor fault at the end of its window
``[faults.start_s, faults.start_s + faults.duration_s)``; a wall feature is a place, met
once: its onset and end are the first sample at which the disc, in contact, overlaps it
(the hole's square, or the part of the wall past ``feature_y`` for a step, the edge and the
stiffer patch), and from then on the disc runs on the changed wall, where the force must be
held as anywhere; a fault acting over the whole run (``faults.impact_factor``, and "none")
has no end, and the force error must stay in the band from the end of the impact window, as
the force limit.

Every fault to ride through must also meet
``no_safe_stop``: the supervisor (``grinding.systems.safety.supervisor``) does not trip.

**Sustained faults** (``Fault.safe_stop``, the cause the supervisor must name) are the
opposite by nature: the F/T sensor non-finite or frozen, the encoders frozen, the radars dark
in contact, from ``SUSTAINED_ONSET_S`` to the end. Their requirement is reaching the safe
state, ``SAFE_STOP_REQUIREMENTS``, each from the scenario's ``safety.supervisor``:

- ``completed`` as above: the safe state is not a crash, the run goes on to its end in it;
- ``safe_stop``: the supervisor trips, with the fault's cause, no later than the onset plus
  the cause's detection time (``ft_timeout_s``; ``ft_frozen_samples`` or
  ``encoder_frozen_samples`` control periods; radars: ``radars_dark_diameters`` disc
  diameters at ``task.v_max``) plus two control periods (the sensor's faulty sample reaches
  the controller at the next one, and the supervisor sees the step before);
- ``force_released``: the true normal force below ``controller.contact_force_threshold``
  (what the controller takes for no contact) no later than the trip plus
  f_trip / ``release_rate`` (the ramp from the highest command the ForceLimiter lets
  through, f_trip = (force_limit_factor - force_margin_factor) x F_final) plus
  ``RELEASE_LAG_S``, and from then to the end;
- ``force_limit``, ``finite_actuation``, ``joint_limits`` as above;
- ``backed_off``: once the back-off has ended (the supervisor's command hands the normal
  axis back to position control, plus the back-off's duration), the disc face's distance
  from the wall, along the wall's normal, within ``HELD_TOLERANCE_M`` of ``backoff``, to the
  end; on an encoder trip (the controller cannot move an arm it cannot see: the drives stop
  it, ``grinding.diagram.add_drive_stop``) the tool within ``HELD_TOLERANCE_M`` of where it
  was at the trip instead, from ``RELEASE_LAG_S`` after it;
- ``held``: over the same window the tool's true speed below ``HELD_SPEED_MPS``. A run
  lasts at least ``HOLD_S`` into that window, or neither is shown (and both fail).
"""

import dataclasses as dc
import math

import numpy as np

from grinding.analysis.metrics import (IMPACT_WINDOW_S, contact_signal, force_error,
                                       tangential)
from grinding.model.operating_point import OperatingPoint
from grinding.model.robot import TCP_FRAME, arm_joints
from grinding.plant.wall import X_W_surface, inward_normal_W
from grinding.scenario import Faults
from grinding.systems.safety.supervisor import backoff_duration, safe_state_s

RECOVERY_BAND_N = 5.0
"""N: the force error band a run must return to, and stay in."""
RECOVERY_DEADLINE_S = 1.0
"""s: how long after a fault ends the force error may stay out of the band."""
HOLD_S = 0.5
"""s: how long a run goes on past the recovery deadline, to show the error stays in the
band: about five time constants of the force loop's slowest pole (its integral,
K_IF / (1 + K_PF) = 20 / 1.8 = 11 1/s, tau = 0.09 s)."""
POSITION_ERROR_MAX_M = 0.010
"""m: the largest position error along the wall from the first contact on."""
REQUIREMENTS = {
    "completed": "the run reaches its end without a solver failure",
    "force_limit": "true normal force <= safety.force_limit_factor x F_final after the "
                   "impact window (the scenario's safety limit)",
    "finite_actuation": "no non-finite torque reaches the actuators",
    "force_recovery": f"|F - F_d| < {RECOVERY_BAND_N:g} N no later than "
                      f"{RECOVERY_DEADLINE_S:g} s after the fault ends, to the end of the run",
    "position_along_wall": f"position error along the wall <= {1e3 * POSITION_ERROR_MAX_M:g} "
                           "mm from the first contact on",
    "joint_limits": "no joint position, velocity or effort limit reached",
    "no_safe_stop": "the supervisor does not trip (the fault is one to ride through)",
}
"""Requirement key: what it asks (the module docstring says where each comes from)."""
RELEASE_LAG_S = 0.1
"""s: what the true force may lag the released command: five times the 20 ms time constant
of the pressed disc relaxing against the normal damping, Lambda K_Dn / k = 26 kg x 150 1/s
/ 2.0e5 N/m (the contact's stiffness: contact.pressure_stiffness x pi x 0.09^2)."""
HELD_TOLERANCE_M = 1e-3
"""m: how far a held tool may be from where the safe state puts it: the 1 mm a held tool
may coast (``bridge.hold_time_constant_s``: 0.1 m/s x 10 ms)."""
HELD_SPEED_MPS = 1e-3
"""m/s: the most a held tool may move: 1 % of the task's feed (0.1 m/s)."""
SAFE_STOP_REQUIREMENTS = {
    "completed": REQUIREMENTS["completed"] + " (in the safe state)",
    "safe_stop": "the supervisor trips with the fault's cause no later than the onset plus "
                 "its detection time (safety.supervisor) plus two control periods",
    "force_released": "true normal force below controller.contact_force_threshold no later "
                      f"than the trip plus f_trip / release_rate plus {RELEASE_LAG_S:g} s, "
                      "to the end",
    "force_limit": REQUIREMENTS["force_limit"],
    "finite_actuation": REQUIREMENTS["finite_actuation"],
    "backed_off": f"from the back-off's end, the disc face within {1e3 * HELD_TOLERANCE_M:g} mm "
                  "of safety.supervisor.backoff from the wall along its normal (encoder "
                  "trips: of where the tool was at the trip)",
    "held": f"from the back-off's end, the tool slower than {1e3 * HELD_SPEED_MPS:g} mm/s",
    "joint_limits": REQUIREMENTS["joint_limits"],
}
"""The requirements of a sustained fault (``Fault.safe_stop``): reaching the safe state."""

def detection_s(op: OperatingPoint, cause: str) -> float:
    """s: how long the supervisor takes to see ``cause`` at the operating point ``op`` (see
    the module docstring's ``safe_stop``), without the two control periods."""
    s = op.scenario
    v, h = s.safety.supervisor, s.controller.control_period
    channel = s.faults.ft_frozen_components and not s.faults.ft_frozen  # one component
    ft_frozen = v.ft_channel_frozen_samples if channel else v.ft_frozen_samples
    return {"ft_nonfinite": v.ft_timeout_s, "ft_frozen": ft_frozen * h,
            "encoders_nonfinite": v.encoder_frozen_samples * h,
            "encoders_frozen": v.encoder_frozen_samples * h,
            "radars_dark": op.radars_dark_s}[cause]


def _sensor_faults(f: Faults) -> bool:
    """Whether ``f`` injects a sensor fault (anything but the window and impact_factor)."""
    return dc.replace(f, start_s=Faults.start_s, duration_s=Faults.duration_s,
                      impact_factor=Faults.impact_factor) != Faults()


def _overlaps_feature(op: OperatingPoint, p_tcp: np.ndarray) -> np.ndarray:
    """Per sample: whether the disc face (centre ``p_tcp``, m in W) overlaps the wall
    feature: the hole's square, or the part past ``feature_y`` of a step, edge or patch."""
    wall, R = op.scenario.wall, op.disc_radius
    X_WS = X_W_surface(wall)
    y, z = ((p_tcp - X_WS.translation()) @ X_WS.rotation().matrix()[:, 1:3]).T
    if wall.feature != "hole":
        return y + R > wall.feature_y
    h = wall.hole_size / 2  # distance from the disc centre to the square, against R
    dy = np.maximum(np.abs(y - wall.feature_y) - h, 0.0)
    dz = np.maximum(np.abs(z) - h, 0.0)
    return np.hypot(dy, dz) < R


def fault_window(run, t_contact: float) -> tuple:
    """(onset, end), s, of the fault of ``run``'s scenario (see the module docstring): a
    sensor fault's window; a wall feature's first sample in contact overlapping it (inf if
    none), as onset and end; else (0, None): the fault lasts the whole run."""
    scenario = run.scenario
    if scenario.wall.feature != "none":
        in_contact = contact_signal(run, "in_contact") > 0.5
        met = (run.t >= t_contact) & in_contact \
            & _overlaps_feature(run.op, run.logs["p_tcp"])
        onset = float(run.t[np.argmax(met)]) if met.any() else math.inf
        return onset, onset
    f = scenario.faults
    if _sensor_faults(f):
        return f.start_s, f.start_s + f.duration_s
    return 0.0, None


def _finite_max(x) -> float:
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    return float(np.max(x)) if x.size else math.nan


def _back_in_band(t, error, since: float):
    """s: the first time from which ``error`` stays below the band to the end, looking at
    samples from ``since`` on (``since`` itself if none is out); None if it never does."""
    outside = np.flatnonzero((t >= since) & ~(error < RECOVERY_BAND_N))  # NaN is outside
    if outside.size == 0:
        return float(since)
    return float(t[outside[-1] + 1]) if outside[-1] + 1 < len(t) else None


def _verdict(fault, met: dict, run) -> dict:
    """A row's head: the requirements ``met`` (name -> bool) and which failed."""
    failed = [key for key, ok in met.items() if not ok]
    return {
        "fault": fault.name,
        "meets_requirements": not failed,
        "failed": failed,
        "requirements": met,
        "failure": run.failure,
    }


def evaluate(fault, run, metrics: dict) -> dict:
    """One row of the matrix from a run of ``fault`` and its metrics: the measured values
    against each of ``REQUIREMENTS``, which failed and the documented cause, and the
    regression snapshot (see the module docstring)."""
    t = run.t
    f_n = contact_signal(run, "f_normal")
    error = np.abs(force_error(run))
    limits = metrics["limits"]
    t_contact = metrics["t_contact_s"]
    completed = run.failure is None and len(t) > 0
    t_last = float(t[-1]) if len(t) else 0.0

    onset, end = fault_window(run, t_contact)
    if end is None:  # the whole run: from the end of the impact window, as the force limit
        since = deadline = t_contact + IMPACT_WINDOW_S
    else:
        since, deadline = end, end + RECOVERY_DEADLINE_S
    back = _back_in_band(t, error, since) if math.isfinite(since) else None
    shown = t_last >= deadline + HOLD_S - 1e-9

    along = np.linalg.norm(tangential(run.logs["r_d"] - run.logs["p_tcp"],
                                      run.logs["x_tool"]), axis=1)
    along_max = _finite_max(along[t >= t_contact])
    joints = [name for name in ("position", "velocity", "torque")
              if limits[f"joint_{name}_limit_tripped"]]
    nonfinite = int(np.count_nonzero(~np.isfinite(run.logs["actuation"]).all(axis=1)))
    stop = metrics["safe_stop"]
    if fault.safe_stop:
        return _safe_state_row(fault, run, metrics, completed, nonfinite, joints)
    met = {
        "completed": completed,
        "force_limit": not limits["normal_force_limit_tripped"],
        "finite_actuation": nonfinite == 0,
        "force_recovery": completed and shown and back is not None and back <= deadline,
        "position_along_wall": bool(along_max <= POSITION_ERROR_MAX_M),
        "joint_limits": not joints,
        "no_safe_stop": stop is None,
    }
    error_from_onset = _finite_max(error[t >= onset])
    recovery = None
    if completed and math.isfinite(onset):
        back_from_onset = _back_in_band(t, error, onset)
        recovery = None if back_from_onset is None else back_from_onset - onset
    return {
        **_verdict(fault, met, run),
        "normal_force_max_after_impact_N": limits["normal_force_max_after_impact_N"],
        "normal_force_limit_N": limits["normal_force_limit_N"],
        "actuation_nonfinite_samples": nonfinite,
        "t_fault_s": onset,
        "t_fault_end_s": end,
        "force_recovery_deadline_s": deadline,
        "force_back_in_band_s": back,
        "force_error_max_after_deadline_N": _finite_max(error[t >= deadline]),
        "position_error_along_wall_max_mm": 1e3 * along_max,
        "joint_limits_reached": joints,
        "peak_normal_force_N": _finite_max(f_n),
        "force_error_max_from_onset_N": error_from_onset,
        "recovery_from_onset_s": recovery,
        "snapshot_error_N": fault.snapshot_error_N,
        "snapshot_recovery_s": fault.snapshot_recovery_s,
        "within_snapshot": completed and error_from_onset <= fault.snapshot_error_N
        and recovery is not None and recovery <= fault.snapshot_recovery_s,
        "t_contact_s": t_contact,
        "safe_stop": stop,
        "sim_time_s": metrics["sim_time_s"],
    }


def true_tcp(run):
    """(p (n x 3, m), v (n x 3, m/s)): the tcp's true position and velocity in W, from the
    logged true joint state and the arm's model."""
    model = run.op.model
    context, tcp = model.CreateDefaultContext(), model.GetFrameByName(TCP_FRAME)
    joints = arm_joints(model)
    p, v = np.empty((len(run.t), 3)), np.empty((len(run.t), 3))
    for i, x in enumerate(run.logs["arm_state"]):  # joint order
        for joint, q, qdot in zip(joints, x[:6], x[6:]):
            joint.set_angle(context, q)
            joint.set_angular_rate(context, qdot)
        p[i] = tcp.CalcPoseInWorld(context).translation()
        v[i] = tcp.CalcSpatialVelocityInWorld(context).translational()
    return p, v


def _safe_state_row(fault, run, metrics, completed, nonfinite, joints) -> dict:
    """A sustained fault's row: the measured values against ``SAFE_STOP_REQUIREMENTS``."""
    s, t = run.scenario, run.t
    h, v = s.controller.control_period, s.safety.supervisor
    stop, limits = metrics["safe_stop"], metrics["limits"]
    onset = s.faults.start_s
    trip_deadline = onset + detection_s(run.op, fault.safe_stop) + 2 * h
    t_trip = stop["t_s"] if stop else math.inf
    tripped = stop is not None and stop["cause"] == fault.safe_stop \
        and t_trip <= trip_deadline + 1e-9
    f_n = contact_signal(run, "f_normal")
    threshold = s.controller.contact_force_threshold
    released_by = t_trip + run.op.trip_force / v.release_rate + RELEASE_LAG_S
    low = np.flatnonzero((t >= t_trip) & ~(f_n < threshold))
    released = float(t[low[-1] + 1]) if low.size and low[-1] + 1 < len(t) else (
        t_trip if not low.size else None)
    encoders = fault.safe_stop.startswith("encoders")
    if encoders:  # the drives hold the arm where it stops
        held_from = t_trip + RELEASE_LAG_S
        target = "within 1 mm of the tool at the trip"
    else:  # the supervisor's command gives the normal axis back to position control
        command = run.logs["loop_command"]
        back = np.flatnonzero((t >= t_trip) & (command[:, 10] == 0.0) & (command[:, 11] == 1.0))
        held_from = (t[back[0]] + backoff_duration(v.backoff, s.task.v_max, s.task.a_max,
                                                   s.task.j_max)) if back.size else math.inf
        target = f"{1e3 * v.backoff:g} mm from the wall"
    window = t >= held_from
    shown = completed and math.isfinite(held_from) and t[-1] >= held_from + HOLD_S - 1e-9
    distance_mm, speed_mm_s = (math.nan, math.nan), math.nan
    if shown:
        p, v_tcp = true_tcp(run)
        if encoders:
            reference = p[np.searchsorted(t, t_trip)]
            offset = np.linalg.norm(p[window] - reference, axis=1)
            distance_mm = (1e3 * float(offset.min()), 1e3 * float(offset.max()))
            backed = distance_mm[1] <= 1e3 * HELD_TOLERANCE_M
        else:
            n = inward_normal_W(s.wall)
            gap = (np.asarray(s.wall.surface_point) - p[window]) @ n
            distance_mm = (1e3 * float(gap.min()), 1e3 * float(gap.max()))
            backed = bool(np.all(np.abs(gap - v.backoff) <= HELD_TOLERANCE_M))
        speed_mm_s = 1e3 * float(np.linalg.norm(v_tcp[window], axis=1).max())
    met = {
        "completed": completed,
        "safe_stop": tripped,
        "force_released": released is not None and released <= released_by,
        "force_limit": not limits["normal_force_limit_tripped"],
        "finite_actuation": nonfinite == 0,
        "backed_off": shown and backed,
        "held": shown and speed_mm_s <= 1e3 * HELD_SPEED_MPS,
        "joint_limits": not joints,
    }
    return {
        **_verdict(fault, met, run),
        "safe_stop": stop,
        "expected_cause": fault.safe_stop,
        "t_fault_s": onset,
        "t_trip_s": stop["t_s"] if stop else None,
        "trip_deadline_s": trip_deadline,
        "force_below_threshold_from_s": released,
        "force_release_deadline_s": released_by,
        "held_from_s": held_from,
        "held_target": target,
        "held_distance_min_mm": distance_mm[0],
        "held_distance_max_mm": distance_mm[1],
        "held_speed_max_mm_s": speed_mm_s,
        "normal_force_max_after_impact_N": limits["normal_force_max_after_impact_N"],
        "normal_force_limit_N": limits["normal_force_limit_N"],
        "actuation_nonfinite_samples": nonfinite,
        "joint_limits_reached": joints,
        "peak_normal_force_N": _finite_max(f_n),
        "t_contact_s": metrics["t_contact_s"],
        "sim_time_s": metrics["sim_time_s"],
    }
