"""The fault matrix: one run per named fault, and how the controller coped (issue 6).

Each fault in ``FAULTS`` is a small scenario override, YAML merged onto a base scenario
(``apply_fault``): sensor faults through ``Scenario.faults`` (radars dead, spiking or noisy;
the F/T sensor biased, noisy, dropping samples or saturating; the grinding impacts scaled)
and the wall features of ``Scenario.wall`` (a hole, a step, the wall's edge, a change of
stiffness). ``run_matrix`` simulates each and returns one row per fault:

- ``survived``: the run completed, no limit of ``grinding.metrics.limits`` tripped (the
  normal force after the impact window never above 1.5 F_final, the joints' torque,
  velocity and position limits) and no NaN in the logged actuation;
- ``peak_normal_force_N``: the largest true normal force of the run (``contact_truth``);
- ``force_error_max_N``: the largest |F - F_d| after the impact window (t > t_contact +
  ``grinding.metrics.IMPACT_WINDOW_S``), F the true normal force, F_d the controller's
  force reference (eq. 14 as the force loop holds it: after a lost contact it seeks at F_0);
  ``force_error_max_from_onset_N``: the same from the fault's onset on;
- ``recovery_s``: from the fault's onset to the first moment after which |F - F_d| stays
  below ``RECOVERY_BAND_N`` until the end; 0 if it never leaves the band, None if it never
  returns (or the run stopped early). The onset is ``faults.start_s`` for the sensor and
  disturbance faults, and for a wall feature the first moment the disc's rim reaches it.

``write_matrix`` writes ``faults.md`` (a Markdown table) and ``faults.json``;
``run_faults_command`` is what ``grinding faults --out DIR`` runs.
"""

import dataclasses as dc
import math
import sys
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_dump, yaml_dump_typed, yaml_load

from grinding.metrics import IMPACT_WINDOW_S, compute_metrics, write_json
from grinding.plant.contact_monitor import SIGNALS
from grinding.plant.wall import X_W_surface
from grinding.scenario import Scenario, ScenarioError, load_scenario, writable_dir

RECOVERY_BAND_N = 5.0
"""N: the force error band a run must return to (and stay in) to have recovered."""
DISC_RADIUS = 0.09
"""m: the grinding disc's radius (180 mm disc, urdf/grinding_arm.urdf)."""


@dc.dataclass(frozen=True)
class Fault:
    """One entry of the matrix: a name, what it does, and the YAML merged onto the base."""

    name: str
    description: str
    override: str
    """YAML, merged key by key onto the base scenario (``apply_fault``)."""


FAULTS = [
    Fault("none", "no fault (the base scenario)", ""),
    Fault("radar_1_dead", "radar 1 gives no return in the fault window",
          "faults: {radars_dead: [1]}"),
    Fault("radars_1_2_dead", "radars 1 and 2 give no return in the fault window",
          "faults: {radars_dead: [1, 2]}"),
    Fault("radars_all_dead", "all four radars give no return in the fault window",
          "faults: {radars_dead: [1, 2, 3, 4]}"),
    Fault("radar_spikes", "each radar sample +50 mm with probability 0.1 in the fault window",
          "faults: {radar_spike_m: 0.05, radar_spike_probability: 0.1}"),
    Fault("radar_noise", "radar noise burst, 5 mm std in the fault window",
          "faults: {radar_noise_std: 0.005}"),
    Fault("ft_bias_x_5N", "F/T bias of +5 N along x_S (reads 5 N less push) in the fault window",
          "faults: {ft_bias: [0, 0, 0, 5, 0, 0]}"),
    Fault("ft_noise", "F/T noise burst, 5 N and 0.5 N m std in the fault window",
          "faults: {ft_noise_std: [0.5, 0.5, 0.5, 5, 5, 5]}"),
    Fault("ft_dropout", "F/T samples dropped (NaN) with probability 0.2 in the fault window",
          "faults: {ft_dropout_probability: 0.2}"),
    Fault("ft_saturation_100N", "F/T clips at 100 N and 10 N m in the fault window",
          "faults: {ft_saturation_N: 100}"),
    Fault("impacts_x5", "grinding impacts 5 times stronger (10 N m), whole run",
          "faults: {impact_factor: 5}"),
    Fault("wall_hole", "a 0.1 m square hole centred at y = 0.1 m",
          "wall: {feature: hole, feature_y: 0.1}"),
    Fault("wall_step_5mm", "the surface steps 5 mm back past y = 0.1 m",
          "wall: {feature: step, feature_y: 0.1, step_depth: 0.005}"),
    Fault("wall_edge", "the wall ends at y = 0.1 m",
          "wall: {feature: edge, feature_y: 0.1}"),
    Fault("wall_stiffness_x10", "the wall 10 times stiffer past y = 0.1 m",
          "wall: {feature: stiffness_change, feature_y: 0.1, stiffness_factor: 10}"),
]
"""The fault matrix, in the order it is run and reported."""

