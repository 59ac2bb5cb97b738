"""The shipped area walls with ideal and with realistic sensors: coverage, force, centre of
pressure, tilt, depths and the time to cover, one full run per wall, sensor set and seed.

Run: .venv/bin/python scripts/walls_table.py [--walls NAME ...] [--sensors ideal realistic]
[--seeds 0 ...] [--out DIR] [--workers 2] [--logs]

Each case is ``grinding run NAME --no-reference`` (the wall's file of grinding/scenarios/),
with ``realistic`` the sensors of grinding/scenarios/realistic_sensors.yaml in place of the
ideal ones, at the seed given. A finished case is kept in ``--out``/cases/ and not run
again (a killed table resumes); the table goes to ``--out``/walls.md and walls.json and to
stdout, its short form (the README's columns) to walls_short.md. ``--logs`` also writes the
logs of each case it runs (``grinding run``'s logs.npz) to ``--out``/logs/WALL_SENSORS_SEED.npz.
Targets (bold where met): coverage >= 0.98 at the task's target depth; force error <= 2 N, centre of pressure
<= 10 mm and tilt <= 2 deg over the whole contact; no cell inside the area deeper than
3 x the target depth, none beside it deeper than 2 x. The ramp: from the first contact to
F_d at the task's force. The time to cover per m^2 of the area, and against flat_area's
with the same sensors and seed (when it is in the table). The re-pass rounds the
controller's removal estimate asked for, and that estimate against the ground truth per
cell of its grid (``grinding.analysis.removal_check``).
"""

import argparse
import concurrent.futures as cf
import dataclasses as dc
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "grinding" / "scenarios"
WALLS = ("flat_area", "wavy_wall", "dome", "inside_corner", "outside_corner", "pipe_wall",
         "window_reveal")
SENSORS = ("ideal", "realistic")


def scenario_of(wall: str, sensors: str, seed: int):
    """The wall's scenario with the sensors and the seed asked, checked."""
    from grinding.model.operating_point import checked
    from grinding.scenario import load_scenario

    scenario = load_scenario(SCENARIOS / f"{wall}.yaml")
    if sensors == "realistic":
        realistic = load_scenario(SCENARIOS / "realistic_sensors.yaml")
        scenario = dc.replace(scenario, sensors=realistic.sensors)
    return checked(dc.replace(scenario, seed=seed))


def case(job) -> dict:
    """One (wall, sensors, seed, logs): the table's figures from its metrics and logs; the
    logs also into the folder ``logs`` as WALL_SENSORS_SEED.npz unless it is None."""
    wall, sensors, seed, logs = job
    from grinding.analysis.metrics import compute_metrics
    from grinding.simulate import save_logs, simulate

    scenario = scenario_of(wall, sensors, seed)
    start = time.perf_counter()
    run = simulate(scenario)
    if logs is not None:
        save_logs(run, Path(logs) / f"{wall}_{sensors}_{seed}.npz")
    m = compute_metrics(run)
    task, windows, removal = scenario.task, m["contact_windows"], m.get("removal") or {}
    t, t_impact, f_d = run.t, run.logs["t_impact"][:, 0], run.logs["f_d"][:, 0]
    touched = np.flatnonzero(np.isfinite(t_impact))
    up = np.flatnonzero((f_d >= task.force - 1e-9) & (t >= t[touched[0]])) \
        if touched.size else np.array([], int)
    area = float(np.linalg.norm(np.cross(task.area.along, task.area.across)))
    return {
        "wall": wall, "sensors": sensors, "seed": seed, "run_s": time.perf_counter() - start,
        "completed": m["completed"], "failure": m["failure"], "safe_stop": m["safe_stop"],
        "target_depth_mm": 1e3 * task.target_depth, "area_m2": area,
        "coverage": removal.get("coverage"),
        "force_error_contact_max_N": m["force_error_contact_max_N"],
        "force_error_ramp_max_N": windows["ramp"]["force_error_max_N"],
        "force_error_steady_max_N": windows["steady"]["force_error_max_N"],
        "cop_contact_max_mm": m["cop_contact_max_mm"],
        "cop_ramp_max_mm": windows["ramp"]["cop_max_mm"],
        "cop_steady_max_mm": windows["steady"]["cop_max_mm"],
        "tilt_contact_max_deg": m["tool_tilt_contact_max_deg"],
        "depth_max_in_area_mm": removal.get("depth_max_in_area_mm"),
        "depth_max_beside_mm": removal.get("depth_max_outside_area_mm"),
        "ramp_s": float(t[up[0]] - t[touched[0]]) if up.size else None,
        "time_to_cover_s": removal.get("time_to_cover_s"),
        "repass_rounds": removal.get("repass_rounds"),
        "estimate_error_mean_abs_mm": removal.get("estimate_error_mean_abs_mm"),
        "estimate_error_max_abs_mm": removal.get("estimate_error_max_abs_mm"),
        "estimate_misjudged_cells": removal.get("estimate_misjudged_cells"),
    }


