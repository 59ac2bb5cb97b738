"""``grinding robot`` and ``grinding control`` live (not in lockstep): what each side costs,
the status-to-command latency, and the run's metrics against the lockstep run's.

Run: .venv/bin/python benchmarks/live.py [--rate R] [--end-time S] [--scenario FILE]
[--out DIR] [--no-lockstep]

The robot runs in this process and the controller in a child process, each the function
its command runs (``grinding.lcm_processes.run_robot``, ``run_control``: ``grinding robot``
and ``grinding control``), on zmq://127.0.0.1, on the scenario (default: the paper's) with
``bridge.real_time_rate`` = R (default: the scenario's). Measured:

- each side's cost per cycle (the robot's plant, sensors and driver; the controller with
  its receiver, watchdog and sender: one ``Simulator.AdvanceTo`` of a cycle), as CPU time,
  so that neither the pacing's sleep nor another process's turn on the core counts: p50,
  p99, max;
- the latency from the robot publishing the status of t_k to the controller publishing the
  command that answers it (one clock: both read the system's monotonic clock), p50, p99,
  max and a histogram (``live_latency.png`` in ``--out``), against the time the driver
  leaves it (h/2 of the pace less the robot's own work before the status goes out);
- late commands: robot cycles that applied a command older than the status of the cycle
  before (the driver takes the newest at t_k + h/2); and the watchdogs' trips, from both
  logs, and both exit codes.

Then the paper's metrics of the live run, and (unless ``--no-lockstep``) of the same
scenario in lockstep, with their differences: within 10 % or 0.1 N / 0.1 mm (whichever is
larger) counts as the same run. Only 127.0.0.1 is used.
"""

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from lcm_rigs import free_port_pair  # noqa: E402

COMPARED = ("impact_force_overshoot_N", "peak_normal_force_N", "force_error_max_N",
            "force_error_rms_N", "position_error_free_max_mm", "position_error_contact_max_mm",
            "cop_offset_max_mm", "tool_tilt_error_max_deg")
"""The metrics compared between the live and the lockstep run."""
SAME = (0.10, {"N": 0.1, "mm": 0.1, "deg": 0.01})
"""Relative tolerance, and the absolute one by unit (the larger applies)."""


def scenario_file(path, rate, folder: Path) -> Path:
    """A copy of the scenario (default: the paper's) with ``bridge.real_time_rate`` = rate
    (None: as it is)."""
    import dataclasses as dc

    from pydrake.common.yaml import yaml_dump_typed

    from grinding.scenario import load_scenario

    scenario = load_scenario(path)
    if rate is not None:
        scenario = dc.replace(scenario, bridge=dc.replace(scenario.bridge, real_time_rate=rate))
    out = folder / "scenario.yaml"
    out.write_text(yaml_dump_typed(scenario))
    return out


class Instruments:
    """A process's clocks: CPU time per ``Simulator.AdvanceTo`` and the wall-clock time
    (``time.perf_counter``: the system's monotonic clock, one for both processes) at which
    it publishes each status (the robot) or each command (the controller), by the status
    time it answers (us). The records of ``cycles`` robot cycles are allocated and written
    once before the run, so that keeping them does not grow the process while it runs (the
    soak's memory slope); past that they grow."""

    def __init__(self, cycles: int):
        self._cpu = np.full((2 * cycles + 8, 2), np.nan)  # (t reached, CPU s) per AdvanceTo
        self._sent = np.full((cycles + 8, 2), np.nan)  # (status utime, wall s), first only
        self._n_cpu = self._n_sent = 0

    @staticmethod
    def _append(rows, n, values):
        if n == len(rows):
            rows = np.concatenate([rows, np.full_like(rows, np.nan)])
        rows[n] = values
        return rows

    @property
    def step_cpu(self) -> np.ndarray:
        """(t reached (s), CPU s) per ``AdvanceTo``."""
        return self._cpu[:self._n_cpu]

    @property
    def published(self) -> dict:
        """{status utime: wall s of the first message answering or carrying it}."""
        return {int(u): float(w) for u, w in self._sent[:self._n_sent]}

    def _record_step(self, t, cpu_s):
        self._cpu = self._append(self._cpu, self._n_cpu, (t, cpu_s))
        self._n_cpu += 1

    def _record_sent(self, utime, wall_s):
        if self._n_sent and utime <= self._sent[self._n_sent - 1, 0]:
            return  # stamps rise: an older or repeated one was recorded before
        self._sent = self._append(self._sent, self._n_sent, (utime, wall_s))
        self._n_sent += 1

    def install(self):
        from pydrake.systems.analysis import Simulator

        import grinding.lcm_processes as processes
        from grinding.bridge import messages

        real_advance, real_open = Simulator.AdvanceTo, processes.open_bus
        stamps = {messages.STATUS: messages.decode_status,
                  messages.COMMAND: messages.decode_command}
        me = self

        def advance(simulator, t):
            start = time.thread_time()
            try:
                return real_advance(simulator, t)
            finally:
                me._record_step(t, time.thread_time() - start)

        def open_bus(url, side):
            bus = real_open(url, side)
            publish = bus.publish

            def timed_publish(channel, data):
                if channel in stamps:
                    me._record_sent(stamps[channel](data).utime, time.perf_counter())
                publish(channel, data)
            bus.publish = timed_publish
            return bus

        Simulator.AdvanceTo, processes.open_bus = advance, open_bus

    def save(self, path):
        np.savez(path, step_cpu=self.step_cpu, published=self._sent[:self._n_sent])