FAULTS_BY_NAME = {f.name: f for f in FAULTS}


def _merge(base: dict, override: dict) -> dict:
    out = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def apply_fault(base: Scenario, fault: Fault | str) -> Scenario:
    """``base`` with the fault's YAML merged onto it (checked as ``load_scenario`` does)."""
    fault = FAULTS_BY_NAME[fault] if isinstance(fault, str) else fault
    override = yaml_load(data=fault.override) if fault.override.strip() else None
    if not override:
        return base
    merged = _merge(yaml_load(data=yaml_dump_typed(base)), override)
    return load_scenario(text=yaml_dump(merged))


def fault_onset(scenario: Scenario, run) -> float:
    """s: when the fault starts to act. A sensor or disturbance fault: ``faults.start_s``;
    a wall feature: the first sample at which the disc's rim reaches ``feature_y`` along
    the wall's horizontal axis (inf if it never does)."""
    if scenario.wall.feature == "none":
        return scenario.faults.start_s
    X_WS = X_W_surface(scenario.wall)
    y_S = (run.logs["p_tcp"] - X_WS.translation()) @ X_WS.rotation().matrix()[:, 1]
    reached = y_S + DISC_RADIUS >= scenario.wall.feature_y
    return float(run.t[np.argmax(reached)]) if reached.any() else math.inf


def _finite_max(x) -> float:
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    return float(np.max(x)) if x.size else math.nan


def evaluate(name: str, run, metrics: dict) -> dict:
    """One row of the matrix from a run and its metrics (see the module docstring)."""

    s = run.scenario
    f_n = run.logs["contact_truth"][:, SIGNALS.index("f_normal")]
    f_d = run.logs["f_d"][:, 0]
    error = np.abs(f_n - f_d)
    after_impact = run.t > metrics["t_contact_s"] + IMPACT_WINDOW_S
    limits = metrics["limits"]
    tripped = [key.removesuffix("_tripped") for key, value in limits.items()
               if key.endswith("_tripped") and value]
    actuation_nan = bool(np.any(np.isnan(run.logs["actuation"])))
    why = ([f"failed: {run.failure}"] if run.failure else []) + tripped \
        + (["NaN actuation"] if actuation_nan else [])
    onset = fault_onset(s, run)
    recovery = None
    if run.failure is None and math.isfinite(onset) and len(run.t):
        late = run.t >= onset
        outside = np.flatnonzero(late & ~(error < RECOVERY_BAND_N))  # NaN counts as outside
        if outside.size == 0:
            recovery = 0.0
        elif outside[-1] + 1 < len(run.t):
            recovery = float(run.t[outside[-1] + 1] - onset)
    return {
        "fault": name,
        "survived": not why,
        "why": "; ".join(why),
        "peak_normal_force_N": _finite_max(f_n),
        "force_error_max_N": _finite_max(error[after_impact]),
        "force_error_max_from_onset_N": _finite_max(error[run.t >= onset]),
        "recovery_s": recovery,
        "t_fault_s": onset,
        "t_contact_s": metrics["t_contact_s"],
        "normal_force_max_after_impact_N": limits["normal_force_max_after_impact_N"],
        "sim_time_s": metrics["sim_time_s"],
    }


