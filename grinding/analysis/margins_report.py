"""``grinding margins``: margins.json, the loops' Bode and Nyquist figures, the stability
map (figure and table) and its validation by simulation, from ``grinding.analysis.margins``."""

from __future__ import annotations

import dataclasses as dc
import math
import time
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from grinding.analysis import margins as M
from grinding.analysis import stability_map as S
from grinding.analysis.metrics import write_json
from grinding.model.gains import wrist_admittance_gains, wrist_feedthrough
from grinding.model.operating_point import OperatingPoint
from grinding.scenario import Scenario

JOINTS = ("joint 4", "joint 5", "joint 6")


def loops(lin) -> dict:
    """The force loop's margins and the wrist loop's, one joint at a time (the other two
    closed), as ``grinding.analysis.margins.loop_margins``."""
    return {"force": M.loop_margins(M.loop(lin, M.FORCE_COMMAND)),
            "wrist": [M.loop_margins(M.loop(lin, M.WRIST_TORQUE, j)) for j in range(3)]}


def step_study(op, steps=M.STEPS) -> list:
    """The spectral radius and the loops' phase margins at each difference step."""
    rows = []
    for step in steps:
        lin = M.linear_model(op, step)
        margins = loops(lin)
        rows.append({"step": step, "spectral_radius": M.spectral_radius(lin.A),
                     "force_phase_margin_deg": margins["force"]["phase_margin_deg"],
                     "wrist_phase_margins_deg": [m["phase_margin_deg"]
                                                 for m in margins["wrist"]]})
    return rows


def loader_K_i(point: OperatingPoint) -> float:
    """N m/rad: the K_i at which the loader's wrist feedthrough gain reaches 1 (above it the
    operating point's check refuses the scenario), by bisection on its formula, omega_i as
    ``point``'s."""
    c = point.scenario.controller

    def gain(k):
        gains = wrist_admittance_gains(dc.replace(c.wrist, K_i=k), point.omega_i,
                                       point.stiffness_shares)
        return float(np.max(wrist_feedthrough(c, point.start, gains)))

    lo, hi = 1e-3, c.wrist.K_i
    while gain(hi) >= 1:
        hi *= 2
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gain(mid) >= 1 else (lo, mid)
    return hi


def loader_checks(op, table=None, walls=None) -> dict:
    """The scenario loader's three stability checks against the model's boundaries."""
    s = op.scenario
    c, safety = s.controller, s.safety
    rows = table["stiffness"] if table else []
    gain = float(np.max(wrist_feedthrough(c, op.point.start, op.point.wrist_gains)))
    checks = {
        "K_PF": {"loader": "K_PF < 1",
                 "model_largest_stable": {f"x{r['stiffness_factor']:g}+{r['extra_delay']}":
                                          r["K_PF"] for r in rows}},
        "wrist_feedthrough": {"loader": "feedthrough gain < 1, i.e. K_i above "
                                        f"{loader_K_i(op.point):.3g} N m/rad",
                              "feedthrough_gain": gain,
                              "model_smallest_stable_K_i": {}},
        "reflex": {"loader": "K_r + K_ri h / 2 < 1, i.e. K_r < "
                             f"{1 - safety.reflex_integral_gain * c.control_period / 2:g}",
                   "model_largest_stable_K_r": {
                       f"x{r['stiffness_factor']:g}+{r['extra_delay']}": r["reflex_K_r"]
                       for r in rows}},
    }
    for factor in sorted({1.0, max(walls or [1.0])}):
        k = S.smallest_stable_K_i((walls or {1.0: op})[factor])
        checks["wrist_feedthrough"]["model_smallest_stable_K_i"][f"x{factor:g}"] = k
    return checks


def bode_figure(lin) -> Figure:
    """|L| and its phase for the force loop and each joint of the wrist loop."""
    omega = M.frequencies(lin.period)
    fig = Figure(figsize=(7.5, 6))
    mag, phase = fig.subplots(2, 1, sharex=True)
    curves = [("force loop (F_cmd)", M.loop(lin, M.FORCE_COMMAND))]
    curves += [(f"wrist loop ({j})", M.loop(lin, M.WRIST_TORQUE, i)) for i, j in enumerate(JOINTS)]
    for label, G in curves:
        L = -G.frequency_response(omega)[0, 0]
        mag.semilogx(omega, 20 * np.log10(np.abs(L)), label=label)
        phase.semilogx(omega, np.degrees(np.unwrap(np.angle(L))), label=label)
    mag.axhline(0, color="k", lw=0.6)
    for level in (-180, 180):
        phase.axhline(level, color="k", lw=0.4, ls=":")
    mag.set_ylabel("|L| (dB)")
    phase.set_ylabel("phase of L (deg)")
    phase.set_xlabel("frequency (rad/s), up to the Nyquist rate")
    mag.set_title("Loop transfers L = -G, each loop broken at its signal")
    mag.legend(fontsize=8)
    for ax in (mag, phase):
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig


