"""The three arms on three walls, full runs: the table "The arms" of docs/results.md.

Run: PYTHONPATH=. python benchmarks/arms.py [--end-time S]

For each arm (grinding/scenarios/paper.yaml: the project's arm;
grinding/scenarios/kuka_kr16_2_paper.yaml: a KUKA KR 16-2; kuka_kr6_r900_paper.yaml: a KUKA
KR 6 R900 sixx, 0.9 m reach) on the flat wall, the 10 degree wall (scenarios/tilted_wall.yaml merged on)
and the 1 m column (scenarios/curved_wall.yaml), seed 0, it prints the headline metrics
against the paper's bounds, with the gains each arm's model gave (grinding.model.checks) and the
wall time. Six runs, one after another (about 3 minutes on a quiet 2-core machine).
"""

import argparse
import time
from pathlib import Path

from grinding.analysis.bounds import BOUNDS
from grinding.model.operating_point import checked
from grinding.analysis.faults import Fault, apply_fault
from grinding.analysis.metrics import compute_metrics
from grinding.scenario import load_scenario
from grinding.simulate import simulate

SCENARIOS = Path(__file__).resolve().parents[1] / "grinding" / "scenarios"
ARMS = {"project arm": "paper.yaml", "KUKA KR 16-2": "kuka_kr16_2_paper.yaml",
        "KUKA KR 6 R900": "kuka_kr6_r900_paper.yaml"}
WALLS = {"flat": "", "10 deg": "tilted_wall.yaml", "1 m column": "curved_wall.yaml"}
ROWS = (("t_contact_s", "t_contact (s)"), ("impact_force_overshoot_N", "impact overshoot (N)"),
        ("force_error_max_N", "force error max (N)"), ("force_error_rms_N", "force error RMS (N)"),
        ("position_error_free_max_mm", "position error free (mm)"),
        ("position_error_contact_max_mm", "position error contact (mm)"),
        ("cop_offset_max_mm", "centre of pressure (mm)"), ("tool_tilt_error_max_deg",
                                                          "tool tilt (deg)"))


def scenario(arm: str, wall: str):
    base = load_scenario(SCENARIOS / ARMS[arm])
    return base if not WALLS[wall] else apply_fault(
        base, Fault(wall, wall, "", 0.0, 0.0, base=WALLS[wall]))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--end-time", type=float, default=None)
    parser.add_argument("--arm", choices=list(ARMS), default=None)
    args = parser.parse_args()
    columns, notes = {}, []
    for arm in [args.arm] if args.arm else ARMS:
        for wall in WALLS:
            s = checked(scenario(arm, wall))
            start = time.perf_counter()
            run = simulate(s, end_time=args.end_time)
            columns[f"{arm}, {wall}"] = compute_metrics(run)
            notes.append(f"{arm}, {wall}: {time.perf_counter() - start:.0f} s of wall time, "
                         f"failure {run.failure}; K_Dn = {s.controller.K_Dn:.1f} 1/s, "
                         f"omega_i = {s.controller.wrist.omega_i:.2f} rad/s, q0 = "
                         + ", ".join(f"{q:.4f}" for q in s.arm.q0))
    print("| | " + " | ".join(columns) + " | bound |")
    print("|---|" + "---|" * (len(columns) + 1))
    for key, title in ROWS:
        bound = BOUNDS[key][0] if key in BOUNDS else None
        print(f"| {title} | " + " | ".join(f"{m[key]:.3g}" for m in columns.values())
              + f" | {'' if bound is None else f'<= {bound:g}'} |")
    print("\n".join(notes))


if __name__ == "__main__":
    main()
