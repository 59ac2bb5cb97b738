"""A scenario's ranges, as data: each field against what a run can use, one section at a time.

Every check names the field, the value and what is allowed (``require``). The checks that
need the arm's model (the start, the gains it gives, the force loop with the estimators, the
reflex's loop gain) are the model's (``grinding.model.checks``).
"""

import math
from pathlib import Path

import numpy as np

from grinding.scenario.errors import require
from grinding.scenario.control import Wrist
from grinding.scenario.schema import (MESH_UNITS, Contact, Disturbance, Faults, Scenario,
                                      Sensors, Task, Wall)
from grinding.scenario.sensor_statistics import frozen_samples_needed


def check_ranges(s: Scenario) -> None:
    """Physical range checks, each naming the field, the value and what is allowed."""
    require(1e-5 <= s.plant.time_step <= 0.01, "plant.time_step", s.plant.time_step,
            "in [1e-5, 0.01] s (below 10 us a second of contact is 10^5 SAP steps)")
    check_wall(s.wall)
    check_contact(s.contact)
    check_sensors(s.sensors)
    check_task(s.task)
    check_removal(s)
    check_controller(s)
    check_disturbance(s.disturbance)
    require(0 <= s.seed < 2**32, "seed", s.seed, "a whole number in [0, 2**32)")
    check_arm(s)
    check_faults(s.faults)
    check_safety(s)
    check_bridge(s)


def check_wall(w: Wall) -> None:
    """The wall: its shape, pose, size and feature."""
    finite = math.isfinite
    require(w.shape in ("flat", "cylinder", "mesh"), "wall.shape", w.shape,
            "'flat', 'cylinder' or 'mesh'")
    check_mesh(w)
    require(len(w.surface_point) == 3 and all(map(finite, w.surface_point)),
            "wall.surface_point", w.surface_point, "3 finite coordinates, m")
    for f in ("yaw_deg", "pitch_deg"):
        v = getattr(w, f)
        require(finite(v) and abs(v) <= 45, f"wall.{f}", v, "within [-45, 45] degrees")
    require(w.feature in ("none", "hole", "step", "edge", "stiffness_change"),
            "wall.feature", w.feature,
            "'none', 'hole', 'step', 'edge' or 'stiffness_change'")
    require(w.feature == "none" or w.shape == "flat", "wall.feature",
            w.feature, "'none' unless wall.shape is 'flat'")
    require(abs(w.feature_y) + w.hole_size / 2 < w.width / 2,
            "wall.feature_y", w.feature_y, "inside the wall's width (with the hole)")
    require(finite(w.step_depth) and abs(w.step_depth) <= 0.05,
            "wall.step_depth", w.step_depth, "within [-0.05, 0.05] m")
    require(finite(w.stiffness_factor) and 0.01 <= w.stiffness_factor <= 100,
            "wall.stiffness_factor", w.stiffness_factor, "in [0.01, 100]")
    require(math.hypot(*w.surface_point) <= 10.0, "wall.surface_point",
            w.surface_point, "within 10 m of the arm's base (the work cell)")
    for f, low, high in (("radius", 0.1, 100.0), ("width", 0.05, 20.0),
                         ("height", 0.05, 20.0), ("thickness", 0.01, 2.0),
                         ("hole_size", 1e-3, 1.0)):
        v = getattr(w, f)
        require(low <= v <= high, f"wall.{f}", v, f"in [{low:g}, {high:g}] m "
                "(the wall's compliant mesh is made at about 5 cm)")
    require(w.hole_size < w.height, "wall.hole_size", w.hole_size,
            f"below wall.height = {w.height:g} m")


def check_contact(c: Contact) -> None:
    """The contact's stiffness, dissipation, friction and mesh size."""
    require(1e4 <= c.pressure_stiffness <= 1e10, "contact.pressure_stiffness",
            c.pressure_stiffness, "in [1e4, 1e10] Pa/m (a soft pad to steel)")
    require(0 < c.hunt_crossley_dissipation <= 100, "contact.hunt_crossley_dissipation",
            c.hunt_crossley_dissipation, "in (0, 100] s/m")
    require(0 <= c.static_friction <= 2, "contact.static_friction", c.static_friction,
            "in [0, 2]")
    require(0 <= c.dynamic_friction <= c.static_friction, "contact.dynamic_friction",
            c.dynamic_friction, f"in [0, static_friction = {c.static_friction}]")
    require(1e-3 <= c.disc_resolution_hint <= 0.2, "contact.disc_resolution_hint",
            c.disc_resolution_hint, "in [1e-3, 0.2] m (finer: a mesh of 10^5 elements)")


