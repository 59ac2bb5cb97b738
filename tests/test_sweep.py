"""Sweeps: the sweep file's checks, the cases it expands to, the results table, the
summary, and tiny sweeps on a local process pool, a Dask LocalCluster and a Dask scheduler and
worker started as processes (everything bound to 127.0.0.1), killed and resumed."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

import grinding.analysis.sweep_run
from grinding.cli import main
from grinding.analysis.sweep import Draw, SweepError, expand, load_sweep
from grinding.analysis.sweep_run import Results, finished, run_case, run_sweep
from grinding.scenario import Scenario, load_scenario
from grinding.analysis.sweep_report import keep_worst, summarize

ROOT = Path(__file__).resolve().parents[1]
TINY = """\
end_time: 0.3
cases: 2
axes:
  seed: {count_from: 0}
  wall.yaw_deg: {uniform: [-5.0, 5.0]}
"""
"""Two cases of 0.3 s (free space, about 1 s each): what the executors are compared on."""
TIMED = ("case_wall_time_s", "worker", "wall_time_s", "real_time_factor")


def write(tmp_path, text, name="sweep.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def sweep_of(tmp_path, text):
    return load_sweep(write(tmp_path, text))


@pytest.mark.parametrize("text, names", [
    ("axes: {wall.yaw: {uniform: [0, 1]}}", ["axes.wall.yaw", "did you mean 'wall.yaw_deg'"]),
    ("axes: {wall.shape: {uniform: [0, 1]}}", ["wall.shape", "draws numbers", "str"]),
    ("axes: {contact.pressure_stiffness: {log_uniform: [0, 8e6]}}",
     ["contact.pressure_stiffness.log_uniform", "0 < low"]),
    ("axes: {task.force: {normal: [90, -1]}}", ["task.force.normal", "standard deviation"]),
    ("axes: {task.force: {uniform: [100, 80]}}", ["task.force.uniform", "low <= high"]),
    ("axes: {task.force: {gauss: [90, 1]}}", ["axes.task.force", "gauss", "log_uniform"]),
    ("axes: {wall.yaw_deg: {count_from: 0}}", ["wall.yaw_deg.count_from", "int field"]),
    ("axes: {wall: {choice: [{wall.shape: flat}, {wall.radiu: 1.0}]}}",
     ["axes.wall.choice[1]", "'wall.radiu' is not a scenario field", "wall.radius"]),
    ("case: 3", ["'case'", "did you mean 'cases'"]),
    ("cases: 3\naxes: {wall.yaw_deg: {values: [0.0, 5.0]}}", ["cases = 3", "identical"]),
    ("cases: 0", ["cases = 0", ">= 1"]),
    ("end_time: -1", ["end_time", "positive"]),
    ("base: nothing.yaml", ["base", "nothing.yaml", "does not exist"]),
    # A value no scenario accepts, in the case that has it: the scenario's own check.
    ("axes: {wall.yaw_deg: {values: [0.0, 60.0]}}",
     ["case 1 (wall.yaw_deg = 60)", "wall.yaw_deg = 60.0", "[-45, 45]"]),
    ("axes: {wall.shape: {values: [flat, round]}}", ["case 1", "'flat', 'cylinder' or 'mesh'"]),
    ("axes: {wall.feature: {values: [none, hole]}, wall.shape: {values: [cylinder]}}",
     ["case 1", "wall.feature", "unless wall.shape is 'flat'"]),
    # K_PF ~ N(0.8, 0.5): of 20 draws some reach 1, where the loop gain is 1 or more.
    ("cases: 20\naxes: {controller.K_PF: {normal: [0.8, 0.5]}}",
     ["controller.K_PF", "in [0, 1)"]),
    ("axes: {a: {values: [{wall.shape: flat}]}, b: {values: [{wall.shape: cylinder}]}}",
     ["'a' and 'b' both set wall.shape"]),
    # Read as a scenario file is; numbers no float holds; more cases than MAX_CASES.
    ("", ["is empty"]),
    ("42", ["expected a mapping", "got 42"]),
    ("seed: 1\nseed: 2", ["line 2", "'seed' given twice"]),
    ("axes: {wall: {values: [1, 2]}}", ["axes.wall.values[0]", "not a mapping of scenario"]),
    ("axes: {task.force: {uniform: [-1.0e308, 1.0e308]}}", ["task.force.uniform", "finite"]),
    ("axes: {task.force: {uniform: [0, 1" + "0" * 400 + "]}}", ["task.force.uniform",
                                                                "two finite numbers"]),
    ("end_time: 1" + "0" * 400, ["end_time = 1000", "positive number"]),
    ("cases: 1000000\naxes: {seed: {count_from: 0}}", ["cases = 1000000", "<= 100000"]),
    ("cases: 1000\naxes: {seed: {count_from: 0}, task.force: {values: [%s]}}"
     % ", ".join(["90.0"] * 200), ["axes: the grid (200 points)", "200000 cases"]),
])
def test_bad_sweeps_name_what_is_wrong(tmp_path, text, names):
    with pytest.raises(SweepError) as error:
        expand(sweep_of(tmp_path, text))
    for name in names:
        assert name in str(error.value)


def test_cli_exits_2_with_one_line_before_running_anything(tmp_path, capsys):
    path = write(tmp_path, "axes: {wall.yaw: {uniform: [0.0, 1.0]}}")
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("grinding: ") and "wall.yaw_deg" in err
    assert not (tmp_path / "out").exists()


def test_draws_follow_their_distributions():
    # n uniform draws on [a, b]: mean (a + b) / 2 with standard error (b - a) / sqrt(12 n);
    # log-uniform on [a, b]: log x uniform on [log a, log b]; normal: mean and std.
    n, rng = 4000, np.random.default_rng(7)
    x = np.array(Draw("uniform", (-15.0, 15.0)).sample(rng, n))
    assert x.min() >= -15 and x.max() <= 15
    assert abs(x.mean()) < 4 * 30 / math.sqrt(12 * n)
    y = np.log(Draw("log_uniform", (4e6, 8e7)).sample(rng, n))
    lo, hi = math.log(4e6), math.log(8e7)
    assert y.min() >= lo and y.max() <= hi
    assert abs(y.mean() - (lo + hi) / 2) < 4 * (hi - lo) / math.sqrt(12 * n)
    z = np.array(Draw("normal", (90.0, 5.0)).sample(rng, n))
    assert abs(z.mean() - 90) < 4 * 5 / math.sqrt(n) and abs(z.std() - 5) < 0.3
    assert Draw("count_from", 7).sample(rng, 3) == [7, 8, 9]


def test_check_validates_every_case_and_runs_nothing(tmp_path, capsys):
    path = write(tmp_path, COUPLED)
    assert main(["sweep", str(path), "--check"]) == 0
    out, err = capsys.readouterr()
    assert out.startswith("sweep ok: 8 cases (2 grid points x 4 draws)") and not err
    assert [p.name for p in tmp_path.iterdir()] == ["sweep.yaml"]


# seed 2 draws the variants cylinder, flat, flat, cylinder.
COUPLED = """\
seed: 2
cases: 4
axes:
  seed: {count_from: 10}
  controller.K_PF: {values: [0.5, 0.8]}
  wall.pitch_deg: {uniform: [-15.0, 15.0]}
  wall:
    choice:
      - {wall.shape: flat}
      - wall.shape: cylinder
        wall.radius: {uniform: [0.5, 2.0]}
        controller.wall_curvature_max: {reciprocal_of: wall.radius}
