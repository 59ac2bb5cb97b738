"""The soak: ``grinding robot`` and ``grinding control`` live for minutes of wall clock on
the long raster, repeated.

Run: .venv/bin/python scripts/soak.py [--minutes 10] [--rate R] [--out DIR]

The path of grinding/scenarios/long_raster.yaml (ten passes over 0.6 x 0.54 m, ~80 s at
0.1 m/s), ground forth and back as often as the run needs: ``--minutes`` of wall clock at
the real-time rate R (``bridge.real_time_rate``, default 1) is 60 R ``--minutes`` simulated
seconds. The two sides run as ``benchmarks/live.py`` runs them (the robot in this process,
the controller in a child, on zmq://127.0.0.1; the run is bounded: each side stops at the
end time, and the watchdogs stop a side whose peer is gone). Prints:

- watchdog trips and late commands (robot cycles that applied a command older than the
  status of the cycle before), both exit codes;
- the status-to-command latency, p50, p99 and max, and each side's CPU per cycle;
- memory: each process's resident set sampled every ``--every`` s of wall clock, less
  what its logger holds (one row of its logged signals a cycle, known from its logs), as
  the least-squares slope over the run (MB per minute) and the first and last values.
"""

import argparse
import dataclasses as dc
import math
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from live import (Instruments, cycle_cpu_ms, late_commands, latencies_ms,  # noqa: E402
                  recorded, summary, tripped)
from lcm_rigs import free_port_pair  # noqa: E402 (live puts tests/ on the path)

RASTER = ROOT / "grinding" / "scenarios" / "long_raster.yaml"
PAGE = os.sysconf("SC_PAGE_SIZE")
WAIT_AFTER_S = 120.0
"""s of wall clock the controller may run on after the robot has stopped."""


def repeated_raster(op, seconds: float):
    """``op``'s scenario (the long raster) with its path ground forth and back until it
    lasts ``seconds``: the approach, then the passes, back along them, and so on."""
    from grinding.diagram import make_trajectory
    from grinding.planning import raster

    task = op.scenario.task
    points, dwell = raster.path(task, op.p_start)
    first = len(points) - 2 * len(raster.passes(task.area, task.pass_spacing, task.overlap))
    once = make_trajectory(op).duration()
    forth, back = points[first:], points[first:][::-1]
    path, laps = list(points[1:]), 1
    while once * laps < seconds + task.settle_s:
        path += list((back if laps % 2 else forth)[1:])
        laps += 1
    dwell = list(dwell) + [0.0] * (len(path) - len(dwell))
    task = dc.replace(task, area=None, waypoints=[list(map(float, p)) for p in path],
                      dwell_s=dwell)
    return dc.replace(op.scenario, task=task), laps


class Memory(threading.Thread):
    """Samples the resident set of the given processes every ``every_s`` (MB, wall s)."""

    def __init__(self, pids: dict, every_s: float):
        super().__init__(daemon=True)
        self.pids, self.every_s = pids, every_s
        self.rows = {name: [] for name in pids}
        self.done = threading.Event()

    def run(self):
        start = time.monotonic()
        while not self.done.wait(self.every_s):
            for name, pid in self.pids.items():
                try:
                    with open(f"/proc/{pid}/statm") as statm:
                        rss = int(statm.read().split()[1]) * PAGE
                except OSError:
                    continue
                self.rows[name].append((time.monotonic() - start, rss / 2**20))


def logged_mb_per_s(logs: Path, cycle: float) -> float:
    """MB a logger holds per wall... per simulated second: (width + 1) floats a cycle."""
    with np.load(logs) as data:
        width = sum(int(np.prod(data[name].shape[1:])) for name in data.files if name != "t")
    return (width + 1) * 8 / cycle / 2**20


