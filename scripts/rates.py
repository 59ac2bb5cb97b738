"""The paper's metrics and the stability margins at the rates of real robot interfaces.

Run: .venv/bin/python scripts/rates.py [--periods 1 2 4] [--out DIR] [--workers 2]
[--no-margins]

For each controller period h (ms; the robot's cycle over LCM is the same: one command per
cycle) and each set of sensors (``ideal``: the paper's scenario; ``realistic``:
grinding/scenarios/realistic_sensors.yaml), the scenario with ``controller.control_period``
= h and the F/T sensor's sample period the larger of its own and h (an interface at that
rate delivers the F/T at it); the plant keeps its own time step (1 ms), so each command is
held for h / time_step plant steps. Every gain and check the operating point derives from
the period follows it. Prints one table of the paper's metrics (one closed-loop run each,
the full path) and one of ``grinding margins``' figures (the loop linearized in contact),
and writes both to ``--out``/rates.md and rates.json.
"""

import argparse
import dataclasses as dc
import json
import math
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SENSORS = {"ideal": None, "realistic": ROOT / "grinding" / "scenarios" / "realistic_sensors.yaml"}
METRICS = ("completed", "impact_force_overshoot_N", "peak_normal_force_N", "force_error_max_N",
           "force_error_rms_N", "position_error_free_max_mm", "position_error_contact_max_mm",
           "cop_offset_max_mm", "tool_tilt_error_max_deg")
"""The columns of the metrics table (metrics.json's names)."""


def at_period(scenario, period_s: float):
    """``scenario`` with the controller (and the robot's cycle) at ``period_s``, the F/T
    sensor sampled no faster than that."""
    ft = scenario.sensors.force_torque
    sensors = dc.replace(scenario.sensors, force_torque=dc.replace(
        ft, sample_period=max(ft.sample_period, period_s)))
    return dc.replace(scenario, sensors=sensors,
                      controller=dc.replace(scenario.controller, control_period=period_s))


def case(job) -> dict:
    """One (sensors, period ms, with margins) case: its metrics and margins."""
    sensors, period_ms, with_margins = job
    from grinding.analysis.metrics import compute_metrics
    from grinding.model.operating_point import checked
    from grinding.scenario import load_scenario
    from grinding.simulate import simulate

    scenario = checked(at_period(load_scenario(SENSORS[sensors]), 1e-3 * period_ms))
    start = time.perf_counter()
    metrics = compute_metrics(simulate(scenario))
    row = {"sensors": sensors, "period_ms": period_ms, "run_s": time.perf_counter() - start,
           "metrics": {name: metrics[name] for name in METRICS}}
    if with_margins:
        from grinding.analysis.margins_report import run as margins

        with tempfile.TemporaryDirectory() as out:
            report = margins(scenario, Path(out), say=lambda message: None)
        force, wrist = report["loops"]["force"], report["loops"]["wrist"]
        row["margins"] = {
            "spectral_radius": report["eigenvalues"]["spectral_radius"],
            "force_phase_margin_deg": force["phase_margin_deg"],
            "force_crossover_rad_s": force["gain_crossover_rad_s"],
            "force_gain_margin_dB": force["gain_margin_dB"],
            "wrist_phase_margin_min_deg": min(
                (w["phase_margin_deg"] for w in wrist if w["phase_margin_deg"] is not None),
                default=None),  # None: no gain crossover on any wrist axis
            "largest_stable_K_PF": report["boundaries"]["as_simulated"]["K_PF"]}
    return row


def fmt(value) -> str:
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, float) and not math.isfinite(value):
        return "nan"
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def tables(rows) -> str:
    lines = ["| sensors | h (ms) | " + " | ".join(METRICS) + " |",
             "|---|---|" + "---|" * len(METRICS)]
    lines += [f"| {r['sensors']} | {r['period_ms']:g} | "
              + " | ".join(fmt(r["metrics"][m]) for m in METRICS) + " |" for r in rows]
    with_margins = [r for r in rows if "margins" in r]
    if with_margins:
        names = list(with_margins[0]["margins"])
        lines += ["", "| sensors | h (ms) | " + " | ".join(names) + " |",
                  "|---|---|" + "---|" * len(names)]
        lines += [f"| {r['sensors']} | {r['period_ms']:g} | "
                  + " | ".join(fmt(r["margins"][n]) for n in names) + " |"
                  for r in with_margins]
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=float, nargs="+", default=[1.0, 2.0, 4.0],
                        help="controller periods, ms (default 1 2 4)")
    parser.add_argument("--out", default="rates", help="folder for rates.md and rates.json")
    parser.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    parser.add_argument("--no-margins", action="store_true", help="the metrics only")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    jobs = [(sensors, period, not args.no_margins) for sensors in SENSORS
            for period in args.periods]
    from grinding.analysis.sweep_run import executor

    with executor(max(1, min(args.workers, len(jobs)))) as (pool, _):
        rows = []
        for row in pool.map(case, jobs):  # in the order asked
            rows.append(row)
            print(f"{row['sensors']} at {row['period_ms']:g} ms: run {row['run_s']:.0f} s",
                  file=sys.stderr, flush=True)
    text = tables(rows)
    print(text)
    (out / "rates.md").write_text(text + "\n")
    (out / "rates.json").write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
