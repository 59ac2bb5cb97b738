"""Running a sweep: its cases on a ``concurrent.futures`` executor, their results as they
finish.

``run_sweep`` runs the cases of a sweep (``grinding.analysis.sweep``) on a spawned process
pool, one worker per core, or a Dask cluster's ``Client.get_executor()``. Each task
(``run_case``) gets the case's scenario as YAML and builds its own diagram (a Diagram does not
pickle). Each row is written to ``results.csv`` as its case finishes; run again on the same
folder, the sweep skips the cases it has (a case whose scenario changed is refused). At the end
``summary.json``, the figures and the worst cases' scenarios are written
(``grinding.analysis.sweep_report``).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import csv
import io
import math
import multiprocessing
import multiprocessing.connection
import os
import socket
import sys
import threading
import time
from pathlib import Path

from grinding import console
from grinding.analysis.metrics import compute_metrics
from grinding.analysis.sweep import Case, Sweep, SweepError, expand, load_sweep
from grinding.analysis.sweep_report import write_report
from grinding.scenario import load_scenario, writable_dir
from grinding.simulate import simulate

RESULTS = "results.csv"
CONNECT_TIMEOUT_S = 10.0
"""s: how long ``--scheduler`` waits for the Dask scheduler to answer."""
FIXED = ("case", "digest", "completed", "failure", "case_wall_time_s", "worker")
"""The first columns of results.csv; the swept fields and the flattened metrics follow."""


def _exit_with_parent() -> None:
    """A pool worker's initializer: exit when the sweep's process dies (even killed with
    SIGKILL), instead of finishing its case for nobody."""
    parent = multiprocessing.parent_process()
    if parent is None:
        return

    def watch():
        multiprocessing.connection.wait([parent.sentinel])
        os._exit(1)
    threading.Thread(target=watch, daemon=True, name="exit-with-parent").start()


def run_case(scenario_yaml: str, end_time: float | None) -> dict:
    """One case, in a worker: builds the diagram from the scenario, simulates, and returns
    ``metrics`` (``grinding.analysis.metrics.compute_metrics``), ``case_wall_time_s`` (s, build
    included) and ``worker`` (host:pid)."""
    start = time.perf_counter()
    run = simulate(load_scenario(text=scenario_yaml), end_time=end_time)
    metrics = compute_metrics(run)
    return {"metrics": metrics, "case_wall_time_s": time.perf_counter() - start,
            "worker": f"{socket.gethostname()}:{os.getpid()}"}


@contextlib.contextmanager
def executor(workers: int | None = None, scheduler: str | None = None):
    """A ``concurrent.futures.Executor`` and a one-line description: a spawned process pool
    of ``workers`` (default: one per core), or the Dask cluster at ``scheduler``."""
    if scheduler is None:
        workers = workers or os.cpu_count() or 1
        pool = cf.ProcessPoolExecutor(max_workers=workers, initializer=_exit_with_parent,
                                      mp_context=multiprocessing.get_context("spawn"))
        try:
            yield pool, f"local process pool, {workers} worker{'s' * (workers > 1)}"
        except BaseException:  # interrupted: drop the queued cases, do not wait for any
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown(wait=True)
        return
    from distributed import Client

    try:
        client = Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s")
    except (OSError, TimeoutError, ValueError) as error:
        message = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise SweepError(f"--scheduler {scheduler!r}: cannot connect ({message})") from None
    try:
        n = len(client.scheduler_info(n_workers=-1)["workers"])
        yield (client.get_executor(pure=False),
               f"Dask cluster {scheduler}, {n} worker{'s' * (n != 1)}")
    finally:
        client.close()


def flatten(data, prefix: str = "") -> dict:
    """Nested metrics as one level: ``limits.safety_actions.force_reflex.first_s``,
    ``wrist_torque_rms_Nm.joint_4``, lists by index."""
    items = data.items() if isinstance(data, dict) else enumerate(data)
    out = {}
    for key, value in items:
        name = f"{prefix}{key}"
        if isinstance(value, (dict, list)):
            out.update(flatten(value, f"{name}."))
        else:
            out[name] = value
    return out


def _row(case: Case, result=None, error=None) -> dict:
    row = {"case": case.index, "digest": case.digest}
    if error is not None:
        lines = str(error).strip().splitlines() or [""]
        row.update(completed=False, failure=f"error: {type(error).__name__}: {lines[0]}")
    else:
        metrics = dict(result["metrics"])
        metrics.pop("versions", None)  # the same in every row
        row.update(completed=metrics.pop("completed"), failure=metrics.pop("failure"),
                   case_wall_time_s=result["case_wall_time_s"], worker=result["worker"])
    row.update(case.values)
    if error is None:
        row.update(flatten(metrics))
    # As results.csv (and metrics.json) hold them: no value for a NaN or an infinity.
    return {k: None if isinstance(v, float) and not math.isfinite(v) else v
            for k, v in row.items()}


def finished(row: dict) -> bool:
    """A case with a result (completed, or a simulation that failed and said why); a case
    whose task raised (``error: ...``) is run again on resume."""
    return not str(row.get("failure") or "").startswith("error:")


def _cell(value) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return ""
    return repr(value) if isinstance(value, float) else str(value)


TEXT_COLUMNS = ("digest", "failure", "worker", "transition")


def _parse(text: str, column: str):
    """A cell of results.csv read back: None, bool, int, float, or text."""
    if column in TEXT_COLUMNS:
        return text or None
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


class Results:
    """results.csv, one row per case, appended as each case finishes (one write of a whole
    line); rewritten whole (to a temporary file, then renamed) when a row brings new
    columns. A line cut short by a kill is dropped when the file is read back."""

    def __init__(self, path: Path, columns: list):
        self.path = path
        self.rows = {}
        self.columns = list(columns)
        if path.exists():
            text = path.read_text()
            if not text.endswith("\n"):
                text = text[:text.rfind("\n") + 1]
            reader = csv.DictReader(io.StringIO(text))
            for row in reader:
                parsed = {k: _parse(v, k) for k, v in row.items() if k is not None}
                self.rows[parsed["case"]] = parsed
            self.columns += [c for c in reader.fieldnames or [] if c not in self.columns]
            self._rewrite()

    def add(self, row: dict) -> None:
        self.rows[row["case"]] = row
        new = [c for c in row if c not in self.columns]
        if new or not self.path.exists():
            self.columns += new
            self._rewrite()
            return
        with self.path.open("a", newline="") as f:
            f.write(self._line(row))
            f.flush()

    def _line(self, row: dict) -> str:
        buffer = io.StringIO()
        csv.writer(buffer, lineterminator="\n").writerow(
            [_cell(row.get(c)) for c in self.columns])
        return buffer.getvalue()

    def _rewrite(self) -> None:
        tmp = self.path.with_suffix(".csv.tmp")
        with tmp.open("w", newline="") as f:
            csv.writer(f, lineterminator="\n").writerow(self.columns)
            for case in sorted(self.rows):
                f.write(self._line(self.rows[case]))
        os.replace(tmp, self.path)


def run_sweep(sweep: Sweep, out, *, workers: int | None = None,
              scheduler: str | None = None) -> list:
    """Runs every case of ``sweep`` not yet in ``out``/results.csv and writes its row as it
    finishes, then the summary, the figures and the worst cases
    (``grinding.analysis.sweep_report``).
    Returns the rows, in case order."""
    cases = expand(sweep)
    out = writable_dir(out)
    results = Results(out / RESULTS, list(FIXED) + sweep.fields)
    for index, row in results.rows.items():
        if not (isinstance(index, int) and 0 <= index < len(cases)) \
                or row.get("digest") != cases[index].digest:
            raise SweepError(f"--out {str(out)!r}: {RESULTS} holds case {index} of another "
                             "sweep (its scenario differs from this file's); use another "
                             "--out folder")
    todo = [c for c in cases if not (c.index in results.rows
                                     and finished(results.rows[c.index]))]
    (out / "sweep.yaml").write_text(sweep.path.read_text())
    if todo:
        with executor(workers, scheduler) as (pool, description):
            console.note(f"sweep: {len(todo)} of {len(cases)} cases to run on {description} "
                         f"-> {out / RESULTS}")
            futures = {pool.submit(run_case, c.yaml, sweep.end_time): c for c in todo}
            report = console.progress("sweep", unit="cases", digits=0, name=None)
            done, failed = len(cases) - len(todo), 0
            report(done, len(cases))
            for future in cf.as_completed(futures):
                case = futures[future]
                error = future.exception()
                row = _row(case, None if error else future.result(), error)
                results.add(row)
                done, failed = done + 1, failed + (not row["completed"])
                report(done, len(cases), f"{failed} failed")
    rows = [results.rows[c.index] for c in cases]
    write_report(rows, cases, sweep, out)
    return rows


def run_sweep_command(path, out, workers: int | None = None,
                      scheduler: str | None = None) -> int:
    """What ``grinding sweep`` runs: 0 when every case completed, 1 when one failed (its
    row says why), 130 when interrupted (run the same command again to resume)."""
    if workers is not None and scheduler is not None:
        raise SweepError("--workers is for the local pool; with --scheduler the cluster's "
                         "workers run the cases")
    sweep = load_sweep(path)
    try:
        rows = run_sweep(sweep, out, workers=workers, scheduler=scheduler)
    except KeyboardInterrupt:
        print(f"sweep: interrupted; finished cases are in {Path(out) / RESULTS}, the same "
              "command resumes", file=sys.stderr)
        return 130
    bad = [r for r in rows if not r["completed"]]
    print(f"sweep: {len(rows) - len(bad)} of {len(rows)} cases completed -> "
          f"{Path(out) / 'summary.json'}")
    for r in bad:
        print(f"  case {r['case']}: {r['failure']}", file=sys.stderr)
    return 0 if not bad else 1