def check_sensors(sensors: Sensors) -> None:
    """The sensors' data sheet figures: F/T, radars, encoders."""
    finite = math.isfinite
    ft = sensors.force_torque
    for f in ("bias", "noise_std", "resolution"):
        v = getattr(ft, f)
        require(len(v) == 6 and all(map(finite, v)), f"sensors.force_torque.{f}", v,
                "6 finite numbers [torque N m; force N]")
    for f in ("noise_std", "resolution"):
        require(all(x >= 0 for x in getattr(ft, f)), f"sensors.force_torque.{f}",
                getattr(ft, f), "non-negative")
    require(1e-4 <= ft.sample_period <= 1, "sensors.force_torque.sample_period",
            ft.sample_period, "in [1e-4, 1] s (10 kHz to 1 Hz)")
    require(len(ft.range) == 6 and all(finite(x) and x > 0 for x in ft.range),
            "sensors.force_torque.range", ft.range, "6 positive numbers [torque N m; force N]")
    r = sensors.radars
    require(1e-4 <= r.sample_period <= 1, "sensors.radars.sample_period", r.sample_period,
            "in [1e-4, 1] s (10 kHz to 1 Hz)")
    require(0 < r.max_range <= 10, "sensors.radars.max_range", r.max_range, "in (0, 10] m")
    require(r.noise_std >= 0, "sensors.radars.noise_std", r.noise_std, "non-negative, m")
    e = sensors.encoders
    require(e.position_resolution >= 0, "sensors.encoders.position_resolution",
            e.position_resolution, "non-negative, rad")
    require(e.velocity_noise_std >= 0, "sensors.encoders.velocity_noise_std",
            e.velocity_noise_std, "non-negative, rad/s")
    require(finite(e.position_range) and e.position_range > 0,
            "sensors.encoders.position_range", e.position_range, "positive, rad")


def check_task(t: Task) -> None:
    """The path, its limits and the force; the area (``check_area``)."""
    finite = math.isfinite
    require(len(t.waypoints) >= 1 and all(len(w) == 3 and all(map(finite, w))
                                          for w in t.waypoints),
            "task.waypoints", t.waypoints, "a list of [x, y, z] points, m")
    require(all(math.hypot(*w) <= 10.0 for w in t.waypoints), "task.waypoints",
            t.waypoints, "within 10 m of the arm's base (the work cell)")
    apart = [math.dist(a, b) for a, b in zip(t.waypoints, t.waypoints[1:])]
    require(all(d >= 1e-3 for d in apart), "task.waypoints", t.waypoints,
            "at least 1 mm from the one before (dwell_s waits at a point)")
    require(len(t.dwell_s) == len(t.waypoints) and all(d >= 0 for d in t.dwell_s),
            "task.dwell_s", t.dwell_s, f"{len(t.waypoints)} non-negative times, s")
    # The trajectory generator (ruckig) fails below or above these; the paper's task
    # moves at 0.1 m/s, 0.5 m/s^2 and 2.5 m/s^3.
    for f, low, high, unit in (("v_max", 1e-3, 2.0, "m/s"), ("a_max", 1e-2, 20.0, "m/s^2"),
                               ("j_max", 0.1, 1000.0, "m/s^3")):
        require(low <= getattr(t, f) <= high, f"task.{f}", getattr(t, f),
                f"in [{low:g}, {high:g}] {unit}")
    require(t.force_ramp_s > 0, "task.force_ramp_s", t.force_ramp_s, "positive, s")
    require(finite(t.force) and 0 < t.force <= 300, "task.force", t.force,
            "in (0, 300] N (what the arm can push at its working pose)")
    require(t.settle_s >= 0, "task.settle_s", t.settle_s, "non-negative, s")
    check_area(t)