"""


def test_cases_are_the_grid_times_the_draws_with_coupled_fields(tmp_path):
    cases = expand(sweep_of(tmp_path, COUPLED))
    assert len(cases) == 2 * 4
    assert [c.scenario.controller.K_PF for c in cases] == [0.5] * 4 + [0.8] * 4
    # The same draws at every grid point (common random numbers).
    for a, b in zip(cases[:4], cases[4:]):
        assert (a.scenario.seed, a.scenario.wall) == (b.scenario.seed, b.scenario.wall)
    assert [c.scenario.seed for c in cases[:4]] == [10, 11, 12, 13]
    for c in cases:
        wall, values = c.scenario.wall, c.values
        assert -15 <= wall.pitch_deg <= 15
        if wall.shape == "cylinder":
            assert 0.5 <= wall.radius <= 2.0
            assert c.scenario.controller.wall_curvature_max == pytest.approx(1 / wall.radius)
            assert values["wall.radius"] == wall.radius
        else:  # a flat variant leaves the radius and the curvature as the base has them
            assert "wall.radius" not in values and wall.radius == 1.0
            assert c.scenario.controller.wall_curvature_max == 0.0
    assert {c.scenario.wall.shape for c in cases} == {"flat", "cylinder"}
    # Reproducible, and an added axis leaves the others' draws alone.
    again = expand(sweep_of(tmp_path, COUPLED + "  task.force: {uniform: [80.0, 100.0]}\n"))
    assert [c.scenario.wall for c in again] == [c.scenario.wall for c in cases]
    assert len({c.digest for c in cases}) == len(cases)


def test_results_table_drops_a_line_cut_by_a_kill_and_grows_columns(tmp_path):
    path = tmp_path / "results.csv"
    table = Results(path, ["case", "digest", "completed", "failure"])
    table.add({"case": 0, "digest": "0123456789012345", "completed": True, "failure": None,
               "x": 1.5})
    table.add({"case": 1, "digest": "1e34567890123456", "completed": False,
               "failure": "simulation failed at t = 0.300 s: SAP", "x": float("nan")})
    with path.open("a") as f:
        f.write("2,abc,Tru")  # a write cut short
    back = Results(path, ["case", "digest", "completed", "failure"]).rows
    assert sorted(back) == [0, 1]
    assert back[0] == {"case": 0, "digest": "0123456789012345", "completed": True,
                       "failure": None, "x": 1.5}
    assert back[1]["digest"] == "1e34567890123456" and back[1]["x"] is None
    assert finished(back[1]) and not finished({"failure": "error: BrokenProcessPool: ..."})
    assert path.read_text().endswith("\n")


def test_summary_statistics_and_bounds_by_hand(tmp_path):
    # Force error max over five completed cases 0.5, 1.0, 1.5, 2.5, 4.0 N and one failed case:
    # median 1.5; p95 (linear) = 2.5 + 0.8 (4.0 - 2.5) = 3.7; max 4.0; within 2 N: 3 of 6.
    values = [0.5, 1.0, 1.5, 2.5, 4.0]
    rows = [{"case": i, "completed": True, "failure": None, "force_error_max_N": v,
             "limits.normal_force_limit_tripped": i == 4, "seed": i}
            for i, v in enumerate(values)]
    rows.append({"case": 5, "completed": False, "failure": "simulation failed at t = 1 s",
                 "force_error_max_N": 0.1, "limits.normal_force_limit_tripped": False,
                 "seed": 5})
    s = summarize(rows, ["seed"])
    assert (s["cases"], s["completed"], s["failed"], s["errors"]) == (6, 5, 1, 0)
    m = s["metrics"]["force_error_max_N"]
    assert (m["n"], m["median"], m["max"]) == (5, 1.5, 4.0)
    assert m["p95"] == pytest.approx(3.7)
    assert s["metrics"]["limits.normal_force_limit_tripped"]["fraction_true"] == 0.2
    assert "seed" not in s["metrics"]
    bound = s["paper_bounds"]["force_error_max_N"]
    assert (bound["n_within"], bound["n_cases"], bound["fraction_within"]) == (3, 6, 0.5)
    assert "less than 2 N" in bound["source"]

    class Case:
        def __init__(self, i):
            self.yaml = f"seed: {i}\n"
    kept = keep_worst(rows, [Case(i) for i in range(6)], 2, tmp_path)
    worst = sorted(p.name for p in (tmp_path / "worst" / "force_error_max_N").iterdir())
    assert worst == ["1_case4.yaml", "2_case3.yaml"]
    assert (tmp_path / "failed" / "case5.yaml").read_text().endswith("seed: 5\n")
    assert len(kept) == 2 * 1 + 1  # only force_error_max_N is in these rows, plus the failure


@pytest.fixture(scope="module")
def reference():
    """The tiny sweep's metrics computed in this process, case by case."""
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        cases = expand(load_sweep(write(Path(folder), TINY)))
    return [{k: v for k, v in run_case(c.yaml, 0.3)["metrics"].items() if k not in TIMED}
            for c in cases]