def _f(value, digits=2) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _met(text: str, ok) -> str:
    return f"**{text}**" if ok else text


def _le(value, bound) -> bool:
    return value is not None and value <= bound


def _coverage(r) -> str:
    return _met(_f(r["coverage"], 3), (r["coverage"] or 0) >= 0.98)


def _tilt(r) -> str:
    return _met(_f(r["tilt_contact_max_deg"]), _le(r["tilt_contact_max_deg"], 2.0))


def _beside(r) -> str:
    return _met(_f(r["depth_max_beside_mm"]),
                _le(r["depth_max_beside_mm"], 2 * r["target_depth_mm"]))


COLUMNS = (
    ("coverage", _coverage),
    ("force error max (N): contact (ramp, steady)", lambda r: _met(
        _f(r["force_error_contact_max_N"]), _le(r["force_error_contact_max_N"], 2.0))
     + f" ({_f(r['force_error_ramp_max_N'])}, {_f(r['force_error_steady_max_N'])})"),
    ("centre of pressure max (mm): ramp / steady", lambda r: " / ".join(
        _met(_f(r[k], 1), _le(r[k], 10.0)) for k in ("cop_ramp_max_mm", "cop_steady_max_mm"))),
    ("tilt max (deg)", _tilt),
    ("depth max in / beside (mm)", lambda r: " / ".join((
        _met(_f(r["depth_max_in_area_mm"]), _le(r["depth_max_in_area_mm"],
                                                3 * r["target_depth_mm"])),
        _beside(r)))),
    ("ramp (s)", lambda r: _f(r["ramp_s"])),
    ("time to cover (s; per m^2, against flat_area's)", lambda r: _f(r["time_to_cover_s"], 1)
     + (f" ({r['per_m2']:.0f} s/m^2" + (f", {r['against_flat']:.2f}x" if r["against_flat"]
                                        else "") + ")" if r["per_m2"] else "")),
    ("re-pass rounds", lambda r: "-" if r["repass_rounds"] is None else str(r["repass_rounds"])),
    ("estimate vs truth (mm): mean / max error, cells misjudged", lambda r: "-"
     if r["estimate_error_mean_abs_mm"] is None else
     f"{r['estimate_error_mean_abs_mm']:.2f} / {r['estimate_error_max_abs_mm']:.2f}, "
     f"{100 * r['estimate_misjudged_cells']:.0f} %"),
    ("run", lambda r: "ok" if r["completed"] else (r["safe_stop"] or r["failure"] or "stopped")),
)
"""The table's columns after the wall and the sensors: a name and the cell of a case."""