def check_removal(s: Scenario) -> None:
    """The removal map's cells and sample period."""
    finite = math.isfinite
    r = s.removal
    require(finite(r.cell_size) and 0.001 <= r.cell_size <= 0.05, "removal.cell_size",
            r.cell_size, "in [0.001, 0.05] m")
    require(finite(r.sample_period) and s.plant.time_step <= r.sample_period <= 0.1,
            "removal.sample_period", r.sample_period,
            f"in [plant.time_step = {s.plant.time_step:g}, 0.1] s")


def check_controller(s: Scenario) -> None:
    """The controller's rates, gains and thresholds; its wrist (``check_wrist``) and
    estimators."""
    finite = math.isfinite
    c = s.controller
    require(c.transition in ("smooth", "direct"), "controller.transition", c.transition,
            "'smooth' or 'direct'")
    require(1e-4 <= c.control_period <= 0.01, "controller.control_period",
            c.control_period, "in [1e-4, 0.01] s (a servo rate of 10 kHz to 100 Hz)")
    # A discrete loop at rate 1/h: bandwidths up to 0.5 / h (the zero-order hold then
    # costs h omega / 2 = 14 degrees of phase); the paper-like 30 rad/s is 0.03 / h.
    fastest = 0.5 / c.control_period
    require(0.1 <= c.position_bandwidth <= fastest, "controller.position_bandwidth",
            c.position_bandwidth, f"in [0.1, {fastest:g}] rad/s (0.5 / control_period)")
    require(1e-3 <= c.d_final_gap <= 1.0, "controller.d_final_gap", c.d_final_gap,
            "in [0.001, 1] m")
    require(c.contact_force_threshold > 0, "controller.contact_force_threshold",
            c.contact_force_threshold, "positive, N")
    require(finite(c.ft_tare_s) and c.control_period <= c.ft_tare_s <= 10,
            "controller.ft_tare_s", c.ft_tare_s,
            f"in [controller.control_period = {c.control_period:g}, 10] s")
    require(finite(c.K_PF) and 0 <= c.K_PF < 1, "controller.K_PF", c.K_PF,
            "in [0, 1): on a stiff wall the measured force follows the command within the "
            "loop's delay and K_PF is the loop gain")
    require(finite(c.wrench_filter_hz) and 0 < c.wrench_filter_hz < 0.5 / c.control_period,
            "controller.wrench_filter_hz", c.wrench_filter_hz,
            f"in (0, {0.5 / c.control_period:g}) Hz, below the control rate's Nyquist rate")
    require(0 <= c.K_IF <= fastest, "controller.K_IF", c.K_IF,
            f"in [0, {fastest:g}] 1/s (0.5 / control_period)")
    require(c.K_Dn is None or 0 <= c.K_Dn < 1 / c.control_period, "controller.K_Dn", c.K_Dn,
            f"in [0, {1 / c.control_period:g}) 1/s (K_Dn h < 1: the damped axis decays "
            "from one period to the next without changing sign), or left out: from the "
            "arm's model")
    for f in ("force_damping_ratio", "design_contact_stiffness", "design_contact_damping"):
        require(finite(getattr(c, f)) and getattr(c, f) > 0, f"controller.{f}",
                getattr(c, f), "positive")
    require(0 < c.s_f_final < 1, "controller.s_f_final", c.s_f_final, "in (0, 1)")
    require(finite(c.wall_curvature_max) and 0 <= c.wall_curvature_max <= 10,
            "controller.wall_curvature_max", c.wall_curvature_max, "in [0, 10] 1/m")
    require(c.seek_force is None or (finite(c.seek_force) and 0 <= c.seek_force < s.task.force),
            "controller.seek_force", c.seek_force, f"in [0, task.force = {s.task.force}) N, "
            "or left out: from the arm's model")
    require(c.seek_force is None or c.seek_force == 0
            or (1 + c.K_PF) * c.seek_force > c.contact_force_threshold,
            "controller.seek_force", c.seek_force,
            f"0 or, times 1 + K_PF (the seek's push), above "
            f"controller.contact_force_threshold = {c.contact_force_threshold} N (the ramp "
            "starts when the push is measured)")
    require(finite(s.task.repass_force_min)
            and s.task.repass_force_min > c.contact_force_threshold,
            "task.repass_force_min", s.task.repass_force_min,
            f"above controller.contact_force_threshold = {c.contact_force_threshold:g} N "
            "(lighter, the removal estimate does not count the contact)")
    beside = s.task.force_beside
    require(beside is None or (finite(beside) and beside > c.contact_force_threshold),
            "task.force_beside", beside, "null or above controller.contact_force_threshold "
            f"= {c.contact_force_threshold:g} N (lighter, the disc leaves the wall in the turns)")
    require(finite(c.ramp_lead) and c.ramp_lead >= 0, "controller.ramp_lead", c.ramp_lead,
            "non-negative, N (0: off)")
    require(finite(c.integral_cop_max) and c.integral_cop_max >= 0,
            "controller.integral_cop_max", c.integral_cop_max, "non-negative, m (0: off)")
    check_wrist(c.wrist, fastest)
    p = c.plan_clock
    for f, v, ok, allowed in (("band", p.band, p.band > 0, "positive, N"),
                              ("settle_s", p.settle_s, p.settle_s >= 0, "non-negative, s"),
                              ("max_wait_s", p.max_wait_s, p.max_wait_s > 0, "positive, s")):
        require(finite(v) and ok, f"controller.plan_clock.{f}", v, allowed)
    dark = c.edge_stop.dark_samples
    require(isinstance(dark, int) and not isinstance(dark, bool) and 1 <= dark <= 1000,
            "controller.edge_stop.dark_samples", dark, "an integer in [1, 1000]")
    e = c.estimation
    for f in ("joint_acceleration_std", "wall_memory_s", "outlier_sigmas"):
        v = getattr(e, f)
        require(finite(v) and v > 0, f"controller.estimation.{f}", v, "positive")


