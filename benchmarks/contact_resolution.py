"""The plant floor against the accuracy it buys: the disc's mesh resolution hint.

Run: .venv/bin/python benchmarks/contact_resolution.py [--hints 0.01 0.02 0.03 0.05]
                                                        [--end 4.5]

For each hint, the paper's scenario to ``--end`` s (the approach, the impact, the ramp and
the start of the sliding): the plant floor's ms per 1 ms step in contact (``realtime.py``'s
C++ hold at the same hint), the closed loop's, and the metrics the hint could cost:
impact overshoot, force error max / RMS in the steady window, centre of pressure offset.
"""

import argparse
import dataclasses as dc

from grinding.model.operating_point import checked
from grinding.analysis.metrics import compute_metrics
from grinding.scenario import Scenario
from grinding.simulate import simulate

import realtime


def with_hint(scenario: Scenario, hint: float) -> Scenario:
    return dc.replace(scenario, contact=dc.replace(scenario.contact,
                                                   disc_resolution_hint=hint))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hints", type=float, nargs="+", default=[0.01, 0.02, 0.03, 0.05],
                        help="disc mesh resolution hints, m")
    parser.add_argument("--end", type=float, default=4.5, help="simulated seconds per run")
    args = parser.parse_args()
    print(f"{'hint (m)':>9s} {'floor ms/step':>14s} {'loop ms/step':>13s} {'overshoot N':>12s} "
          f"{'F err max N':>12s} {'F err rms N':>12s} {'CoP mm':>7s}")
    for hint in args.hints:
        scenario = checked(with_hint(Scenario(), hint))
        loop, q = realtime.closed_loop(scenario)
        floor, _, _ = realtime.held(realtime.floor_diagram, scenario, q)
        costs = realtime.take_turns({"floor": floor, "loop": loop}, 1.0)
        m = compute_metrics(simulate(scenario, end_time=args.end))
        median = {name: sorted(c)[len(c) // 2] for name, c in costs.items()}
        print(f"{hint:9.3f} {median['floor']:14.3f} {median['loop']:13.3f} "
              f"{m['impact_force_overshoot_N']:12.2f} {m['force_error_max_N']:12.3f} "
              f"{m['force_error_rms_N']:12.3f} {m['cop_offset_max_mm']:7.2f}")


if __name__ == "__main__":
    main()
