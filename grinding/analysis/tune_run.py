"""``grinding tune``: the search of ``grinding.analysis.tune`` on the sweep's executor, resumable,
and its outputs.

Each wall of the range is the scenario with ``contact.pressure_stiffness`` times a factor
(and, with a curvature range, a vertical column of radius 1 / curvature, the controller told
that curvature as the most convex wall to expect, as the robustness sweep tells each case).
A task (``linearize_task``, on a worker of ``grinding.analysis.sweep_run.executor``) settles
the wall's contact once per worker process (``grinding.analysis.margins.settle``), puts a
candidate's gains on it and linearizes it with one extra F/T sample. Every linearization is
kept in ``DIR/linearizations`` as it arrives: run again on the same folder, the tune reuses
them (the search itself, from them, takes seconds) and the validation runs already in
``DIR/validation.csv``.

Stages: the wrist's inner PD (``choose_wrist``: scipy's bounded scalar search for the
largest ``tune.wrist_score``), one linearization per wall per candidate; then, at that
omega_pd, a ``tune.Family`` per wall and the differential evolution of ``tune.search`` for
K_PF, K_IF and the position bandwidth (K_Dn kept, ``tune.FORCE_GAINS``); the winner
linearized directly on every wall (the requirements checked on that model, not on the
family's) and simulated, with the scenario's sensors, on the range's corners
(``grinding.analysis.sweep_run.run_case``),
judged against the paper's bounds (``grinding.analysis.bounds.PAPER_BOUNDS``).
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses as dc
import hashlib
import json
import math
import pickle
import sys
import time
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from pydrake.common.yaml import yaml_dump_typed

from grinding.analysis import margins as M
from grinding.analysis import tune as T
from grinding.analysis.metrics import write_json
from grinding.analysis.bounds import PAPER_BOUNDS, within_all
from grinding.analysis.sweep_run import Results, executor, run_case
from grinding.model.operating_point import checked
from grinding.scenario import Scenario, ScenarioError, load_scenario, writable_dir

GAINS = ("K_PF", "K_IF", "K_Dn", "position_bandwidth", "omega_pd")
"""The gains ``grinding tune`` reports and writes (controller fields; omega_pd, the wrist's
inner PD of eq. 19, is controller.wrist's); it chooses all but K_Dn (``tune.FORCE_GAINS``)."""
_CONTACTS = {}
"""A worker's settled contacts, by the wall scenario's digest."""


def gains_of(scenario: Scenario) -> dict:
    """The ``GAINS`` of a checked scenario."""
    c = scenario.controller
    return {"K_PF": c.K_PF, "K_IF": c.K_IF, "K_Dn": c.K_Dn,
            "position_bandwidth": c.position_bandwidth,
            "omega_pd": c.wrist.omega_pd}


def with_gains(scenario: Scenario, gains: dict) -> Scenario:
    """``scenario`` with ``gains`` (``GAINS``; omega_pd is controller.wrist's); omega_i from
    the arm's model again (None), as it depends on the inner PD's gains."""
    c = scenario.controller
    wrist = c.wrist
    if "omega_pd" in gains:
        wrist = dc.replace(wrist, omega_pd=gains["omega_pd"], omega_i=None)
    fields = {k: v for k, v in gains.items() if k != "omega_pd"}
    return dc.replace(scenario, controller=dc.replace(c, wrist=wrist, **fields))


def wall(scenario: Scenario, stiffness: float, curvature) -> Scenario:
    """The wall of the range at ``stiffness`` (factor) and ``curvature`` (1/m; None: the
    scenario's wall), ``controller.wall_curvature_max`` that curvature. (The range's largest
    curvature told on every wall would end the transition c^2 kappa / 2 short of a flatter
    wall, OperatingPoint.d_final, and the seek would close the rest at the ramp's slow
    speed: no settled contact.)"""
    s = dc.replace(scenario, contact=dc.replace(
        scenario.contact, pressure_stiffness=scenario.contact.pressure_stiffness * stiffness))
    if curvature is None:
        return s
    shape = dict(shape="cylinder", radius=1.0 / curvature) if curvature > 0 else dict(shape="flat")
    return dc.replace(s, wall=dc.replace(s.wall, **shape), controller=dc.replace(
        s.controller, wall_curvature_max=curvature))


def linearize_task(wall_yaml: str, gains: dict, extra_delay: int = 1):
    """In a worker: the wall's settled contact (settled once per process) with ``gains``,
    linearized (``grinding.analysis.margins.linear_model``) with ``extra_delay`` F/T
    samples."""
    from threadpoolctl import threadpool_limits

    key = hashlib.sha256(wall_yaml.encode()).hexdigest()
    with threadpool_limits(1):  # small matrices: one BLAS thread per worker
        if key not in _CONTACTS:
            _CONTACTS[key] = M.settle(load_scenario(text=wall_yaml))
        op = _CONTACTS[key]
        return M.linear_model(M.variant(op, with_gains(op.scenario, gains), extra_delay))


class Linearizations:
    """The linearizations asked for, on the executor, kept in ``folder`` as they arrive."""

    def __init__(self, pool, folder: Path, say):
        self.pool, self.folder, self.say = pool, writable_dir(folder), say

    def _path(self, wall_yaml: str, gains: dict) -> Path:
        key = json.dumps([wall_yaml, sorted(gains.items()), M.STEP])
        return self.folder / f"{hashlib.sha256(key.encode()).hexdigest()[:16]}.pkl"

    def get(self, requests: list) -> list:
        """The linearization of each (wall_yaml, gains), from the folder or a task."""
        paths = [self._path(w, g) for w, g in requests]
        todo = {self.pool.submit(linearize_task, w, g): p
                for (w, g), p in zip(requests, paths) if not p.exists()}
        for future in cf.as_completed(todo):
            tmp = todo[future].with_suffix(".tmp")
            tmp.write_bytes(pickle.dumps(future.result()))
            tmp.replace(todo[future])
        if todo:
            self.say(f"{len(todo)} linearization{'s' * (len(todo) > 1)} done "
                     f"({len(requests) - len(todo)} kept)")
        return [pickle.loads(p.read_bytes()) for p in paths]


def choose_wrist(lins: Linearizations, walls: list, gains: dict, period: float) -> tuple:
    """(omega_pd, {omega_pd: score}): the wrist's inner PD (eq. 19, rad/s) in
    ``tune.BOUNDS`` with the largest ``tune.wrist_score`` over the walls (>= 0: the wrist
    loops meet their requirements), by scipy's bounded scalar search in log omega_pd; the
    scenario's unless another scores higher."""
    from scipy.optimize import minimize_scalar

    scores = {}

    def score(w):
        reports = [T.loop_report(lin) for lin in
                   lins.get([(y, {**gains, "omega_pd": w}) for y in walls])]
        scores[w] = T.wrist_score(reports, period)
        return scores[w]

    score(gains["omega_pd"])
    low, high = (math.log(b) for b in T.BOUNDS["omega_pd"])
    minimize_scalar(lambda u: -score(math.exp(u)), bounds=(low, high), method="bounded",
                    options={"xatol": 0.05, "maxiter": 8})
    best = max(scores, key=scores.get)
    return (best if scores[best] > scores[gains["omega_pd"]] else gains["omega_pd"]), scores


def wall_rows(walls: list, lins: list, period: float) -> list:
    """Per wall: its report (``tune.loop_report``) and scaled margins (``tune.slacks``)."""
    rows = []
    for (stiffness, curvature), lin in zip(walls, lins):
        report = T.loop_report(lin)
        rows.append({"stiffness_factor": stiffness, "curvature_per_m": curvature, **report,
                     "scaled_margins": T.slacks(report, period)})
    return rows


def validate(pool, out: Path, tuned: Scenario, corners: list, end_time) -> list:
    """The tuned scenario simulated on each corner wall, with its own sensors, rows in
    validation.csv (kept: a rerun simulates only the corners missing or run with other
    gains), each judged against
    ``PAPER_BOUNDS``."""
    results = Results(out / "validation.csv",
                      ["case", "digest", "stiffness_factor", "curvature_per_m"])
    futures = {}
    for i, (stiffness, curvature, scenario) in enumerate(corners):
        text = yaml_dump_typed(scenario)
        digest = hashlib.sha256(f"{text}{end_time}".encode()).hexdigest()[:16]
        if results.rows.get(i, {}).get("digest") != digest:  # not run, or other gains
            futures[pool.submit(run_case, text, end_time)] = (i, digest, stiffness, curvature)
    for future in cf.as_completed(futures):
        i, digest, stiffness, curvature = futures[future]
        m = future.result()["metrics"]
        results.add({"case": i, "digest": digest, "stiffness_factor": stiffness,
                     "curvature_per_m": curvature,
                     "completed": m["completed"], "failure": m["failure"],
                     **{k: m.get(k) for k in PAPER_BOUNDS}, "cop_offset_max_mm":
                     m.get("cop_offset_max_mm")})
    rows = [results.rows[i] for i in range(len(corners))]
    for row in rows:
        row["within_paper_bounds"] = bool(row["completed"]) and within_all(row, PAPER_BOUNDS)
    return rows


def range_figure(before: list, after: list) -> Figure:
    """The requirements across the range, the scenario's gains against the tuned ones."""
    fig = Figure(figsize=(16, 3.8))
    axes = fig.subplots(1, 5)
    x = [r["stiffness_factor"] for r in before]
    panels = [("force loop phase margin (deg)", lambda r: r["force"]["phase_margin_deg"],
               T.PHASE_MARGIN_DEG),
              ("smallest wrist phase margin (deg)",
               lambda r: min(m["phase_margin_deg"] or np.inf for m in r["wrist"]),
               T.PHASE_MARGIN_DEG),
              ("smallest wrist gain margin (dB)",
               lambda r: min(m["gain_margin_dB"] or np.inf for m in r["wrist"]), T.GAIN_MARGIN_DB),
              ("spectral radius", lambda r: r["spectral_radius"], None),
              ("force bandwidth omega_B (rad/s)", lambda r: r["force"]["bandwidth_rad_s"], None)]
    for ax, (title, value, bound) in zip(axes, panels):
        for rows, label in ((before, "scenario's gains"), (after, "tuned")):
            ax.semilogx(x, [value(r) for r in rows], "-o", label=label)
        if bound is not None:
            ax.axhline(bound, color="r", ls="--", lw=1, label="requirement")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("wall stiffness (x the scenario's)")
        ax.grid(True, which="both", alpha=0.3)
    axes[3].axhline(T.spectral_radius_max(before[0]["period_s"]), color="r", ls="--", lw=1)
    axes[0].legend(fontsize=7)
    fig.suptitle("Requirements with one extra F/T sample", fontsize=10)
    fig.tight_layout()
    return fig


def tune(scenario: Scenario, out, stiffness=(0.1, 100.0), curvature=None, workers=None,
         scheduler=None, end_time=None, maxiter: int = 20, say=print) -> dict:
    """Runs the tune (module docstring) and writes tuned.yaml, tune.json and
    margins_range.png to ``out``; returns tune.json's content."""
    start_time = time.perf_counter()
    out = writable_dir(out)
    base = M.linearization_point(scenario).scenario
    period = base.controller.control_period
    start = gains_of(base)
    factors = T.stiffness_points(*stiffness)
    curvatures = [None] if curvature is None else sorted(set(curvature))
    walls = [(s, c) for s in factors for c in curvatures]
    yamls = [yaml_dump_typed(wall(base, s, c)) for s, c in walls]
    with executor(workers, scheduler) as (pool, description):
        say(f"{len(walls)} wall{'s' * (len(walls) != 1)}, on {description}")
        lins = Linearizations(pool, out / "linearizations", say)
        gain, wrist_scores = choose_wrist(lins, yamls, start, period)
        say(f"wrist omega_pd {gain:.4g} rad/s (the scenario's {start['omega_pd']:.4g})")
        points = T.family_points({**start, "omega_pd": gain})
        families = []
        for w in yamls:
            families.append(T.make_family(points, lins.get([(w, g) for g in points])))
        # Where no inner PD meets the wrist's requirements, the search keeps the wrist's
        # margins at the best one reached (and says the requirements are not met).
        found = T.search(families, points[0], maxiter=maxiter,
                         wrist_floor=min(0.0, wrist_scores[gain]))
        tuned_gains = found["gains"]
        say(f"search: {found['evaluations']} candidates, omega_B {found['bandwidth_rad_s']:.4g}"
            f" rad/s, {'feasible' if found['feasible'] else 'INFEASIBLE'}")
        before = wall_rows(walls, lins.get([(w, start) for w in yamls]), period)
        after = wall_rows(walls, lins.get([(w, tuned_gains) for w in yamls]), period)
        for rows in (before, after):
            for r in rows:
                r["period_s"] = period
        tuned = with_gains(scenario, tuned_gains)
        checked(tuned)  # the loader's checks: tuned.yaml loads
        corners = [(s, c, wall(tuned, s, c)) for s in (factors[0], factors[-1])
                   for c in (curvatures[0], curvatures[-1])]
        corners = list({(s, c): (s, c, w) for s, c, w in corners}.values())
        validation = validate(pool, out, tuned, corners, end_time)
    (out / "tuned.yaml").write_text(yaml_dump_typed(tuned))
    met = all(min(r["scaled_margins"].values()) >= 0 for r in after)
    report = {
        "scenario_gains": start, "tuned_gains": tuned_gains,
        "requirements": {"phase_margin_deg": T.PHASE_MARGIN_DEG,
                         "gain_margin_dB": T.GAIN_MARGIN_DB,
                         "spectral_radius_max": T.spectral_radius_max(period),
                         "extra_ft_delay_samples": 1, "source": T.__doc__.split("\n\n")[1]},
        "objective": {"name": "smallest force bandwidth omega_B over the walls (rad/s)",
                      "scenario": min(r["force"]["bandwidth_rad_s"] for r in before),
                      "tuned": min(r["force"]["bandwidth_rad_s"] for r in after)},
        "requirements_met": {"scenario": all(min(r["scaled_margins"].values()) >= 0
                                             for r in before), "tuned": met},
        "walls": {"scenario": before, "tuned": after},
        "search": {**found, "wrist_omega_pd_scores": wrist_scores},
        "validation": validation, "seconds": time.perf_counter() - start_time,
    }
    write_json(report, out / "tune.json")
    range_figure(before, after).savefig(out / "margins_range.png", dpi=110)
    return report


def tune_command(scenario: Scenario, out, stiffness="0.1:100", curvature=None, workers=None,
                 scheduler=None, end_time=None, say=None) -> int:
    """What ``grinding tune`` runs: 0 when the tuned gains meet every requirement on every
    wall and every validation run is within the paper's bounds, 1 otherwise, 130 when
    interrupted (the same command resumes)."""
    if workers is not None and scheduler is not None:
        raise ScenarioError("--workers is for the local pool; with --scheduler the cluster's "
                            "workers run the tasks")
    low, high = T.parse_range("--stiffness", stiffness)
    if low <= 0:
        raise ScenarioError(f"--stiffness {stiffness!r}: factors are > 0")
    curvatures = None
    if curvature is not None:
        curvatures = list(T.parse_range("--curvature", curvature))

    if say is None:
        def say(message):
            print(f"tune: {message}", file=sys.stderr, flush=True)

    from threadpoolctl import threadpool_limits

    try:
        with threadpool_limits(1):  # the search's ~70-state matrices: one BLAS thread
            report = tune(scenario, out, (low, high), curvatures, workers,
                          scheduler, end_time, say=say)
    except KeyboardInterrupt:
        say(f"interrupted; the linearizations are kept in {out}, the same command resumes")
        return 130
    g, s = report["tuned_gains"], report["scenario_gains"]
    print(f"tune -> {out}/tune.json, {out}/tuned.yaml: " + ", ".join(
        f"{k} {s[k]:.4g} -> {g[k]:.4g}" for k in GAINS))
    ok = report["requirements_met"]["tuned"] and all(
        r["within_paper_bounds"] for r in report["validation"])
    return 0 if ok else 1


__all__ = ["GAINS", "Linearizations", "gains_of", "linearize_task",
           "choose_wrist", "range_figure", "tune", "tune_command", "validate", "wall", "wall_rows",
           "with_gains"]