def assert_rows_match(rows, reference):
    """Every case completed with the metrics of the in-process run (flattened)."""
    from grinding.analysis.sweep_run import flatten

    assert [r["case"] for r in rows] == list(range(len(reference)))
    for row, metrics in zip(rows, reference):
        assert row["completed"] and row["failure"] is None and row["case_wall_time_s"] > 0
        for key, value in flatten(metrics).items():
            if key.split(".")[0] in TIMED + ("versions",) or key in ("completed", "failure"):
                continue  # versions: the same in every case, not a column of results.csv
            if isinstance(value, float) and not math.isfinite(value):
                assert row[key] is None, key
            else:
                assert row[key] == value, key


def pids_of_workers(parent: psutil.Process) -> list:
    return [p.pid for p in parent.children(recursive=True)]


def test_killed_sweep_resumes_skipping_finished_cases(tmp_path, reference):
    # The tiny sweep with four draws (its first two as in TINY) on a local pool of two
    # workers, killed (SIGKILL) once a row is written, then run again.
    sweep = write(tmp_path, TINY.replace("cases: 2", "cases: 4"))
    out = tmp_path / "out"
    command = [sys.executable, "-m", "grinding.cli", "sweep", str(sweep), "--out", str(out),
               "--workers", "2"]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    process = subprocess.Popen(command, env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    results = out / "results.csv"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and process.poll() is None:
        if results.exists() and len(results.read_text().splitlines()) >= 2:
            break
        time.sleep(0.02)
    workers = pids_of_workers(psutil.Process(process.pid))
    process.kill()
    process.communicate(timeout=30)
    before = Results(results, []).rows
    assert 1 <= len(before) < 4, "the sweep was not killed part way"
    # The pool's workers exit with the sweep's process.
    gone, alive = psutil.wait_procs([psutil.Process(p) for p in workers
                                     if psutil.pid_exists(p)], timeout=15)
    assert not alive
    done = subprocess.run(command, env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert f"{4 - len(before)} of 4 cases to run" in done.stderr
    after = Results(results, []).rows
    assert sorted(after) == [0, 1, 2, 3]
    for case, row in before.items():
        assert after[case] == row  # not run again
    assert_rows_match([after[0], after[1]], reference)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] == 4
    assert summary["metrics"]["sim_time_s"]["max"] == pytest.approx(0.3, abs=2e-3)
    for name in ("hist_force_error_max_N.png", "vs_wall_yaw_deg.png", "vs_seed.png",
                 "sweep.yaml"):
        assert (out / name).exists(), name
    assert len(list((out / "worst" / "impact_force_overshoot_N").iterdir())) == 3


def test_dask_local_cluster_runs_the_same_tasks(tmp_path, reference):
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        rows = run_sweep(load_sweep(write(tmp_path, TINY)), tmp_path / "out",
                         scheduler=cluster.scheduler_address)
    assert_rows_match(rows, reference)


def _stop(process: subprocess.Popen) -> None:
    """SIGTERM to the process's own group (a worker's nanny has children), then SIGKILL."""
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait(timeout=10)


def _scheduler_address(file, deadline):
    """The address a dask scheduler wrote to ``file``: it creates the file before it has
    written it, so a read may see it empty (or half written) for a moment."""
    while time.monotonic() < deadline:
        try:
            return json.loads(file.read_text())["address"]
        except (FileNotFoundError, json.JSONDecodeError, KeyError):
            time.sleep(0.1)
    raise AssertionError(f"the scheduler wrote no address to {file} within 30 s")


def test_dask_scheduler_and_worker_processes_run_the_same_tasks(tmp_path, reference):
    file = tmp_path / "scheduler.json"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    dask = [sys.executable, "-m", "dask"]
    started = []
    try:
        started.append(subprocess.Popen(
            dask + ["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                    "--scheduler-file", str(file)],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            start_new_session=True))
        address = _scheduler_address(file, deadline=time.monotonic() + 30)
        assert address.startswith("tcp://127.0.0.1:")
        started.append(subprocess.Popen(
            dask + ["worker", address, "--host", "127.0.0.1", "--nthreads", "1",
                    "--nworkers", "1", "--no-dashboard"],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            start_new_session=True))
        assert main(["sweep", str(write(tmp_path, TINY)), "--out", str(tmp_path / "out"),
                     "--scheduler", address]) == 0
        rows = [Results(tmp_path / "out" / "results.csv", []).rows[i] for i in range(2)]
        assert_rows_match(rows, reference)
    finally:
        for process in reversed(started):
            _stop(process)
    assert all(p.poll() is not None for p in started)


def test_unreachable_scheduler_exits_2(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(grinding.analysis.sweep_run, "CONNECT_TIMEOUT_S", 1.0)
    # Port 9 (discard) on the loopback: nothing listens, the connection is refused.
    code = main(["sweep", str(write(tmp_path, TINY)), "--out", str(tmp_path / "out"),
                 "--scheduler", "tcp://127.0.0.1:9"])
    assert code == 2
    err = capsys.readouterr().err
    assert err.startswith("grinding: --scheduler 'tcp://127.0.0.1:9': cannot connect")


def test_paper_robustness_sweep_expands_to_its_stated_cases():
    sweep = load_sweep(ROOT / "grinding" / "scenarios" / "sweeps" / "paper_robustness.yaml")
    cases = expand(sweep)
    realistic = load_scenario(ROOT / "grinding" / "scenarios" / "realistic_sensors.yaml")
    assert len(cases) == 100 and sweep.end_time is None
    assert [c.scenario.seed for c in cases] == list(range(100))
    for c in cases:
        s = c.scenario
        assert s.sensors == realistic.sensors
        assert 0.5 * 8e6 <= s.contact.pressure_stiffness <= 10 * 8e6
        assert abs(s.wall.yaw_deg) <= 15 and abs(s.wall.pitch_deg) <= 15
        if s.wall.shape == "cylinder":
            assert 0.5 <= s.wall.radius <= 2.0
            assert s.controller.wall_curvature_max == pytest.approx(1 / s.wall.radius)
        else:
            assert s.controller.wall_curvature_max == 0.0
    assert {c.scenario.wall.shape for c in cases} == {"flat", "cylinder"}


def test_realistic_sensors_leave_the_paper_scenario_noiseless():
    paper = load_scenario(ROOT / "grinding" / "scenarios" / "paper.yaml")
    assert paper == Scenario()
    ft = paper.sensors.force_torque
    assert ft.noise_std == [0.0] * 6 and ft.resolution == [0.0] * 6
    assert paper.sensors.radars.noise_std == 0.0
    assert paper.sensors.encoders.position_resolution == 0.0
    realistic = load_scenario(ROOT / "grinding" / "scenarios" / "realistic_sensors.yaml")
    # A 20-bit encoder's count, and velocity from differencing it at 1 kHz: q / (sqrt(6) h).
    q = realistic.sensors.encoders.position_resolution
    assert q == pytest.approx(2 * math.pi / 2**20, rel=1e-3)
    assert realistic.sensors.encoders.velocity_noise_std == pytest.approx(
        q / (math.sqrt(6) * 1e-3), rel=1e-3)
    # ATI's quoted step, and a quarter of it as the per-sample noise.
    np.testing.assert_allclose(realistic.sensors.force_torque.resolution,
                               [1 / 376, 1 / 188, 1 / 188, 0.25, 0.25, 0.25], rtol=1e-5)
    np.testing.assert_allclose(realistic.sensors.force_torque.noise_std,
                               np.array(realistic.sensors.force_torque.resolution) / 4,
                               rtol=1e-4)


def test_an_out_folder_of_another_sweep_is_refused_before_running(tmp_path):
    sweep = load_sweep(write(tmp_path, TINY))
    out = tmp_path / "out"
    out.mkdir()
    table = Results(out / "results.csv", ["case", "digest", "completed", "failure"])
    table.add({"case": 1, "digest": "not this sweep's", "completed": True, "failure": None})
    with pytest.raises(SweepError, match="case 1 of another sweep"):
        run_sweep(sweep, out, workers=1)
    assert not (out / "summary.json").exists()
