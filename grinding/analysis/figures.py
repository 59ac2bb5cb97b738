"""The paper's figures (Figs. 7-17) from a run's logs, as PNG files.

Every figure over time marks the first contact and the windows the metrics judge
(``grinding.analysis.metrics.windows``: the impact window and the steady one); a bound of
``grinding.analysis.bounds`` is drawn on the quantity it applies to; a figure of the contact
says so where the disc never touched."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from grinding.analysis.bounds import BOUNDS  # noqa: E402
from grinding.analysis.metrics import (area_coordinates, contact_signal,  # noqa: E402
                                       tangential, windows)
from grinding.simulate import Run  # noqa: E402

AXES = ("x", "y", "z")


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def mark_windows(run: Run, ax, legend: bool = False) -> None:
    """The first contact (a vertical line) and the impact and steady windows (shaded) on
    ``ax``, a plot over time."""
    w = windows(run)
    for name, color in (("impact", "tab:orange"), ("steady", "tab:green")):
        if w[name].any():
            t = run.t[w[name]]
            ax.axvspan(t[0], t[-1], color=color, alpha=0.08,
                       label=f"{name} window (metrics)" if legend else None)
    if np.isfinite(w["t_contact"]):
        ax.axvline(w["t_contact"], color="k", lw=0.8, ls=":",
                   label="first contact" if legend else None)


def _force_axis_label(run: Run) -> int:
    """The index of the world axis nearest the disc axis at the first contact (the axis
    the force loop controls there), -1 for a run without contact."""
    w = windows(run)
    if not np.isfinite(w["t_contact"]):
        return -1
    k = np.searchsorted(run.t, w["t_contact"])
    return int(np.argmax(np.abs(run.logs["x_tool"][min(k, len(run.t) - 1)])))


def _command_response(run, cmd, res, unit, title, path, scale=1.0):
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 6))
    forced = _force_axis_label(run)
    for i, ax in enumerate(axes):
        ax.plot(run.t, scale * run.logs[cmd][:, i], "--", label="command")
        ax.plot(run.t, scale * run.logs[res][:, i], label="response")
        ax.set_ylabel(f"{AXES[i]} ({unit})" + ("\nforce-controlled\nin contact"
                                                if i == forced else ""))
        ax.grid(True)
        mark_windows(run, ax, legend=i == 0)
    axes[0].legend(fontsize=8)
    axes[0].set_title(title)
    axes[-1].set_xlabel("t (s)")
    return _save(fig, path)


def _error(run, cmd, res, unit, title, path, scale):
    fig, ax = plt.subplots(figsize=(7, 3.5))
    e = scale * (run.logs[cmd] - run.logs[res])
    forced = _force_axis_label(run)
    for i in range(3):
        ax.plot(run.t, e[:, i], label=AXES[i] + (" (force-controlled in contact)"
                                                 if i == forced else ""))
    mark_windows(run, ax, legend=True)
    ax.set(xlabel="t (s)", ylabel=f"error ({unit})", title=title)
    ax.grid(True)
    ax.legend(fontsize=8)
    return _save(fig, path)


def _position_error(run: Run, path: Path) -> Path:
    """Fig. 8: the position error per world axis, and below it what the bounds judge: the
    whole error before contact, the error across the disc axis (the position-controlled
    directions) in contact."""
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    e = 1e3 * (run.logs["r_d"] - run.logs["p_tcp"])
    forced = _force_axis_label(run)
    for i in range(3):
        axes[0].plot(run.t, e[:, i], label=AXES[i] + (" (force-controlled in contact)"
                                                      if i == forced else ""))
    axes[0].set(ylabel="error (mm)", title="Position error (Fig. 8)")
    w = windows(run)
    free = np.where(w["free"], np.linalg.norm(e, axis=1), np.nan)
    across = np.where(w["contact"], np.linalg.norm(tangential(e, run.logs["x_tool"]), axis=1),
                      np.nan)
    axes[1].plot(run.t, free, label="|error| before contact")
    axes[1].plot(run.t, across, label="|error| across the disc axis, in contact")
    for key, color in (("position_error_free_max_mm", "tab:blue"),
                       ("position_error_contact_max_mm", "tab:orange")):
        axes[1].axhline(BOUNDS[key][0], color=color, ls="--", lw=0.8,
                        label=f"bound {BOUNDS[key][0]:g} mm")
    axes[1].set(xlabel="t (s)", ylabel="mm", title="What the bounds judge")
    for ax in axes:
        mark_windows(run, ax, legend=ax is axes[0])
        ax.grid(True)
        ax.legend(fontsize=7)
    return _save(fig, path)


def force_axes(run: Run, ax_force, ax_error, label=""):
    """Normal force command-response (Fig. 11) and its error (Fig. 12) on two axes."""
    f_n = contact_signal(run, "f_normal")
    ax_force.plot(run.t, run.logs["f_d"][:, 0], "--", label="F_d (eq. 14)")
    ax_force.plot(run.t, f_n, label="normal force (contact, truth)")
    ax_force.plot(run.t, run.logs["f_measured"][:, 0], lw=0.7, alpha=0.7, label="F/T sensor")
    ax_force.set(ylabel="force (N)", title=f"Normal force command-response {label}")
    ax_force.grid(True)
    ax_error.plot(run.t, run.logs["f_d"][:, 0] - f_n)
    bound = BOUNDS["force_error_max_N"][0]
    for sign in (1, -1):
        ax_error.axhline(sign * bound, color="r", ls="--", lw=0.8,
                         label=f"+-{bound:g} N, judged in the steady window" if sign > 0
                         else None)
    ax_error.set(xlabel="t (s)", ylabel="F_d - F (N)", title=f"Normal force error {label}")
    ax_error.grid(True)
    mark_windows(run, ax_force, legend=True)
    mark_windows(run, ax_error)
    ax_force.legend(fontsize=8)
    ax_error.legend(fontsize=8)


def write_figures(run: Run, out: Path) -> list[Path]:
    """Writes Figs. 7-17 of the paper for ``run`` into ``out``; returns the paths."""
    out = Path(out)
    t = run.t
    paths = [
        _command_response(run, "r_d", "p_tcp", "m", "Position command-response (Fig. 7)",
                          out / "fig07_position.png"),
        _position_error(run, out / "fig08_position_error.png"),
        _command_response(run, "dr_d", "v_tcp", "m/s", "Velocity command-response (Fig. 9)",
                          out / "fig09_velocity.png"),
        _error(run, "dr_d", "v_tcp", "m/s", "Velocity error (Fig. 10)",
               out / "fig10_velocity_error.png", 1.0),
    ]
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    force_axes(run, *axes, label=f"({run.scenario.controller.transition})")
    paths.append(_save(fig, out / "fig11_12_force.png"))

    fig, ax = plt.subplots(figsize=(7, 3))
    ax.plot(t, run.logs["s_f"][:, 0])
    ax.set(xlabel="t (s)", ylabel="S_f(1,1)", title="Selection matrix element (Fig. 13)")
    ax.grid(True)
    mark_windows(run, ax)
    paths.append(_save(fig, out / "fig13_selection.png"))

    fig, ax = plt.subplots(figsize=(7, 3.5))
    for j in (1, 2):
        ax.plot(t, run.logs["tau_reac"][:, j], label=f"joint {j + 4}")
    ax.set(xlabel="t (s)", ylabel="torque (N m)", title="Wrist reaction torques (Fig. 14)")
    ax.grid(True)
    mark_windows(run, ax, legend=True)
    ax.legend(fontsize=8)
    paths.append(_save(fig, out / "fig14_wrist_reaction_torques.png"))

    fig, ax = plt.subplots(figsize=(5, 5))
    y, z = 1e3 * contact_signal(run, "cop_y"), 1e3 * contact_signal(run, "cop_z")
    ax.plot(y, z, lw=0.8)
    ax.add_patch(plt.Circle((0, 0), 90, fill=False, ls="--", color="grey"))
    ax.add_patch(plt.Circle((0, 0), BOUNDS["cop_offset_max_mm"][0], fill=False, ls=":",
                            color="tab:green", label="target (steady window)"))
    ax.set(xlabel="y_T (mm)", ylabel="z_T (mm)", aspect="equal", xlim=(-100, 100),
           ylim=(-100, 100), title="Centre of pressure in the tool frame (Fig. 15)")
    ax.grid(True)
    if not np.isfinite(y).any():
        ax.text(0, 40, "no contact:\nthe disc never touched\nthe wall in this run",
                ha="center", va="center", fontsize=10,
                bbox=dict(facecolor="white", edgecolor="grey"))
    ax.legend(fontsize=8, loc="lower right")
    paths.append(_save(fig, out / "fig15_centre_of_pressure.png"))

    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    axes[0].plot(t, run.logs["disc_torque"][:, 0], color="tab:red")
    axes[0].set(ylabel="N m", title="Grinding torque on the disc, eqs. (22)-(24) (Fig. 16)")
    axes[1].plot(t, run.logs["actuation"][:, 3], label="tau_4 with the disturbance")
    if "reference_tau_4" in run.logs:
        axes[1].plot(t, run.logs["reference_tau_4"][:len(t), 0], "--",
                     label="tau_4 without the disturbance")
    axes[1].set(xlabel="t (s)", ylabel="N m", title="Joint 4 torque")
    axes[1].legend(fontsize=8)
    for ax in axes:
        ax.grid(True)
        mark_windows(run, ax)
    paths.append(_save(fig, out / "fig16_joint4_torque.png"))

    fig, ax = plt.subplots(figsize=(7, 3.5))
    for j in range(3):
        ax.plot(t, np.degrees(run.logs["q_ref"][:, j]), label=f"joint {j + 4}")
    ax.set(xlabel="t (s)", ylabel="q_ref (deg)",
           title="Position compensation by the admittance (Fig. 17)")
    ax.grid(True)
    mark_windows(run, ax, legend=True)
    ax.legend(fontsize=8)
    paths.append(_save(fig, out / "fig17_admittance_compensation.png"))
    if run.removal is not None:
        paths.append(removal_figure(run, out / "removal.png"))
    return paths


def removal_figure(run: Run, path: Path) -> Path:
    """The depth ground over the wall (mm, the removal map), on the area's plane seen from
    the arm, with the planned area outlined and the target depth's contour."""
    a, b = area_coordinates(run)
    m, area = run.removal, run.scenario.task.area
    length, width = np.linalg.norm(area.along), np.linalg.norm(area.across)
    half = m["cell"] / 2
    extent = (a.min() - half, a.max() + half, b.max() + half, b.min() - half)
    fig, ax = plt.subplots(figsize=(7, 5))
    image = ax.imshow(1e3 * m["depth"].T, origin="upper", extent=extent, cmap="magma_r",
                      interpolation="nearest")
    ax.contour(a, b, m["depth"], levels=[m["target_depth"]], colors="tab:cyan",
               linewidths=0.8)
    ax.add_patch(plt.Rectangle((0, 0), length, width, fill=False, ec="tab:green", lw=1.5,
                               ls="--", label="planned area"))
    fig.colorbar(image, ax=ax, label="depth removed (mm)")
    ax.set(xlabel="along the passes (m)", ylabel="across, step-over direction (m)",
           aspect="equal", title=f"Removal map (cyan: the {1e3 * m['target_depth']:g} mm "
                                 "target)")
    ax.legend(loc="lower right", fontsize=8)
    return _save(fig, path)


def write_comparison(runs: dict, out: Path) -> Path:
    """Smooth against direct switching side by side: Figs. 11-13 (a) and (b)."""
    fig, axes = plt.subplots(3, len(runs), sharex=True, figsize=(12, 8), squeeze=False)
    for col, (label, run) in enumerate(runs.items()):
        force_axes(run, axes[0, col], axes[1, col], label=f"({label})")
        axes[2, col].plot(run.t, run.logs["s_f"][:, 0])
        axes[2, col].set(xlabel="t (s)", ylabel="S_f(1,1)", title=f"Selection ({label})")
        axes[2, col].grid(True)
    return _save(fig, Path(out) / "compare_force.png")