def nyquist_figure(lin) -> Figure:
    """L(e^{j omega h}) for omega up to the Nyquist rate (dashed: its mirror), with -1."""
    omega = M.frequencies(lin.period)
    fig = Figure(figsize=(10, 4.8))
    axes = fig.subplots(1, 2)
    groups = [("force loop, broken at F_cmd", [("F_cmd", M.loop(lin, M.FORCE_COMMAND))]),
              ("wrist loop, broken at one joint's torque",
               [(j, M.loop(lin, M.WRIST_TORQUE, i)) for i, j in enumerate(JOINTS)])]
    circle = np.exp(1j * np.linspace(0, 2 * np.pi, 200))
    for ax, (title, curves) in zip(axes, groups):
        for label, G in curves:
            L = -G.frequency_response(omega)[0, 0]
            line, = ax.plot(L.real, L.imag, label=label)
            ax.plot(L.real, -L.imag, color=line.get_color(), lw=0.6, ls="--")
        ax.plot(circle.real, circle.imag, color="0.7", lw=0.6)
        ax.plot([-1], [0], "r+", ms=12, mew=2)
        ax.set_xlim(-3, 1.5)
        ax.set_ylim(-2.5, 2.5)
        ax.set_aspect("equal")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("Re L")
        ax.set_ylabel("Im L")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    return fig


def map_figure(table: dict, validation=None) -> Figure:
    """The stability map (``grinding.analysis.stability_map.stability_map``), with the
    simulated points
    of ``validation`` (o stable, x unstable)."""
    fig = Figure(figsize=(14, 4.6))
    axes = fig.subplots(1, 3)
    rows = table["stiffness"]
    for delay, color in ((0, "tab:blue"), (1, "tab:orange")):
        sel = [r for r in rows if r["extra_delay"] == delay]
        x = [r["stiffness_factor"] for r in sel]
        tag = "+1 sample F/T delay" if delay else "as simulated"
        axes[0].loglog(x, [r["K_PF"] for r in sel], "-o", color=color, label=f"K_PF, {tag}")
        axes[0].loglog(x, [r["reflex_K_r"] for r in sel], ":", color=color, lw=2,
                       label=f"reflex K_r (K_IF = K_ri), {tag}")
        axes[1].semilogx(x, [r["K_Dn"] for r in sel], "-o", color=color, label=f"K_Dn, {tag}")
    axes[0].axhline(1.0, color="k", lw=0.8, ls=":", label="loader: K_PF < 1")
    filters = table["filter"]
    for factor in sorted({r["stiffness_factor"] for r in filters}):
        sel = [r for r in filters if r["stiffness_factor"] == factor]
        axes[2].loglog([r["wrench_filter_hz"] for r in sel], [r["K_PF"] for r in sel], "-o",
                       label=f"K_PF, wall x{factor:g}")
    for point in validation or []:
        on_filter = point["axis"] == "filter"
        ax = axes[2] if on_filter else axes[0 if point["gain"] == "K_PF" else 1]
        x = point["wrench_filter_hz"] if on_filter else point["stiffness_factor"]
        for run in point["runs"]:
            ax.plot([x], [run[point["gain"]]], "x" if run["unstable"] else "o",
                    color="red" if run["unstable"] else "green", ms=9, mfc="none", mew=2)
    axes[0].set_title("largest stable K_PF (o/x: simulated stable/unstable)", fontsize=10)
    axes[1].set_title("largest stable K_Dn (1/s)", fontsize=10)
    axes[2].set_title("largest stable K_PF against the F/T filter", fontsize=10)
    for ax in axes[:2]:
        ax.set_xlabel("wall stiffness (x the scenario's)")
    axes[2].set_xlabel("F/T filter cut-off (Hz)")
    for ax, where in zip(axes, ("lower left", "upper left", "upper right")):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc=where)
    fig.tight_layout()
    return fig


