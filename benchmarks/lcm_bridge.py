"""The LCM bridge on this machine: round trips at 1 kHz over zmq://127.0.0.1 and
the real-time factor of ``grinding robot`` serving ``grinding control``.

Run: .venv/bin/python benchmarks/lcm_bridge.py [--cycles 5000] [--end 1.0]

1. Transport. This process stands in for the robot: every millisecond of wall clock it
   publishes one robot cycle (the wrench, every tenth cycle the ranges, the arm status last,
   encoded as StatusSender encodes them) and waits for the answer of a child process that
   decodes each status and answers with a command (as CommandSender encodes it). Round
   trip: from publishing the status to the command's arrival, p50 / p99 / max after a
   warm-up of 200 cycles; and how many answers missed the robot's intake at half a cycle.
2. ``grinding robot`` and ``grinding control`` with ``--lockstep``: the loop's real-time
   factor (each waits for the other; the slower sets the pace).
3. The same two in real time: the robot's real-time factor and what its watchdog did.

Only 127.0.0.1 is used.
"""

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from grinding.bridge import messages as m
from grinding.bridge.transport import open_bus

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from lcm_rigs import free_port_pair  # noqa: E402

WARMUP = 200
STATE = np.r_[np.linspace(-0.5, 0.5, 6), np.zeros(6)]


def echo(url: str) -> None:
    """The child: answer every arm status with a command, until nothing comes for 2 s."""
    bus = open_bus(url, "controller")
    torque = np.zeros(6)

    def answer(data):
        status = m.decode_status(data)
        bus.publish(m.COMMAND, m.encode_command(status.utime, status.seq, torque))

    bus.subscribe(m.STATUS, answer)
    for channel, decode in ((m.WRENCH, m.decode_wrench), (m.RANGES, m.decode_ranges)):
        bus.subscribe(channel, decode)
    bus.wait_for_peer(30.0)
    while bus.handle(2.0):
        pass
    bus.close()


def transport(cycles: int) -> None:
    url = f"zmq://127.0.0.1:{free_port_pair()}"
    child = subprocess.Popen([sys.executable, __file__, "--echo", url],
                             env=dict(os.environ, PYTHONPATH=str(ROOT)))
    bus = open_bus(url, "robot")
    try:
        arrived = {}
        bus.subscribe(m.COMMAND, lambda data: arrived.setdefault(
            m.decode_command(data).seq, time.perf_counter()))
        if not bus.wait_for_peer(30.0):
            raise RuntimeError("the echo process did not subscribe")
        time.sleep(0.2)  # its publisher's subscription
        h, start = 1e-3, time.perf_counter() + 0.05
        sent, late_ticks = {}, 0
        for k in range(cycles + WARMUP):
            tick = start + k * h
            time.sleep(max(0.0, tick - time.perf_counter() - 2e-4))
            while time.perf_counter() < tick:  # the last 0.2 ms: sleep is too coarse
                pass
            if time.perf_counter() - tick > h:
                late_ticks += 1
            t_us = k * 1000
            bus.publish(m.WRENCH, m.encode_wrench(t_us, k, np.zeros(6)))
            if k % 10 == 0:
                bus.publish(m.RANGES, m.encode_ranges(t_us, k // 10, [0.12] * 4))
            sent[k] = time.perf_counter()
            bus.publish(m.STATUS, m.encode_status(t_us, k, STATE, np.zeros(6)))
            deadline = tick + 0.9 * h
            while k not in arrived and time.perf_counter() < deadline:
                bus.handle(max(0.0, deadline - time.perf_counter()))
        end = time.perf_counter() + 1.0
        while len(arrived) < len(sent) and time.perf_counter() < end:
            bus.handle(0.05)
    finally:
        bus.close()
        try:
            child.wait(timeout=30)  # it stops 2 s after the last status
        finally:
            if child.poll() is None:
                child.kill()
    rtt = np.array([arrived[k] - sent[k] for k in range(WARMUP, cycles + WARMUP)
                    if k in arrived]) * 1e6
    lost = cycles - len(rtt)
    p50, p99, worst = np.percentile(rtt, [50, 99, 100])
    print(f"transport, {cycles} cycles at 1 kHz over {url}: round trip p50 {p50:.0f} us, "
          f"p99 {p99:.0f} us, max {worst:.0f} us; {np.sum(rtt > 500)} answers after half "
          f"a cycle, {lost} lost, {late_ticks} cycles started late")


SUMMARY = re.compile(r"robot: simulated ([0-9.]+) s in ([0-9.]+) s \(real-time factor "
                     r"([0-9.]+)\)")


def two_processes(end: float, lockstep: bool) -> None:
    url = f"zmq://127.0.0.1:{free_port_pair()}"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    extra = ["--lockstep"] if lockstep else []
    with tempfile.TemporaryDirectory() as tmp:
        sides = {side: subprocess.Popen(
            [sys.executable, "-m", "grinding.cli", side, "--lcm", url, "--end-time", str(end),
             "--out", f"{tmp}/{side}", *extra], env=env, stderr=subprocess.PIPE, text=True)
            for side in ("robot", "control")}
        try:
            err = {side: p.communicate(timeout=600)[1] for side, p in sides.items()}
        finally:
            for p in sides.values():
                if p.poll() is None:
                    p.kill()
        logs = np.load(f"{tmp}/robot/logs.npz")
    match = SUMMARY.search(err["robot"])
    mode = "lockstep" if lockstep else "real time"
    print(f"two processes, {mode}: robot real-time factor {match.group(3)} "
          f"({match.group(1)} s in {match.group(2)} s)")
    tripped = logs["robot_tripped"][:, 0] > 0.5
    if tripped.any():
        i = int(np.argmax(tripped))
        age = 1e3 * (logs["t"][i] - logs["command_time"][i, 0])
        print(f"  robot watchdog tripped at t = {logs['t'][i]:.3f} s (newest command "
              f"{age:.0f} ms old)")
    behind = [line for line in err["robot"].splitlines() if "behind real time by" in line]
    print("  " + (behind[0] if behind else "never behind real time by more than the "
                  "watchdog's timeout"))


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--cycles", type=int, default=5000)
    parser.add_argument("--end", type=float, default=1.0, help="simulated s per run")
    parser.add_argument("--echo", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.echo:
        echo(args.echo)
        return
    print("load average (1, 5, 15 min): %.2f %.2f %.2f on %d cores" % (*os.getloadavg(),
                                                                    os.cpu_count()))
    transport(args.cycles)
    two_processes(args.end, lockstep=True)
    two_processes(args.end, lockstep=False)


if __name__ == "__main__":
    main()
