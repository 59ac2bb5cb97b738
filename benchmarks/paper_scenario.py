"""Times the paper's scenario and shows where the time goes (plant against controller).

Run: .venv/bin/python benchmarks/paper_scenario.py [--end 4.0]
Prints sim time, wall time, real-time factor and a profile split by module.
"""

import argparse
import cProfile
import pstats

from grinding.scenario import Scenario
from grinding.simulate import duration, simulate


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--end", type=float, default=None, help="simulated seconds")
    args = parser.parse_args()
    scenario = Scenario()
    end = args.end or duration(scenario)
    profile = cProfile.Profile()
    profile.enable()
    run = simulate(scenario, end_time=end)
    profile.disable()
    print(f"sim time {run.t[-1]:.2f} s, wall time {run.wall_time_s:.2f} s, "
          f"real-time factor {run.t[-1] / run.wall_time_s:.3f}")
    stats = pstats.Stats(profile)
    total = sum(s[3] for s in stats.stats.values() if s[3] == s[3])  # noqa
    groups = {}
    for (file, _, name), (_, _, tottime, _, _) in stats.stats.items():
        key = ("grinding/systems" if "grinding/systems" in file else
               "grinding/plant (sensors, process)" if "grinding/plant" in file else
               "drake (plant, SAP similar, hydroelastic) and numpy" if file.startswith("~") or
               "site-packages" in file else "other")
        groups[key] = groups.get(key, 0.0) + tottime
    whole = sum(groups.values())
    for key, seconds in sorted(groups.items(), key=lambda kv: -kv[1]):
        print(f"  {key:45s} {seconds:7.2f} s  {100 * seconds / whole:5.1f} %")
    print("top functions by own time:")
    stats.sort_stats("tottime").print_stats(8)


if __name__ == "__main__":
    main()
