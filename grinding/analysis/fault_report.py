"""The fault matrix's report: ``faults.md`` (the requirements table, the safe-state table, the
regression snapshot) and ``faults.json``; ``run_faults_command`` is what
``grinding faults --out DIR`` runs."""

import math
from pathlib import Path

from grinding import console
from grinding.analysis import faults
from grinding.analysis.fault_judging import REQUIREMENTS, SAFE_STOP_REQUIREMENTS
from grinding.analysis.metrics import write_json
from grinding.model.operating_point import checked
from grinding.scenario import Scenario, load_scenario, writable_dir


def _cell(value, digits=1) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "**no**"
    if isinstance(value, dict):  # a safe stop
        return f"{value['cause']} at {value['t_s']:.3f} s"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    if isinstance(value, list):
        return ", ".join(map(str, value)) or "none"
    return str(value)


REQUIREMENT_COLUMNS = (
    ("fault", "fault", 0), ("meets_requirements", "meets requirements", 0),
    ("failed", "failed", 0),
    ("normal_force_max_after_impact_N", "max F after impact (N)", 1),
    ("normal_force_limit_N", "limit (N)", 0),
    ("actuation_nonfinite_samples", "non-finite actuation", 0),
    ("t_fault_end_s", "fault ends (s)", 2),
    ("force_back_in_band_s", "\\|F - F_d\\| < 5 N from (s)", 2),
    ("force_recovery_deadline_s", "deadline (s)", 2),
    ("position_error_along_wall_max_mm", "error along wall (mm)", 1),
    ("joint_limits_reached", "joint limits reached", 0),
    ("safe_stop", "safe stop", 0))
SAFE_STATE_COLUMNS = (
    ("fault", "fault", 0), ("meets_requirements", "meets requirements", 0),
    ("failed", "failed", 0), ("safe_stop", "safe stop", 0),
    ("trip_deadline_s", "trip deadline (s)", 3),
    ("force_below_threshold_from_s", "F < 1 N from (s)", 3),
    ("force_release_deadline_s", "deadline (s)", 3),
    ("held_from_s", "held from (s)", 3), ("held_target", "held at", 0),
    ("held_distance_min_mm", "min (mm)", 2), ("held_distance_max_mm", "max (mm)", 2),
    ("held_speed_max_mm_s", "max speed held (mm/s)", 3),
    ("normal_force_max_after_impact_N", "max F after impact (N)", 1),
    ("actuation_nonfinite_samples", "non-finite actuation", 0),
    ("joint_limits_reached", "joint limits reached", 0))
SNAPSHOT_COLUMNS = (
    ("fault", "fault", 0), ("within_snapshot", "within snapshot", 0),
    ("peak_normal_force_N", "peak F (N)", 1),
    ("force_error_max_from_onset_N", "max \\|F - F_d\\| from onset (N)", 1),
    ("snapshot_error_N", "snapshot (N)", 1),
    ("recovery_from_onset_s", "recovery from onset (s)", 2),
    ("snapshot_recovery_s", "snapshot (s)", 2), ("t_fault_s", "onset (s)", 2),
    ("description", "fault", 0))


def matrix_markdown(rows: list, columns=REQUIREMENT_COLUMNS) -> str:
    """The rows as a Markdown table of ``columns`` ((key, title, digits), ...)."""
    lines = ["| " + " | ".join(title for _, title, _ in columns) + " |",
             "|" + "---|" * len(columns)]
    for row in rows:
        lines.append("| " + " | ".join(_cell(row.get(key), digits) for key, _, digits
                                        in columns) + " |")
    return "\n".join(lines) + "\n"


def write_matrix(rows: list, out_dir) -> None:
    """Writes ``faults.md`` (the requirements table, then the regression snapshot) and
    ``faults.json`` (the rows) to ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    met = sum(row["meets_requirements"] for row in rows)
    ride = [row for row in rows if "expected_cause" not in row]
    sustained = [row for row in rows if "expected_cause" in row]

    def listed(requirements):
        return "\n".join(f"- `{key}`: {text}" for key, text in requirements.items())
    text = (f"# Fault matrix\n\n{met} of {len(rows)} faults meet the requirements "
            f"(grinding/analysis/fault_judging.py says where each comes from).\n\n"
            f"## Faults to ride through\n\n{listed(REQUIREMENTS)}\n\n"
            f"A sensor fault ends with its window; a wall feature's onset and end are when "
            f"the disc, in contact, first overlaps it; impacts and 'none' last the whole "
            f"run (the force error counts from the end of the impact window).\n\n"
            + matrix_markdown(ride))
    if sustained:
        text += ("\n## Sustained faults: the safe state\n\n"
                 f"{listed(SAFE_STOP_REQUIREMENTS)}\n\n" + matrix_markdown(
                     sustained, SAFE_STATE_COLUMNS))
    text += ("\n## Regression snapshot (not requirements)\n\nThe seed-0 value plus ~30 %: "
             "flags a change of behaviour, says nothing about whether it is good enough.\n\n"
             + matrix_markdown(ride, SNAPSHOT_COLUMNS))
    (out / "faults.md").write_text(text)
    write_json(rows, out / "faults.json")


def run_faults_command(out_dir, names=None, end_time: float | None = None,
                       scenario=None, save_logs: bool = False, workers: int | None = 1,
                       scheduler: str | None = None) -> int:
    """``grinding faults --out DIR``: runs the matrix on ``scenario`` (a Scenario, a shipped
    scenario's name or a YAML path; default the paper's scenario), writes ``faults.md`` and ``faults.json`` to ``out_dir`` (with
    ``save_logs``, each run's logs to ``out_dir/logs/<fault>.npz``) and prints the table.
    Returns 0 when every fault meets the requirements, else 1; a bad scenario, fault name
    or out folder raises ScenarioError (the CLI prints it and exits 2). ``end_time`` (s)
    overrides every fault's ``end_s`` (a run shorter than its recovery deadline plus
    ``HOLD_S`` does not show ``force_recovery``). ``workers``, ``scheduler``: ``run_matrix``'s."""
    base = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    checked(base)  # the arm's model checked before any fault runs (exit 2)
    out = writable_dir(out_dir)
    logs_dir = writable_dir(out / "logs") if save_logs else None
    order = [f.name for f in faults.FAULTS] if names is None else list(names)
    report = console.progress("faults", unit="faults", digits=1, name=None)

    shares = {}  # each fault's share of its end time done

    def progress(name, t, end):
        shares[name] = min(t / end, 1.0)
        report(sum(shares.values()), len(order), name)

    rows = faults.run_matrix(base, names, end_time, progress, logs_dir, workers, scheduler)
    report(len(order), len(order))
    write_matrix(rows, out)
    print(matrix_markdown(rows), end="")
    print(f"fault matrix -> {out}/faults.md, {out}/faults.json")
    return 0 if all(row["meets_requirements"] for row in rows) else 1