SHORT = (
    ("coverage", _coverage),
    ("force error max (N)", lambda r: _met(_f(r["force_error_contact_max_N"]),
                                           _le(r["force_error_contact_max_N"], 2.0))),
    ("centre of pressure max (mm)", lambda r: _met(_f(r["cop_contact_max_mm"], 1),
                                                    _le(r["cop_contact_max_mm"], 10.0))),
    ("tilt max (deg)", _tilt),
    ("deepest cut beside the area (mm)", _beside),
    ("time to cover, against flat_area's", lambda r: "-" if not r["against_flat"]
     else f"{r['against_flat']:.2f}x"),
)
"""The README's columns, each cell ideal / realistic sensors."""


def short_table(rows: list) -> str:
    """The README's table: one line per wall of ``rows`` (``table``'s, seed 0), each cell
    the ideal and the realistic sensors' figure."""
    by = {(r["wall"], r["sensors"]): r for r in rows if r["seed"] == rows[0]["seed"]}
    walls = list(dict.fromkeys(r["wall"] for r in rows))
    lines = ["| wall (ideal / realistic sensors) | " + " | ".join(n for n, _ in SHORT) + " |",
             "|---|" + "---|" * len(SHORT)]
    for wall in walls:
        cells = [" / ".join(cell(by[wall, s]) if (wall, s) in by else "-" for s in SENSORS)
                 for _, cell in SHORT]
        lines.append(f"| {wall} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def table(rows: list) -> str:
    """The markdown table of ``rows`` (``case``'s), one line each; bold where met."""
    for r in rows:
        r["per_m2"] = r["time_to_cover_s"] / r["area_m2"] if r["time_to_cover_s"] else None
    flat = {(r["sensors"], r["seed"]): r["per_m2"] for r in rows if r["wall"] == "flat_area"}
    for r in rows:
        reference = flat.get((r["sensors"], r["seed"]))
        r["against_flat"] = r["per_m2"] / reference if r["per_m2"] and reference else None
    lines = ["| wall | sensors | seed | " + " | ".join(name for name, _ in COLUMNS) + " |",
             "|---|---|---|" + "---|" * len(COLUMNS)]
    lines += [f"| {r['wall']} | {r['sensors']} | {r['seed']} | "
              + " | ".join(cell(r) for _, cell in COLUMNS) + " |" for r in rows]
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--walls", nargs="+", default=list(WALLS), choices=WALLS,
                        metavar="NAME", help=f"walls (default all: {' '.join(WALLS)})")
    parser.add_argument("--sensors", nargs="+", default=list(SENSORS), choices=SENSORS,
                        help="sensor sets (default both)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0], help="seeds (default 0)")
    parser.add_argument("--out", default="walls", help="folder for the cases and the table")
    parser.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    parser.add_argument("--logs", action="store_true",
                        help="also write each case run's logs.npz into --out/logs/")
    args = parser.parse_args()
    cases = Path(args.out) / "cases"
    cases.mkdir(parents=True, exist_ok=True)
    logs = Path(args.out) / "logs" if args.logs else None
    if logs is not None:
        logs.mkdir(exist_ok=True)
    jobs = [(w, s, seed) for w in args.walls for s in args.sensors for seed in args.seeds]
    path = {job: cases / f"{job[0]}_{job[1]}_{job[2]}.json" for job in jobs}
    todo = [job for job in jobs if not path[job].is_file()]
    from grinding.analysis.sweep_run import executor

    with executor(max(1, min(args.workers, len(todo) or 1))) as (pool, _):
        for future in cf.as_completed([pool.submit(case, job + (logs,)) for job in todo]):
            row = future.result()
            job = (row["wall"], row["sensors"], row["seed"])
            path[job].write_text(json.dumps(row, indent=1))
            print(f"{job[0]}, {job[1]}, seed {job[2]}: run {row['run_s']:.0f} s",
                  file=sys.stderr, flush=True)
    rows = [json.loads(path[job].read_text()) for job in jobs]
    text = table(rows)
    print(text)
    (Path(args.out) / "walls.md").write_text(text + "\n")
    (Path(args.out) / "walls_short.md").write_text(short_table(rows) + "\n")
    (Path(args.out) / "walls.json").write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