def check_wrist(w: Wrist, fastest: float) -> None:
    """The wrist admittance's and the orientation command's gains; ``fastest`` (rad/s):
    the fastest loop the control rate allows, 0.5 / control_period."""
    finite = math.isfinite
    require(w.omega_i is None or 0.1 <= w.omega_i <= fastest,
            "controller.wrist.omega_i", w.omega_i,
            f"in [0.1, {fastest:g}] rad/s, or left out: from the arm's model")
    require(finite(w.feedthrough_gain) and 0 < w.feedthrough_gain < 1,
            "controller.wrist.feedthrough_gain", w.feedthrough_gain,
            "in (0, 1): at 1 the wrist feeds a stiff wall's torque back at full gain")
    require(w.omega_pd is None or 1.0 <= w.omega_pd <= fastest,
            "controller.wrist.omega_pd", w.omega_pd,
            f"in [1, {fastest:g}] rad/s, or left out: from the control period")
    for f, low, high in (("zeta_i", 0.05, 10.0), ("K_i", 1e-3, 1e4), ("K_reac", 1e-3, 10.0),
                         ("orientation_gain", 1e-3, fastest),
                         ("orientation_max_rate", 1e-3, 10.0)):
        v = getattr(w, f)
        require(low <= v <= high, f"controller.wrist.{f}", v, f"in [{low:g}, {high:g}]")


def check_disturbance(d: Disturbance) -> None:
    """The grinding torque's process figures, noise and impacts."""
    finite = math.isfinite
    for f in ("U", "omega_0", "depth_of_cut"):
        require(finite(getattr(d, f)) and getattr(d, f) > 0, f"disturbance.{f}",
                getattr(d, f), "positive")
    for f in ("noise", "impact"):
        require(0 <= getattr(d, f) <= 100, f"disturbance.{f}", getattr(d, f),
                "in [0, 100] N m (the motor stalls at 8 N m)")
    require(0 <= d.impact_rate <= 100, "disturbance.impact_rate", d.impact_rate,
            "in [0, 100] 1/s (each impact lasts 10 ms)")


def check_mesh(w: Wall) -> None:
    """A mesh wall's file, units and scale (none unless the shape is a mesh)."""
    if w.shape != "mesh":
        require(not w.mesh_file, "wall.mesh_file", w.mesh_file, "empty unless wall.shape is "
                "'mesh'")
        return
    require(bool(w.mesh_file), "wall.mesh_file", w.mesh_file,
            "an OBJ file when wall.shape is 'mesh'")
    path = Path(w.mesh_file)
    require(path.suffix.lower() == ".obj", "wall.mesh_file", w.mesh_file,
            "a Wavefront .obj surface mesh")
    require(path.is_file(), "wall.mesh_file", w.mesh_file,
            "an existing file (a relative path is read from the scenario file's folder)")
    require(w.mesh_units in MESH_UNITS, "wall.mesh_units", w.mesh_units,
            "one of " + ", ".join(repr(u) for u in MESH_UNITS))
    require(math.isfinite(w.mesh_scale) and w.mesh_scale > 0, "wall.mesh_scale",
            w.mesh_scale, "a positive factor")


