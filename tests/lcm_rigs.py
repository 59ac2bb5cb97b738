"""Two processes on 127.0.0.1 for the bridge's tests: ``grinding robot`` and ``grinding
control``, in lockstep unless asked, started and always stopped by ``processes``."""

import contextlib
import os
import queue
import re
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PROGRESS = re.compile(r"^(robot|control): t = ([0-9.]+) / ")


def free_port_pair() -> int:
    """A port p with p and p + 1 free on 127.0.0.1 (the robot binds both)."""
    for _ in range(50):
        with socket.socket() as a:
            a.bind(("127.0.0.1", 0))
            port = a.getsockname()[1]
            if port >= 65534:
                continue
            with socket.socket() as b:
                try:
                    b.bind(("127.0.0.1", port + 1))
                except OSError:
                    continue
        return port
    raise RuntimeError("no free pair of ports on 127.0.0.1")


class Side:
    """One process; its stderr lines are collected by a thread (``lines``), and
    ``progress`` holds the newest simulated time it printed (s)."""

    def __init__(self, side, url, out, end_time, extra=(), lockstep=True):
        self.side = side
        self.lines = []
        self.progress = queue.Queue()
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        self.process = subprocess.Popen(
            [sys.executable, "-m", "grinding.cli", side, "-v", "--lcm", url,
             *(("--lockstep",) if lockstep else ()),
             "--end-time", str(end_time), "--out", str(out), *extra],
            cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        for line in self.process.stderr:
            self.lines.append(line.rstrip())
            match = PROGRESS.match(line)
            if match:
                self.progress.put(float(match.group(2)))

    def wait_until(self, t: float, timeout_s: float) -> float:
        """Blocks until the process reports simulated time >= ``t``; returns it."""
        deadline = time.monotonic() + timeout_s
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise TimeoutError(f"{self.side} did not reach t = {t} s:\n" + self.text())
            try:
                reached = self.progress.get(timeout=remaining)
            except queue.Empty:
                continue
            if reached >= t:
                return reached

    def finish(self, timeout_s: float) -> int:
        code = self.process.wait(timeout=timeout_s)
        self._reader.join(timeout=5)
        return code

    def text(self) -> str:
        return "\n".join(self.lines)


@contextlib.contextmanager
def processes(tmp_path, end_time, extra=(), lockstep=True):
    """(robot, control) on a fresh zmq://127.0.0.1 port pair, each writing into its own
    folder under ``tmp_path``; both are killed on the way out whatever happened."""
    url = f"zmq://127.0.0.1:{free_port_pair()}"
    sides = []
    try:
        for side in ("robot", "control"):
            sides.append(Side(side, url, tmp_path / side, end_time, extra, lockstep))
        yield tuple(sides)
    finally:
        for s in sides:
            if s.process.poll() is None:
                s.process.kill()
            s.process.wait(timeout=30)


class Capture:
    """Everything published on ``channels`` of ``bus``, decoded, in order:
    ``messages`` = [(channel, grinding.bridge.messages.Sample)]."""

    def __init__(self, bus, channels):
        from grinding.bridge.messages import DECODERS

        self.bus, self.messages = bus, []
        for channel in channels:
            bus.subscribe(channel, lambda data, channel=channel: self.messages.append(
                (channel, DECODERS[channel](data))))

    def take(self):
        self.bus.handle(0.0)
        taken, self.messages = self.messages, []
        return taken