def write_table(table: dict, validation, path: Path) -> Path:
    lines = ["| wall stiffness | extra F/T delay | largest stable K_PF | K_Dn (1/s) | "
             "reflex K_r | spectral radius at the scenario's gains |",
             "|---|---|---|---|---|---|"]
    for r in table["stiffness"]:
        lines.append(f"| x{r['stiffness_factor']:g} | {r['extra_delay']} | {_g(r['K_PF'])} | "
                     f"{_g(r['K_Dn'])} | {_g(r['reflex_K_r'])} | {r['spectral_radius']:.5f} |")
    lines += ["", "| wall stiffness | F/T filter cut-off (Hz) | largest stable K_PF |",
              "|---|---|---|"]
    for r in table["filter"]:
        lines.append(f"| x{r['stiffness_factor']:g} | {r['wrench_filter_hz']:g} | "
                     f"{_g(r['K_PF'])} |")
    if validation:
        lines += ["", "| gain | wall | delay | filter (Hz) | boundary | run | value | "
                      "spectral radius | deviation, 2nd -> 4th quarter (N) | simulated |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for p in validation:
            for run in p["runs"]:
                lines.append(
                    f"| {p['gain']} | x{p['stiffness_factor']:g} | {p['extra_delay']} | "
                    f"{p['wrench_filter_hz']:g} | {_g(p['boundary'])} | {run['side']} | "
                    f"{_g(run[p['gain']])} | {run['spectral_radius']:.4f} | "
                    f"{run['deviation_middle_N']:.3g} -> {run['deviation_late_N']:.3g} | "
                    f"{'unstable' if run['unstable'] else 'stable'} |")
    Path(path).write_text("\n".join(lines) + "\n")
    return Path(path)


def _g(x) -> str:
    return f"{x:.4g}" if x is not None and math.isfinite(x) else str(x)


def _save(fig: Figure, path: Path) -> None:
    fig.savefig(path, dpi=110)


def run(scenario: Scenario, out: Path, with_map: bool = False, say=print,
        progress=None) -> dict:
    """Settles, linearizes and writes margins.json, bode.png and nyquist.png to ``out``;
    with ``with_map`` also the stability map, its validation and the loader's checks
    (stability_map.png, stability_map.md), margins.json rewritten at each stage.
    ``say(message)``: each stage's result; ``progress(done, total, stage)``: the stages
    done (the settle's share by simulated time)."""
    stages = 7 if with_map else 5
    progress_report = progress or (lambda done, total, stage: None)
    start = time.perf_counter()
    op = M.settle(scenario,
                  progress=lambda now, t: progress_report(now / t, stages, "settle"))
    progress_report(1, stages, "linearize")
    settle_s = time.perf_counter() - start
    say(f"settled contact at t = {op.context.get_time():.3f} s ({settle_s:.1f} s)")
    start = time.perf_counter()
    lin = M.linear_model(op)
    linearize_s = time.perf_counter() - start
    c = op.scenario.controller
    report = {
        "scenario": {"K_PF": c.K_PF, "K_IF": c.K_IF, "K_Dn": c.K_Dn,
                     "wrench_filter_hz": c.wrench_filter_hz,
                     "control_period_s": c.control_period,
                     "pressure_stiffness_Pa_per_m": op.scenario.contact.pressure_stiffness},
        "operating_point": {"t_s": op.context.get_time(),
                            "normal_force_N": float(op.world_output("f_norm")[0]),
                            "tool_velocity_mps": op.world_output("v_tool").tolist()},
        "linearization": {
            "method": "central differences of the one-period map of the simulator "
                      "(grinding.analysis.linearize), relative step "
                      f"{lin.step:g} x (1 + |x|)",
            "states": len(lin.states), "settle_seconds": settle_s,
            "linearize_seconds": linearize_s,
            "note": "a margin computed when a scenario loads would take the settle and "
                    "the linearization: settle_seconds + linearize_seconds",
            "held": [[str(entry), reason] for entry, reason in lin.held],
            "smaller_steps": [[str(e), float(step)] for e, step, x in
                              zip(lin.states, lin.steps, lin.x0)
                              if step < 0.99 * lin.step * (1 + abs(x))],
            "largest_one_sided_mismatch": float(np.max(lin.mismatch))},
        "eigenvalues": M.modes(lin),
        "loops": loops(lin),
    }
    write_json(report, out / "margins.json")
    _save(bode_figure(lin), out / "bode.png")
    _save(nyquist_figure(lin), out / "nyquist.png")
    say(f"spectral radius {report['eigenvalues']['spectral_radius']:.5f}; "
        f"force loop phase margin {_g(report['loops']['force']['phase_margin_deg'])} deg")
    progress_report(2, stages, "step study")
    report["step_study"] = step_study(op)
    progress_report(3, stages, "boundaries")
    report["boundaries"] = {"as_simulated": S.boundaries(op, base=lin),
                            "extra_F/T_sample": S.boundaries(
                                M.variant(op, op.scenario, extra_delay=1))}
    write_json(report, out / "margins.json")
    if not with_map:
        progress_report(4, stages, "loader checks")
        report["loader_checks"] = loader_checks(op)
        write_json(report, out / "margins.json")
        progress_report(5, stages, "done")
        return report
    progress_report(4, stages, "stability map")
    table, walls = S.stability_map(op, progress=say)
    report["map"] = table
    write_json(report, out / "margins.json")
    write_table(table, None, out / "stability_map.md")
    _save(map_figure(table), out / "stability_map.png")
    progress_report(5, stages, "validation")
    report["validation"] = S.validate(table, walls, progress=say)
    write_json(report, out / "margins.json")
    write_table(table, report["validation"], out / "stability_map.md")
    _save(map_figure(table, report["validation"]), out / "stability_map.png")
    progress_report(6, stages, "loader checks")
    report["loader_checks"] = loader_checks(op, table, walls)
    write_json(report, out / "margins.json")
    progress_report(7, stages, "done")
    return report


__all__ = ["bode_figure", "loader_checks", "loops", "map_figure", "nyquist_figure", "run",
           "step_study", "write_table"]