def check_area(t: Task) -> None:
    """The raster's lengths and the area: a rectangle of two perpendicular edges."""
    finite = math.isfinite
    for f in ("pass_spacing", "approach_depth", "target_depth"):
        v = getattr(t, f)
        require(finite(v) and v > 0, f"task.{f}", v, "a positive length, m")
    require(finite(t.overlap) and t.overlap >= 0, "task.overlap", t.overlap,
            "a non-negative length, m")
    require(t.planner in ("map", "plane"), "task.planner", t.planner, "'map' or 'plane'")
    require(finite(t.coverage_target) and 0 < t.coverage_target <= 1, "task.coverage_target",
            t.coverage_target, "in (0, 1]")
    require(t.repass_budget_s is None or (finite(t.repass_budget_s)
                                          and t.repass_budget_s >= 0),
            "task.repass_budget_s", t.repass_budget_s,
            "null (half the raster's time) or a non-negative time, s")
    require(finite(t.scan_speed) and 1e-3 <= t.scan_speed <= 2.0, "task.scan_speed",
            t.scan_speed, "in [0.001, 2] m/s")
    if t.area is None:
        return
    for f in ("origin", "along", "across"):
        v = getattr(t.area, f)
        require(len(v) == 3 and all(map(finite, v)), f"task.area.{f}", v,
                "3 finite coordinates, m")
    along, across = np.asarray(t.area.along), np.asarray(t.area.across)
    for f, v in (("along", along), ("across", across)):
        require(np.linalg.norm(v) >= 1e-3, f"task.area.{f}", v.tolist(),
                "an edge at least 1 mm long")
    cosine = abs(along @ across) / (np.linalg.norm(along) * np.linalg.norm(across))
    require(cosine < 1e-6, "task.area.across", t.area.across,
            "perpendicular to task.area.along (the area is a rectangle)")


def check_arm(s: Scenario) -> None:
    """The arm section and the start, as data; ``grinding.model.checks`` checks the model."""
    finite = math.isfinite
    a, t = s.arm, s.task
    require("://" in a.urdf or Path(a.urdf).is_file(), "arm.urdf", a.urdf,
            "an existing file (relative to the scenario file) or a package:// URL")
    require(bool(a.flange), "arm.flange", a.flange, "the name of the arm's flange body or frame")
    for name, value in (("arm.tool_mount.xyz", a.tool_mount.xyz),
                        ("arm.tool_mount.rpy", a.tool_mount.rpy),
                        ("arm.base.xyz", a.base.xyz), ("arm.base.rpy", a.base.rpy)):
        require(len(value) == 3 and all(map(finite, value)), name, value,
                "3 finite numbers (m, or rad)")
    require(len(a.q0) in (0, 6) and all(map(finite, a.q0)), "arm.q0", a.q0,
            "6 finite joint positions, rad, or empty (solved from task.start)")
    require(len(t.start) in (0, 3) and all(map(finite, t.start)), "task.start", t.start,
            "[x, y, z], m in W, or empty")
    require(bool(a.q0) or bool(t.start), "task.start", t.start,
            "a point [x, y, z] (m, in W) where the tcp starts: arm.q0 is empty")
    require(not (a.q0 and t.start), "task.start", t.start,
            "empty while arm.q0 is given (the path starts at the tcp at arm.q0); set "
            "arm.q0: [] to solve the start from task.start")
    n = t.wall_normal
    require(len(n) == 3 and all(map(finite, n)) and math.hypot(*n) > 1e-9,
            "task.wall_normal", n, "a non-zero direction [x, y, z] in W")


