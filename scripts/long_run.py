"""The long run: ~80 s grinding a ten-pass raster, checked for drift and memory.

    python scripts/long_run.py [SCENARIO] [--window S] [--end S]

Runs SCENARIO (default ``grinding/scenarios/long_raster.yaml``: 0.6 x 0.54 m of the paper's
wall, ten passes 60 mm apart at 0.1 m/s) once and prints, per window of simulated time:

- over the steady grinding in it (``grinding.analysis.metrics.windows``), each headline signal's
  maximum against its bound: the force error (2 N, the paper's Sec. III, Fig. 12b), the
  position error along the wall in contact (5 mm, Fig. 8), the centre of pressure's offset
  (10 mm, the project's "near the centre", tests/test_closed_loop.py), the tool's tilt (2
  deg, the same file) and joint 4's roll from its angle at the first contact (bounded by
  that angle's margin to joint 4's nearest limit);
- every discrete state of every controller block (``block[group]``), the largest |entry|
  sampled each simulated second: an integral that winds up shows as growth;
- memory: the process's resident set less the logger's samples (its storage is reserved
  for the whole run up front, so its pages fill at (width + 1) x 8 bytes a sample).

Then each headline signal's trend, the least-squares slope of its window maxima after the
first window, and how long the run would go on at that slope before the last window's
value reached the bound. Exit 0 when the run completed within every bound, 1 otherwise.
"""

import argparse
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from grinding.analysis.metrics import contact_signal, force_error, tangential, windows
from grinding.model.operating_point import operating_point
from grinding.scenario import ScenarioError, load_scenario
from grinding.simulate import advance, collect, duration, make_simulator

DEFAULT = Path(__file__).resolve().parents[1] / "grinding/scenarios/long_raster.yaml"
BOUNDS = {  # name: (unit, bound or None for joint 4's, which comes from the run)
    "force error": ("N", 2.0),
    "position error": ("mm", 5.0),
    "CoP offset": ("mm", 10.0),
    "tool tilt": ("deg", 2.0),
    "joint 4 roll": ("rad", None),
}
PAGE = os.sysconf("SC_PAGE_SIZE")


def resident_bytes() -> int:
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * PAGE


class Probe:
    """``advance``'s progress callback: each simulated second, every controller block's
    discrete state (max |entry| per group) and the memory less the logger's samples."""

    def __init__(self, built, context, width: int):
        self.context, self.width = context, width
        self.log = built.logger.FindLog(context)
        self.blocks = [b for b in built.controller.GetSystems()
                       if b.num_discrete_state_groups() > 0]
        self.t, self.states, self.memory = [], [], []
        self.next_t = 1.0

    def __call__(self, t, end_time):
        if t + 1e-9 < self.next_t and t < end_time:
            return
        row = {}
        for block in self.blocks:
            sub = block.GetMyContextFromRoot(self.context)
            for i in range(block.num_discrete_state_groups()):
                value = np.abs(sub.get_discrete_state(i).value())
                value = value[np.isfinite(value)]  # NaN marks "not yet" (t_impact, ...)
                row[f"{block.get_name()}[{i}]"] = float(np.max(value)) if value.size \
                    else math.nan
        log_bytes = self.log.num_samples() * (self.width + 1) * 8
        self.t.append(min(self.next_t, t))  # t adds up 0.05 s steps: 1.0000000000000002
        self.next_t += 1.0
        self.states.append(row)
        self.memory.append((resident_bytes() - log_bytes) / 2**20)


def headline(run) -> tuple:
    """(name -> (samples,) of the headline signals, NaN outside the steady grinding;
    joint 4's margin to its nearest limit at the first contact, rad)."""
    w = windows(run)
    steady = w["steady"]
    q4 = run.logs["arm_state"][:, 3]
    q4_contact = q4[np.argmax(w["contact"])] if w["contact"].any() else q4[0]
    arm = run.op.joint_limits
    margin_4 = min(q4_contact - arm["lower"][3], arm["upper"][3] - q4_contact)
    e_p = tangential(run.logs["r_d"] - run.logs["p_tcp"], run.logs["x_tool"])
    values = {
        "force error": np.abs(force_error(run)),
        "position error": 1e3 * np.linalg.norm(e_p, axis=1),
        "CoP offset": 1e3 * np.hypot(contact_signal(run, "cop_y"),
                                     contact_signal(run, "cop_z")),
        "tool tilt": np.degrees(contact_signal(run, "tilt")),
        "joint 4 roll": np.abs(q4 - q4_contact),
    }
    return {name: np.where(steady, v, np.nan) for name, v in values.items()}, margin_4