def run_matrix(base: Scenario, names=None, end_time: float = 6.0, progress=None) -> list:
    """Runs ``base`` with each fault of ``names`` (default: all of ``FAULTS``) to
    ``end_time`` (s) and returns one row (a dict, see the module docstring) per fault.
    ``progress(name, t, end_time)`` is called while each one runs."""
    from grinding.simulate import simulate

    names = [f.name for f in FAULTS] if names is None else list(names)
    unknown = [n for n in names if n not in FAULTS_BY_NAME]
    if unknown:
        raise ScenarioError(f"faults {unknown}: unknown (known: {', '.join(FAULTS_BY_NAME)})")
    rows = []
    for name in names:
        scenario = apply_fault(base, name)
        report = None if progress is None else (
            lambda t, end, name=name: progress(name, t, end))
        run = simulate(scenario, end_time=end_time, progress=report)
        row = evaluate(name, run, compute_metrics(run))
        row["description"] = FAULTS_BY_NAME[name].description
        rows.append(row)
    return rows


def _cell(value, digits=1) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "**no**"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


COLUMNS = (("fault", "fault", 0), ("survived", "survived", 0),
           ("peak_normal_force_N", "peak F (N)", 1),
           ("force_error_max_N", "max \\|F - F_d\\| after impact (N)", 1),
           ("force_error_max_from_onset_N", "max \\|F - F_d\\| from onset (N)", 1),
           ("recovery_s", "recovery (s)", 2), ("t_fault_s", "onset (s)", 2),
           ("why", "why not", 0), ("description", "fault", 0))


def matrix_markdown(rows: list) -> str:
    """The rows as a Markdown table."""
    lines = ["| " + " | ".join(title for _, title, _ in COLUMNS) + " |",
             "|" + "---|" * len(COLUMNS)]
    for row in rows:
        lines.append("| " + " | ".join(_cell(row.get(key), digits) for key, _, digits
                                        in COLUMNS) + " |")
    return "\n".join(lines) + "\n"


def write_matrix(rows: list, out_dir) -> None:
    """Writes ``faults.md`` (a Markdown table) and ``faults.json`` (the rows) to ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    header = (f"# Fault matrix\n\nsurvived: completed, no limit tripped (normal force "
              f"after the impact window <= 1.5 F_final, joint limits), no NaN actuation. "
              f"Recovery: from the onset until |F - F_d| stays below {RECOVERY_BAND_N:g} N "
              f"to the end.\n\n")
    (out / "faults.md").write_text(header + matrix_markdown(rows))
    write_json(rows, out / "faults.json")


def run_faults_command(out_dir, names=None, end_time: float = 6.0, scenario=None) -> int:
    """``grinding faults --out DIR``: runs the matrix on ``scenario`` (a YAML path; default
    the paper's scenario), writes ``faults.md`` and ``faults.json`` to ``out_dir`` and prints
    the table. Returns 0 when every fault was survived, else 1; a bad scenario, fault name
    or out folder raises ScenarioError (the CLI prints it and exits 2)."""
    base = load_scenario(scenario)
    out = writable_dir(out_dir)
    shown = {}

    def progress(name, t, end):
        tenth = int(10 * t / end)
        if shown.get(name, -1) < tenth:
            shown[name] = tenth
            print(f"{name}: t = {t:.2f} / {end:.2f} s", file=sys.stderr, flush=True)

    rows = run_matrix(base, names, end_time, progress)
    write_matrix(rows, out)
    print(matrix_markdown(rows), end="")
    print(f"fault matrix -> {out}/faults.md, {out}/faults.json")
    return 0 if all(row["survived"] for row in rows) else 1