def recorded(path) -> tuple:
    """(step CPU (t, s) rows, {utime: wall s}) of ``Instruments.save``."""
    with np.load(path) as data:
        return data["step_cpu"], {int(u): w for u, w in data["published"]}


def cycle_cpu_ms(step_cpu, h: float) -> np.ndarray:
    """CPU ms per cycle after the first (Initialize's half cycle)."""
    return 1e3 * np.array([dt for t, dt in step_cpu if t > h])


def latencies_ms(status: dict, command: dict) -> np.ndarray:
    """From the second status on (the first is answered before the robot's clock starts,
    after the controller's set-up)."""
    return 1e3 * np.array([command[u] - status[u] for u in sorted(status)
                           if u in command and u > 0])


def summary(values) -> str:
    if len(values) == 0:
        return "none"
    p50, p99 = np.percentile(values, [50, 99])
    return f"p50 {p50:.3f}, p99 {p99:.3f}, max {np.max(values):.3f}"


def late_commands(robot_logs: Path, h: float) -> tuple:
    """(cycles, late cycles): robot cycles from the second command on whose command answers
    a status older than the cycle before."""
    logs = np.load(robot_logs)
    t, answered = logs["t"], logs["command_time"][:, 0]
    first = np.flatnonzero(np.isfinite(answered))
    if first.size == 0:
        return 0, 0
    after = slice(first[0] + 1, None)
    return int(t[after].size), int(np.sum(t[after] - answered[after] > h + 1e-9))


def tripped(logs: Path, name: str) -> bool:
    return bool(np.any(np.load(logs)[name] > 0.5))


def metrics_of(op, robot_logs, control_logs) -> dict:
    from grinding.analysis.metrics import compute_metrics
    from grinding.lcm_processes import two_process_run

    return compute_metrics(two_process_run(op, robot_logs, control_logs))