def window_max(t, x, edges) -> list:
    """The largest finite x in each window (a, b] of ``edges`` (NaN where none)."""
    out = []
    for a, b in zip(edges[:-1], edges[1:]):
        part = x[(t > a) & (t <= b)]
        part = part[np.isfinite(part)]
        out.append(float(np.max(part)) if part.size else math.nan)
    return out


def trend(edges, maxima, bound) -> tuple:
    """(slope per s, s to reach the bound from the last window at that slope: inf if
    not rising) over the windows after the first that have a value."""
    mid = 0.5 * (np.asarray(edges[:-1]) + np.asarray(edges[1:]))
    y = np.asarray(maxima)
    keep = np.isfinite(y)
    keep[0] = False
    if keep.sum() < 2:
        return math.nan, math.nan
    slope = float(np.polyfit(mid[keep], y[keep], 1)[0])
    last = y[keep][-1]
    return slope, (bound - last) / slope if slope > 0 else math.inf


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default=str(DEFAULT))
    parser.add_argument("--window", type=float, default=10.0, help="s of simulated time")
    parser.add_argument("--end", type=float, default=None, help="s (default: the path's end)")
    args = parser.parse_args(argv)
    try:
        op = operating_point(load_scenario(args.scenario))
    except ScenarioError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    if not (args.window > 0 and (args.end is None or args.end > 0)):
        print("error: --window and --end must be > 0 s", file=sys.stderr)
        return 2
    end = duration(op) if args.end is None else args.end
    built, simulator = make_simulator(op)
    context = simulator.get_context()
    period = op.scenario.controller.control_period
    log = built.logger.FindMutableLog(simulator.get_mutable_context())
    log.Reserve(int(math.ceil(end / period)) + 2)
    probe = Probe(built, context, log.get_input_size())
    start = time.perf_counter()
    failure = advance(simulator, end, probe)
    run = collect(op, built, context, time.perf_counter() - start, failure)

    edges = list(np.arange(0.0, run.t[-1] - 1e-9, args.window)) + [run.t[-1]]
    signals, margin_4 = headline(run)
    bounds = {name: (unit, margin_4 if bound is None else bound)
              for name, (unit, bound) in BOUNDS.items()}
    print(f"{args.scenario}: {run.t[-1]:.2f} s simulated in {run.wall_time_s:.0f} s "
          f"(real-time factor {run.t[-1] / run.wall_time_s:.2f})"
          + (f"; FAILED: {failure}" if failure else ""))
    heads = [f"{a:.0f}-{b:.0f} s" for a, b in zip(edges[:-1], edges[1:])]
    print("\nwindow maxima over the steady grinding (bound; trend over windows 2-)")
    print(f"{'':26s}" + "".join(f"{h:>10s}" for h in heads) + "   slope /s  s to bound")
    ok = failure is None
    for name, (unit, bound) in bounds.items():
        maxima = window_max(run.t, signals[name], edges)
        slope, to_bound = trend(edges, maxima, bound)
        ok &= all(not (m > bound) for m in maxima)
        label = f"{name} ({unit}, {bound:.3g})"
        print(f"{label:26s}" + "".join(f"{m:10.3g}" for m in maxima)
              + f"{slope:11.2g}{to_bound:12.3g}")
    t_probe = np.array(probe.t)
    print("\ncontroller states, max |entry| sampled each second, window maxima")
    for key in probe.states[0]:
        series = np.array([row[key] for row in probe.states])
        print(f"{key:32s}" + "".join(f"{m:10.3g}"
                                     for m in window_max(t_probe, series, edges)))
    memory = np.array(probe.memory)
    print("\nresident memory less the log (MiB), each window's last sample: "
          + " ".join(f"{m:.1f}" for m in window_last(t_probe, memory, edges)))
    print(f"log: {log.num_samples()} samples of {log.get_input_size()} values "
          f"({log.num_samples() * (log.get_input_size() + 1) * 8 / 2**20:.0f} MiB)")
    print("within every bound" if ok else "NOT within every bound")
    return 0 if ok else 1


def window_last(t, x, edges) -> list:
    """The last x in each window (a, b] of ``edges`` (NaN where none)."""
    inside = [(t > a) & (t <= b) for a, b in zip(edges[:-1], edges[1:])]
    return [float(x[m][-1]) if m.any() else math.nan for m in inside]


if __name__ == "__main__":
    sys.exit(main())