def check_faults(f: Faults) -> None:
    """The injected faults' window, radars, F/T and impacts."""
    finite = math.isfinite
    require(finite(f.start_s) and f.start_s >= 0, "faults.start_s", f.start_s,
            "a finite time >= 0, s")
    require(finite(f.duration_s) and f.duration_s >= 0, "faults.duration_s", f.duration_s,
            "a finite duration >= 0, s")
    require(all(r in (1, 2, 3, 4) for r in f.radars_dead)
            and len(set(f.radars_dead)) == len(f.radars_dead),
            "faults.radars_dead", f.radars_dead, "distinct radar numbers among 1, 2, 3, 4")
    for name in ("ft_frozen_components", "encoders_frozen_joints"):
        v = getattr(f, name)
        require(all(k in range(1, 7) for k in v) and len(set(v)) == len(v), f"faults.{name}",
                v, "distinct numbers among 1-6")
    require(finite(f.radar_spike_m) and abs(f.radar_spike_m) <= 1.0, "faults.radar_spike_m",
            f.radar_spike_m, "within [-1, 1] m")
    for name in ("radar_spike_probability", "ft_dropout_probability"):
        v = getattr(f, name)
        require(finite(v) and 0 <= v <= 1, f"faults.{name}", v, "a probability in [0, 1]")
    require(finite(f.radar_noise_std) and f.radar_noise_std >= 0, "faults.radar_noise_std",
            f.radar_noise_std, "non-negative, m")
    for name in ("ft_bias", "ft_noise_std"):
        v = getattr(f, name)
        require(len(v) == 6 and all(map(finite, v)), f"faults.{name}", v,
                "6 finite numbers [torque N m; force N]")
    require(all(x >= 0 for x in f.ft_noise_std), "faults.ft_noise_std", f.ft_noise_std,
            "non-negative")
    require(finite(f.ft_saturation_N) and f.ft_saturation_N >= 0, "faults.ft_saturation_N",
            f.ft_saturation_N, "non-negative, N (0 = no saturation)")
    require(finite(f.impact_factor) and 0 <= f.impact_factor <= 100, "faults.impact_factor",
            f.impact_factor, "in [0, 100]")


def check_safety(s: Scenario) -> None:
    """The safety layer's limits and gains; the supervisor (``check_supervisor``)."""
    finite = math.isfinite
    f = s.safety
    require(finite(f.force_limit_factor) and 1 <= f.force_limit_factor <= 10,
            "safety.force_limit_factor", f.force_limit_factor, "in [1, 10] (x task.force)")
    require(finite(f.force_margin_factor)
            and 0 <= f.force_margin_factor < f.force_limit_factor,
            "safety.force_margin_factor", f.force_margin_factor,
            f"in [0, safety.force_limit_factor = {f.force_limit_factor:g})")
    for name in ("reflex_gain", "reflex_integral_gain"):
        require(finite(getattr(f, name)) and getattr(f, name) >= 0, f"safety.{name}",
                getattr(f, name), "non-negative")
    require(finite(f.velocity_fraction) and 0 < f.velocity_fraction < 1,
            "safety.velocity_fraction", f.velocity_fraction, "in (0, 1)")
    limits = f.joint_position_limits
    require(not limits or (len(limits) == 6 and all(
        len(pair) == 2 and all(map(finite, pair)) and pair[0] < pair[1] for pair in limits)),
            "safety.joint_position_limits", limits,
            "empty or 6 pairs [lower, upper], rad, lower < upper")
    require(finite(f.position_margin) and f.position_margin > 0, "safety.position_margin",
            f.position_margin, "positive, rad")
    axial = s.sensors.force_torque.range[3]
    require(f.force_limit_factor * s.task.force < axial, "safety.force_limit_factor",
            f.force_limit_factor, f"below sensors.force_torque.range's axial {axial:g} N / "
            f"task.force = {s.task.force:g} N: the F/T must see the force limit")
    check_supervisor(s)


