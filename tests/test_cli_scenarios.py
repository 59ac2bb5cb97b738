"""Scenarios as the command takes them: shipped names, ``--set``, ``--seed``, ``base:``
layers, and the command's shared options (``--version``, ``-q``/``-v``, ``--out``)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
from rigs import cli

from grinding import cli_options, console
from grinding.analysis.sweep import load_sweep
from grinding.cli import _load, _out, parser
from grinding.scenario import Scenario, ScenarioError, load_scenario
from grinding.scenario.loader import parse_setting
from grinding.scenario.shipped import SCENARIOS_DIR, resolve, shipped

REPOSITORY_SCENARIOS = Path(__file__).resolve().parents[1] / "grinding" / "scenarios"


def test_scenarios_lists_every_shipped_file_with_its_one_line_summary():
    code, out, err = cli(["scenarios"])
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert [line.split()[0] for line in lines] == sorted(
        p.stem for p in REPOSITORY_SCENARIOS.glob("*.yaml"))
    for line in lines:
        name, text = line.split(maxsplit=1)
        # One sentence, whole: the file's first line is its summary, not a wrapped fragment.
        assert text.endswith(".") and len(line) <= 110, line
    assert "paper " in out and "realistic_sensors" in out


@pytest.mark.parametrize("name", sorted(p.stem for p in REPOSITORY_SCENARIOS.glob("*.yaml")))
def test_every_shipped_scenario_loads_by_name_from_any_directory(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    scenario = load_scenario(name)
    assert scenario == load_scenario(REPOSITORY_SCENARIOS / f"{name}.yaml")
    if scenario.wall.mesh_file:  # relative to the shipped file, not to the cwd
        assert Path(scenario.wall.mesh_file).is_file()


def test_shipped_names_come_from_the_package_not_the_working_directory(tmp_path,
                                                                       monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert resolve("paper") == SCENARIOS_DIR / "paper.yaml"
    assert set(shipped()) >= {"paper", "wavy_wall", "realistic_sensors"}
    (tmp_path / "paper").write_text("seed: 5\n")  # a file of that name here is that file
    assert resolve("paper") == tmp_path / "paper"
    assert load_scenario("paper").seed == 5
    assert resolve("sub/paper.yaml") == Path("sub/paper.yaml")  # a path stays a path


def test_a_shipped_name_runs_from_another_directory(tmp_path):
    result = subprocess.run([sys.executable, "-m", "grinding.cli", "check", "tilted_wall",
                             "--steps", "1"], cwd=tmp_path, capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr
    assert "scenario ok" in result.stdout


def test_an_unknown_name_lists_the_close_ones_in_one_line():
    with pytest.raises(ScenarioError, match="'wavy_wal'.*did you mean wavy_wall"):
        resolve("wavy_wal")
    code, out, err = cli(["check", "papr"])
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "paper" in err and "grinding scenarios" in err


@pytest.mark.parametrize("text, field, value", [
    ("task.force=100", "task.force", 100),
    ("contact.pressure_stiffness=2e5", "contact.pressure_stiffness", 2e5),
    (" wall.yaw_deg = -5 ", "wall.yaw_deg", -5),
    ("arm.q0=[0, 0.4, 0, 0, 0, 0]", "arm.q0", [0, 0.4, 0, 0, 0, 0]),
    ("wall.feature=hole", "wall.feature", "hole"),
    ("disturbance.enabled=false", "disturbance.enabled", False),
    ("seed=3", "seed", 3),
    ("task.force_beside=null", "task.force_beside", None),
])
def test_set_reads_a_dotted_field_and_a_yaml_value(text, field, value):
    assert parse_setting(text) == (field, value)


@pytest.mark.parametrize("argv, says", [
    (["--set", "task.forse=100"], ["--set 'task.forse=100'", "did you mean 'task.force'"]),
    (["--set", "task.force"], ["--set 'task.force'", "FIELD=VALUE"]),
    (["--set", "task.force="], ["no value after '='"]),
    (["--set", "wall=flat"], ["'wall' is not a scenario field"]),
    (["--set", "task.force=abc"], ["task.force", "expected a number", "'abc'"]),
    (["--set", "task.force=500"], ["task.force = 500"]),
    (["--set", "task.force=[1"], ["--set 'task.force=[1'", "not valid YAML"]),
    (["--set", "task.force=null"], ["task.force", "expected a number", "None"]),
    (["--seed", "4294967296"], ["seed = 4294967296", "2**32"]),
])
def test_a_bad_setting_is_one_line_and_exit_2(argv, says, tmp_path):
    code, out, err = cli(["check", *argv])
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("grinding: "), err
    for fragment in says:
        assert fragment in err, err


def test_set_and_seed_apply_after_the_file_and_pass_the_range_checks():
    args = parser().parse_args(["run", "tilted_wall", "--set", "task.force=100",
                                "--set", "wall.yaw_deg=5", "--seed", "7"])
    scenario = _load(args)
    assert (scenario.task.force, scenario.wall.yaw_deg, scenario.seed) == (100, 5, 7)
    assert scenario.wall.shape == load_scenario("tilted_wall").wall.shape
    later = _load(parser().parse_args(["check", "--set", "seed=1", "--set", "seed=2"]))
    assert later.seed == 2  # the last setting of a field wins


def test_seed_refuses_what_is_not_a_whole_number(capsys):
    with pytest.raises(SystemExit) as stop:
        parser().parse_args(["run", "--seed", "-1"])
    assert stop.value.code == 2 and "'-1' is not a whole number >= 0" in capsys.readouterr().err


def test_a_file_starts_from_a_shipped_base_and_deep_merges(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("base: realistic_sensors\ntask: {force: 80.0}\n"
                    "sensors: {radars: {noise_std: 0.002}}\n")
    scenario = load_scenario(path)
    realistic = load_scenario("realistic_sensors")
    assert scenario.task.force == 80.0 and scenario.task.v_max == Scenario().task.v_max
    assert scenario.sensors.radars.noise_std == 0.002
    # the base's other fields of the same section are kept (a deep merge)
    assert scenario.sensors.radars.sample_period == realistic.sensors.radars.sample_period
    assert scenario.sensors.force_torque == realistic.sensors.force_torque


def test_a_base_path_is_relative_to_the_file_and_so_are_its_files(tmp_path, monkeypatch):
    (tmp_path / "walls").mkdir()
    (tmp_path / "walls" / "wavy.yaml").write_text(
        f"base: {SCENARIOS_DIR / 'wavy_wall.yaml'}\n")
    (tmp_path / "task").mkdir()
    (tmp_path / "task" / "slow.yaml").write_text("base: ../walls/wavy.yaml\n"
                                                 "task: {v_max: 0.05}\n")
    monkeypatch.chdir(tmp_path / "task")
    scenario = load_scenario("slow.yaml")
    wavy = load_scenario("wavy_wall")
    assert scenario.task.v_max == 0.05
    assert scenario.wall.mesh_file == wavy.wall.mesh_file  # the shipped walls/wavy.obj
    assert Path(scenario.wall.mesh_file).is_file()


def test_a_base_that_leads_back_is_refused_in_one_line(tmp_path):
    (tmp_path / "a.yaml").write_text("base: b.yaml\n")
    (tmp_path / "b.yaml").write_text("base: ./a.yaml\nseed: 1\n")
    with pytest.raises(ScenarioError, match=r"leads back to itself \(a.yaml -> b.yaml -> "
                                            r"a.yaml\)"):
        load_scenario(tmp_path / "a.yaml")
    (tmp_path / "self.yaml").write_text("base: self.yaml\n")
    with pytest.raises(ScenarioError, match="leads back"):
        load_scenario(tmp_path / "self.yaml")


@pytest.mark.parametrize("text, says", [
    ("base: 3\n", "base = 3: must be a shipped scenario's name"),
    ("base: papr\n", "did you mean paper"),
    ("base: nothing.yaml\n", "nothing.yaml' (the base of scenario file"),
    ("base: empty.yaml\n", "is empty"),
    ("base: listed.yaml\n", "expected a mapping of fields"),
    ("base: bad.yaml\n", "task.force = 500"),
])
def test_a_bad_base_is_named(text, says, tmp_path):
    (tmp_path / "empty.yaml").write_text("# nothing\n")
    (tmp_path / "listed.yaml").write_text("- 1\n")
    (tmp_path / "bad.yaml").write_text("task: {force: 500}\n")
    (tmp_path / "top.yaml").write_text(text)
    with pytest.raises(ScenarioError) as error:
        load_scenario(tmp_path / "top.yaml")
    assert says in str(error.value) and "\n" not in str(error.value)


def test_a_sweep_base_may_be_a_shipped_name(tmp_path):
    path = tmp_path / "sweep.yaml"
    path.write_text("base: realistic_sensors\naxes: {task.force: {values: [80.0, 90.0]}}\n")
    assert load_sweep(path).base == load_scenario("realistic_sensors")


def test_version_names_the_package_and_drake(capsys):
    import importlib.metadata

    text = cli_options.version()
    assert text == (f"grinding {importlib.metadata.version('grinding')} "
                    f"(drake {importlib.metadata.version('drake')})")
    with pytest.raises(SystemExit) as stop:
        parser().parse_args(["--version"])
    assert stop.value.code == 0 and capsys.readouterr().out == text + "\n"


def test_help_lists_the_exit_codes():
    text = parser().format_help()
    for code in ("0    done", "1    done, but it failed", "2    bad input", "130  interrupted"):
        assert code in text


@pytest.mark.parametrize("before", [True, False])
def test_quiet_prints_nothing_but_errors(before):
    def quiet(*argv):
        return cli(["-q", *argv] if before else [*argv, "-q"])
    try:
        assert quiet("scenarios") == (0, "", "")
        code, out, err = quiet("check", "papr")
        assert (code, out) == (2, "") and err.startswith("grinding: scenario 'papr'")
    finally:
        console.set_verbosity(console.NORMAL)


def test_verbosity_before_or_after_the_command():
    assert parser().parse_args(["run"]).verbosity == console.NORMAL
    assert parser().parse_args(["-v", "run"]).verbosity == console.VERBOSE
    assert parser().parse_args(["run", "-q"]).verbosity == console.QUIET
    with pytest.raises(SystemExit):
        parser().parse_args(["run", "-q", "-v"])


@pytest.mark.parametrize("argv, out", [
    (["run"], "out/paper"),
    (["run", "wavy_wall"], "out/wavy_wall"),
    (["run", "some/where/mine.yaml"], "out/mine"),
    (["run", "paper", "--out", "x"], "x"),
    (["compare", "tilted_wall"], "out/tilted_wall_compare"),
    (["faults"], "out/paper_faults"),
    (["margins", "curved_wall"], "out/curved_wall_margins"),
    (["graph"], "out/paper_graph.svg"),
])
def test_out_defaults_to_the_scenario_name(argv, out):
    args = parser().parse_args(argv)
    suffix = {"run": "", "compare": "_compare", "faults": "_faults", "margins": "_margins",
              "graph": "_graph.svg"}[argv[0]]
    assert _out(args, suffix) == Path(out)


def test_a_sweep_goes_to_out_and_its_file_name_by_default(tmp_path, monkeypatch):
    from grinding.analysis import sweep_run

    given = []
    monkeypatch.setattr(sweep_run, "run_sweep_command",
                        lambda path, out, **kwargs: given.append(out) or 0)
    assert cli(["sweep", str(tmp_path / "robust.yaml")])[0] == 0
    assert cli(["sweep", "robust.yaml", "--out", "elsewhere"])[0] == 0
    assert given == [Path("out/robust"), Path("elsewhere")]


class _Terminal:
    """A stderr that says it is a terminal (tqdm draws its bar there)."""

    def __init__(self):
        import io

        self.text = io.StringIO()

    def isatty(self):
        return True

    def write(self, text):
        return self.text.write(text)

    def flush(self):
        pass


@pytest.mark.parametrize("level, terminal, shown", [
    (console.NORMAL, True, "bar"), (console.NORMAL, False, None),
    (console.VERBOSE, False, "lines"), (console.VERBOSE, True, "bar"),
    (console.QUIET, True, None), (console.QUIET, False, None),
])
def test_progress_is_a_bar_on_a_terminal_and_lines_only_when_verbose(level, terminal, shown,
                                                                     monkeypatch):
    import io

    err = _Terminal() if terminal else io.StringIO()
    monkeypatch.setattr(sys, "stderr", err)
    console.set_verbosity(level)
    try:
        report = console.progress("run", unit="s")
        for i in range(21):
            report(0.5 * i, 10.0)
    finally:
        console.set_verbosity(console.NORMAL)
    text = (err.text if terminal else err).getvalue()
    if shown is None:
        assert text == ""
    elif shown == "lines":  # one line per tenth of the way, none repeated
        assert text.splitlines() == [f"run: t = {t:.2f} / 10.00 s" for t in range(11)]
    else:
        assert "100%" in text and "t = 10.00 / 10.00 s" in text and "<00:00" in text


def test_metrics_json_rounds_floats_to_six_significant_digits(tmp_path):
    from grinding.analysis.metrics import METRIC_DIGITS, write_json

    path = tmp_path / "metrics.json"
    write_json({"t_s": 1.2345678901, "list": [0.1 + 0.2, float("nan")], "n": 3,
                "nested": {"f_N": 90.00000000000003, "ok": True}}, path, digits=METRIC_DIGITS)
    assert json.loads(path.read_text()) == {"t_s": 1.23457, "list": [0.3, None], "n": 3,
                                            "nested": {"f_N": 90.0, "ok": True}}