def lockstep_run(scenario: Path, end_time: float, folder: Path) -> tuple:
    """The lockstep pair's (robot exit code, control exit code)."""
    url = f"zmq://127.0.0.1:{free_port_pair()}"
    sides = [subprocess.Popen([sys.executable, "-m", "grinding.cli", side, str(scenario),
                               "--lcm", url, "--lockstep", "--end-time", str(end_time),
                               "--out", str(folder / side)],
                              cwd=ROOT, env=dict(os.environ, PYTHONPATH=str(ROOT)),
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
             for side in ("robot", "control")]
    return tuple(side.wait() for side in sides)


def same(name: str, live: float, lockstep: float) -> bool:
    unit = name.rsplit("_", 1)[-1]
    tolerance = max(SAME[0] * abs(lockstep), SAME[1].get(unit, 0.0))
    return abs(live - lockstep) <= tolerance


def plot(latencies, h_wall_ms, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axis = plt.subplots(figsize=(7, 4))
    top = max(2 * h_wall_ms, float(np.percentile(latencies, 99.9)))
    axis.hist(np.minimum(latencies, top), bins=np.linspace(0.0, top, 121))
    axis.axvline(h_wall_ms, color="k", linestyle="--",
                 label=f"the driver's intake, h/2 at the pace: {h_wall_ms:.3g} ms")
    axis.set_yscale("log")
    axis.set_xlabel("status published -> command arrived (ms, wall clock)")
    axis.set_ylabel("cycles")
    axis.legend()
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def control_child(scenario, out, url, end) -> int:
    """``grinding control``'s run, its clocks saved to ``out``/clocks.npz."""
    from grinding.lcm_processes import run_control
    from grinding.model.operating_point import operating_point
    from grinding.scenario import load_scenario

    op = operating_point(load_scenario(scenario))
    instruments = Instruments(round(float(end) / op.scenario.controller.control_period))
    instruments.install()
    try:
        return run_control(op, url, end_time=float(end), out=out)
    finally:
        instruments.save(Path(out) / "clocks.npz")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rate", type=float, default=None,
                        help="bridge.real_time_rate (default: the scenario's)")
    parser.add_argument("--end-time", type=float, default=None,
                        help="simulated seconds (default: the whole path)")
    parser.add_argument("--scenario", default=None)
    parser.add_argument("--out", default=None, help="folder for the logs and the figure")
    parser.add_argument("--no-lockstep", action="store_true",
                        help="skip the lockstep run and the comparison")
    parser.add_argument("--control-child", nargs=2, metavar=("URL", "END"),
                        help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.control_child:
        return control_child(args.scenario, args.out, *args.control_child)
    out = Path(args.out or tempfile.mkdtemp(prefix="live-"))
    out.mkdir(parents=True, exist_ok=True)
    scenario_path = scenario_file(args.scenario, args.rate, out)

    from grinding.lcm_processes import run_robot
    from grinding.model.operating_point import operating_point
    from grinding.scenario import load_scenario
    from grinding.simulate import duration

    op = operating_point(load_scenario(scenario_path))
    s = op.scenario
    end = duration(op) if args.end_time is None else args.end_time
    h, rate = s.controller.control_period, s.bridge.real_time_rate  # the robot's cycle
    instruments = Instruments(round(end / h))
    instruments.install()
    url = f"zmq://127.0.0.1:{free_port_pair()}"
    for side in ("robot", "control"):
        (out / side).mkdir(exist_ok=True)
    control = subprocess.Popen(
        [sys.executable, __file__, "--scenario", str(scenario_path), "--out",
         str(out / "control"), "--control-child", url, str(end)],
        cwd=ROOT, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    start = time.perf_counter()
    robot_code = run_robot(op, url, end_time=end, out=out / "robot")
    control_code = control.wait()
    wall = time.perf_counter() - start
    late = late_commands(out / "robot" / "logs.npz", h)
    control_cpu, commands = recorded(out / "control" / "clocks.npz")
    latencies = latencies_ms(instruments.published, commands)
    print(f"live: {end:g} s simulated at real-time rate {rate:g} in {wall:.1f} s of wall "
          f"clock; robot exit {robot_code}, control exit {control_code}; load average "
          f"{os.getloadavg()[0]:.1f}")
    print(f"  robot cycle (plant, sensors, driver), CPU ms: "
          f"{summary(cycle_cpu_ms(instruments.step_cpu, h))}  (the pace gives "
          f"{1e3 * h / rate:.3g} ms)")
    print(f"  controller cycle (receiver, controller, watchdog, sender), CPU ms: "
          f"{summary(cycle_cpu_ms(control_cpu, h))}")
    print(f"  status -> command, wall ms: {summary(latencies)}  ({latencies.size} cycles; "
          f"the driver takes the command {1e3 * h / 2 / rate:.3g} ms after the cycle's start)")
    print(f"  late commands: {late[1]} of {late[0]} cycles; trips: robot "
          f"{tripped(out / 'robot' / 'logs.npz', 'robot_tripped')}, controller "
          f"{tripped(out / 'control' / 'logs.npz', 'controller_tripped')}")
    if latencies.size:
        plot(latencies, 1e3 * h / 2 / rate, out / "live_latency.png")
        print(f"  histogram: {out / 'live_latency.png'}")
    live = metrics_of(op, out / "robot" / "logs.npz", out / "control" / "logs.npz")
    lockstep = None
    if not args.no_lockstep:
        codes = lockstep_run(scenario_path, end, out / "lockstep")
        lockstep = metrics_of(op, out / "lockstep" / "robot" / "logs.npz",
                              out / "lockstep" / "control" / "logs.npz")
        print(f"lockstep: robot exit {codes[0]}, control exit {codes[1]}")
    from grinding.analysis.bounds import BOUNDS

    print(f"  {'metric':32s} {'live':>10s} {'lockstep':>10s}  bound")
    for name in COMPARED:
        a = live[name]
        b = lockstep[name] if lockstep else math.nan
        bound = BOUNDS.get(name, (math.nan,))[0]
        verdict = "" if lockstep is None else ("same" if same(name, a, b) else "DIFFERS")
        within = "" if math.isnan(bound) else ("ok" if a <= bound else "OVER")
        print(f"  {name:32s} {a:10.4g} {b:10.4g}  {bound:g} {within} {verdict}")
    print(f"  completed: live {live['completed']}, lockstep "
          f"{lockstep['completed'] if lockstep else '-'}")


if __name__ == "__main__":
    sys.exit(main())