def check_supervisor(s: Scenario) -> None:
    """The supervisor's detection times and counts (against the sensors' data sheets)
    and its safe state."""
    finite, v = math.isfinite, s.safety.supervisor
    ft = s.sensors.force_torque
    low = max(2 * ft.sample_period, s.controller.control_period)
    require(finite(v.ft_timeout_s) and low <= v.ft_timeout_s <= 1.0,
            "safety.supervisor.ft_timeout_s", v.ft_timeout_s,
            f"in [{low:g}, 1] s (two F/T samples at least: one missing sample is a dropout)")
    # Between its samples a sensor's reading holds (the plant's state between its steps,
    # the F/T's noise between its samples): those repeats are no freeze.
    h = s.controller.control_period
    held = math.ceil(s.plant.time_step / h - 1e-9)
    needed = max(frozen_samples_needed(ft.noise_std, ft.resolution)
                 * math.ceil(ft.sample_period / h - 1e-9), held + 1)
    require(v.ft_frozen_samples == 0 or needed <= v.ft_frozen_samples <= 10000,
            "safety.supervisor.ft_frozen_samples", v.ft_frozen_samples,
            f"0 (off) or in [{needed}, 10000]: with sensors.force_torque's noise, "
            "resolution and sample period a healthy sensor repeats fewer times in a row than "
            "that with probability 1 - 1e-9" if needed < math.inf else
            "0 (off): every component of sensors.force_torque is rounded without noise, so "
            "it repeats its reading whenever the tool rests (nothing shows a freeze)")
    per_sample = math.ceil(ft.sample_period / h - 1e-9)
    noisy = [(sigma, step) for sigma, step in zip(ft.noise_std, ft.resolution) if sigma > 0]
    channel = max([frozen_samples_needed([sigma], [step]) * per_sample
                   for sigma, step in noisy] + [held + 1])
    require(v.ft_channel_frozen_samples == 0
            or channel <= v.ft_channel_frozen_samples <= 10000,
            "safety.supervisor.ft_channel_frozen_samples", v.ft_channel_frozen_samples,
            f"0 (off) or in [{channel}, 10000]: one component of sensors.force_torque with "
            "its noise, resolution and sample period repeats fewer times in a row than that "
            "with probability 1 - 1e-9")
    require(held + 1 <= v.encoder_frozen_samples <= 10000,
            "safety.supervisor.encoder_frozen_samples", v.encoder_frozen_samples,
            f"in [{held + 1}, 10000] (the plant's state holds for plant.time_step / "
            "controller.control_period samples)")
    require(finite(v.radars_dark_diameters) and 0 < v.radars_dark_diameters <= 100,
            "safety.supervisor.radars_dark_diameters", v.radars_dark_diameters,
            "in (0, 100] disc diameters")
    require(finite(v.release_rate) and 0 < v.release_rate <= 1e5,
            "safety.supervisor.release_rate", v.release_rate, "in (0, 1e5] N/s")
    require(finite(v.backoff) and 1e-3 <= v.backoff <= 0.5, "safety.supervisor.backoff",
            v.backoff, "in [0.001, 0.5] m")


def check_bridge(s: Scenario) -> None:
    """The LCM bridge's watchdog timeouts, rejected-message limit and hold."""
    finite = math.isfinite
    b, step, period = s.bridge, s.plant.time_step, s.controller.control_period
    cycle = max(step, period)  # the robot's cycle over LCM: the controller's period
    require(finite(b.command_timeout_s) and 2 * cycle <= b.command_timeout_s <= 0.1,
            "bridge.command_timeout_s", b.command_timeout_s,
            f"in [2 x the robot's cycle = {2 * cycle:g}, 0.1] s (a command normally answers "
            "the status of the cycle before; 0.1 s is 100 ms of running on a stale command)")
    require(finite(b.status_timeout_s) and period <= b.status_timeout_s <= 0.1,
            "bridge.status_timeout_s", b.status_timeout_s,
            f"in [controller.control_period = {period:g}, 0.1] s")
    require(b.rejected_in_a_row >= 1, "bridge.rejected_in_a_row", b.rejected_in_a_row,
            ">= 1 message")
    require(finite(b.real_time_rate) and 1e-3 <= b.real_time_rate <= 1.0,
            "bridge.real_time_rate", b.real_time_rate,
            "in [0.001, 1] (simulated seconds per second; 1 = real time)")
    require(finite(b.hold_time_constant_s) and step <= b.hold_time_constant_s <= 1.0,
            "bridge.hold_time_constant_s", b.hold_time_constant_s,
            f"in [plant.time_step = {step:g}, 1] s (per step the hold scales the joint speeds "
            "by 1 - time_step / T, which must stay in [0, 1))")
