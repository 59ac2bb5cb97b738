"""Sweep throughput: 2 local workers against 1, and the Dask path against the local pool.

    PYTHONPATH=. python benchmarks/sweep_speedup.py [--cases 6] [--end-time 1.5]

Runs the same cases (the paper's scenario over seeds, ``--end-time`` s each) three times with
``grinding.analysis.sweep_run.run_sweep``, each into a fresh folder: a spawned pool of 1 worker, a pool of
2, and a Dask ``LocalCluster`` of 2 single-threaded worker processes on 127.0.0.1 (started
before the timing, as an existing cluster would be). Prints each one's wall time, the speed-up
of 2 workers over 1 (the target is >= 1.8x on 2 cores), and each executor's overhead per case:
(wall time x workers - the cases' own time) / cases, the time a worker is not running a case
(process start and imports for the pool, scheduling and transfer for Dask). The machine's load
average is printed before and after: the cores are shared, and a loaded machine slows every
number.
"""

import argparse
import os
import tempfile
import time
from pathlib import Path

from grinding.analysis.sweep import load_sweep
from grinding.analysis.sweep_run import run_sweep


def timed(sweep, out, **executor) -> tuple:
    start = time.perf_counter()
    rows = run_sweep(sweep, out, **executor)
    wall = time.perf_counter() - start
    assert all(r["completed"] for r in rows), [r["failure"] for r in rows]
    return wall, sum(r["case_wall_time_s"] for r in rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=6)
    parser.add_argument("--end-time", type=float, default=1.5)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        path = folder / "sweep.yaml"
        path.write_text(f"end_time: {args.end_time}\ncases: {args.cases}\n"
                        "axes:\n  seed: {count_from: 0}\n")
        sweep = load_sweep(path)
        print(f"{args.cases} cases of the paper's scenario, {args.end_time} s simulated each; "
              f"load average before: {os.getloadavg()[0]:.2f}")
        results = {}
        for name, workers in (("pool, 1 worker", 1), ("pool, 2 workers", 2)):
            results[name] = (workers, *timed(sweep, folder / name, workers=workers))
        from distributed import LocalCluster

        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          host="127.0.0.1", dashboard_address=None) as cluster:
            results["Dask LocalCluster, 2 workers"] = (
                2, *timed(sweep, folder / "dask", scheduler=cluster.scheduler_address))
    print(f"{'executor':30s} {'wall (s)':>9s} {'cases (s)':>10s} {'overhead/case (s)':>18s}")
    for name, (workers, wall, busy) in results.items():
        print(f"{name:30s} {wall:9.1f} {busy:10.1f} "
              f"{(wall * workers - busy) / args.cases:18.2f}")
    one, two = results["pool, 1 worker"][1], results["pool, 2 workers"][1]
    dask = results["Dask LocalCluster, 2 workers"][1]
    print(f"speed-up, 2 workers over 1: {one / two:.2f}x (target >= 1.8x)")
    print(f"Dask against the 2-worker pool: {(dask - two) / args.cases:+.2f} s per case of "
          f"wall time")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