def trend(rows, log_rate: float, rate: float) -> str:
    """The memory's slope less the logger's growth (MB/min of wall clock)."""
    if len(rows) < 3:
        return "too few samples"
    t, mb = np.array(rows).T
    held = mb - log_rate * rate * t  # the logger grows with simulated time
    slope = np.polyfit(t, held, 1)[0] * 60
    return (f"resident {mb[0]:.0f} -> {mb[-1]:.0f} MB; less the logger "
            f"({log_rate * rate * 60:.2f} MB/min): {held[0]:.0f} -> {held[-1]:.0f} MB, slope "
            f"{slope:+.2f} MB/min")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0, help="wall clock (default 10)")
    parser.add_argument("--rate", type=float, default=1.0,
                        help="bridge.real_time_rate (default 1)")
    parser.add_argument("--every", type=float, default=5.0,
                        help="s of wall clock between memory samples (default 5)")
    parser.add_argument("--out", default=None, help="folder for the logs")
    args = parser.parse_args()
    out = Path(args.out or tempfile.mkdtemp(prefix="soak-"))
    from pydrake.common.yaml import yaml_dump_typed

    from grinding.lcm_processes import run_robot
    from grinding.model.operating_point import operating_point
    from grinding.scenario import load_scenario

    base = load_scenario(RASTER)
    base = dc.replace(base, bridge=dc.replace(base.bridge, real_time_rate=args.rate))
    end = 60.0 * args.minutes * args.rate
    scenario, laps = repeated_raster(operating_point(base), end)
    out.mkdir(parents=True, exist_ok=True)
    scenario_path = out / "scenario.yaml"
    scenario_path.write_text(yaml_dump_typed(scenario))
    op = operating_point(scenario)
    h = scenario.controller.control_period
    print(f"soak: {end:g} s simulated ({laps} laps of the long raster) at real-time rate "
          f"{args.rate:g}: {args.minutes:g} min of wall clock", flush=True)
    instruments = Instruments(round(end / h))
    instruments.install()
    url = f"zmq://127.0.0.1:{free_port_pair()}"
    for side in ("robot", "control"):
        (out / side).mkdir(exist_ok=True)
    control = subprocess.Popen(
        [sys.executable, str(ROOT / "benchmarks" / "live.py"), "--scenario",
         str(scenario_path), "--out", str(out / "control"), "--control-child", url, str(end)],
        cwd=ROOT, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    memory = Memory({"robot": os.getpid(), "control": control.pid}, args.every)
    memory.start()
    start = time.perf_counter()
    robot_code = run_robot(op, url, end_time=end, out=out / "robot")
    try:  # the controller stops at its end time, or once its watchdog trips without a robot
        control_code = control.wait(timeout=WAIT_AFTER_S)
    except subprocess.TimeoutExpired:
        control.kill()
        control_code = control.wait()
        print(f"the controller still ran {WAIT_AFTER_S:.0f} s after the robot: killed")
    memory.done.set()
    wall = time.perf_counter() - start
    late = late_commands(out / "robot" / "logs.npz", h)
    control_cpu, commands = recorded(out / "control" / "clocks.npz")
    latencies = latencies_ms(instruments.published, commands)
    print(f"ran {wall / 60:.1f} min; robot exit {robot_code}, control exit {control_code}; "
          f"load average {os.getloadavg()[0]:.1f}")
    print(f"  trips: robot {tripped(out / 'robot' / 'logs.npz', 'robot_tripped')}, "
          f"controller {tripped(out / 'control' / 'logs.npz', 'controller_tripped')}; late "
          f"commands {late[1]} of {late[0]} cycles")
    print(f"  status -> command, wall ms: {summary(latencies)}")
    print(f"  CPU ms per cycle: robot {summary(cycle_cpu_ms(instruments.step_cpu, h))}; "
          f"controller {summary(cycle_cpu_ms(control_cpu, h))}")
    for side in ("robot", "control"):
        rate = logged_mb_per_s(out / side / "logs.npz", h)
        print(f"  memory, {side}: {trend(memory.rows[side], rate, args.rate)}")
    return 0 if (robot_code, control_code) == (0, 0) and late[1] == 0 and \
        math.isfinite(wall) else 1


if __name__ == "__main__":
    sys.exit(main())
