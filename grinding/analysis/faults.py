"""The fault matrix: one run per named fault, judged against requirements.

Each fault in ``FAULTS`` is a small scenario override, YAML merged onto a base scenario
(``apply_fault``), optionally on another wall first (``Fault.base``, a file of
``grinding/scenarios/``): sensor faults through ``Scenario.faults`` (radars dead, spiking or
noisy, during the approach or while sliding, on the flat, the tilted and the curved wall;
the F/T sensor biased, noisy, dropping samples or saturating; the grinding impacts scaled)
and the wall features of ``Scenario.wall`` (a hole, a step, the wall's edge, a change of
stiffness). ``run_matrix`` simulates each for its ``Fault.end_s`` and
``grinding.analysis.fault_judging.evaluate`` judges the run against the requirements, the
same for every fault to ride through; ``fault_report`` writes the tables.

Apart from the requirements, each fault keeps a *regression snapshot*: the largest force
error from the onset and the time from the onset until the error stays in the band,
measured at seed 0 with ~30 % margin (``Fault.snapshot_error_N``,
``Fault.snapshot_recovery_s``). It flags a change of behaviour; it says nothing about
whether a fault is handled well enough.

**Sustained faults** (``Fault.safe_stop``, the cause the supervisor must name: the F/T sensor
non-finite or frozen, the encoders frozen, the radars dark in contact, from
``SUSTAINED_ONSET_S`` to the end) are judged by the safe state they must reach instead.
"""

import dataclasses as dc
import math
from pathlib import Path

from pydrake.common.yaml import yaml_dump_typed, yaml_load

from grinding.analysis.fault_judging import (HOLD_S, RECOVERY_DEADLINE_S, REQUIREMENTS,
                                             SAFE_STOP_REQUIREMENTS, detection_s, evaluate,
                                             safe_state_s)
from grinding.analysis.metrics import compute_metrics
from grinding.model.operating_point import operating_point
from grinding.scenario import Scenario, ScenarioError, load_scenario, yaml_text
from grinding.scenario.fields import merge
from grinding.scenario.shipped import SCENARIOS_DIR
from grinding.simulate import save_logs, simulate
from grinding.systems.safety.supervisor import CAUSES

APPROACH = (0.7, 1.0)
"""s: (start, duration) of the approach window: from 2.1 cm before the wall (the tool at
0.1 m/s) until 0.46 s after the fault-free contact at ~1.24 s."""
SLIDING = (2.5, 1.0)
"""s: (start, duration) of the sliding window (the default of ``Scenario.faults``): the tool
90 N on the wall, moving along +y at up to 0.1 m/s."""
END_S = 4.5
"""s: how long a wall feature or a whole-run fault runs: contact at ~1.24 s, the force ramp
done by ~1.75 s, sliding along +y from ~2.24 s; the disc's first pass ends at ~3.9 s with
its centre 5 cm past ``feature_y`` (the features' onsets are at ~1.2-2.3 s), then
``HOLD_S``."""


@dc.dataclass(frozen=True)
class Fault:
    """One entry of the matrix: a name, what it does, the YAML merged onto the base, how
    long it runs and its regression snapshot."""

    name: str
    description: str
    override: str
    """YAML, merged key by key onto the base scenario (``apply_fault``)."""
    snapshot_error_N: float
    """N: regression snapshot of ``force_error_max_from_onset_N`` (measured + ~30 %)."""
    snapshot_recovery_s: float
    """s: regression snapshot of ``recovery_from_onset_s`` (measured + ~30 %)."""
    base: str = ""
    """A file of ``grinding/scenarios/`` (``tilted_wall.yaml``) merged onto the base
    scenario before ``override``: the fault on that wall. Empty: the base as given."""
    end_s: float = END_S
    """s: how long the fault runs: ``HOLD_S`` past its recovery deadline at the least."""
    safe_stop: str = ""
    """A sustained fault: the cause (``grinding.systems.safety.supervisor.CAUSES``) the supervisor
    must trip on; it is judged against ``SAFE_STOP_REQUIREMENTS`` and has no snapshot.
    Empty: a fault to ride through (``REQUIREMENTS``)."""

    @property
    def requirements(self) -> dict:
        """The requirements this fault is judged against."""
        return SAFE_STOP_REQUIREMENTS if self.safe_stop else REQUIREMENTS

    def __post_init__(self):
        if self.base and not (SCENARIOS_DIR / self.base).is_file():
            raise ScenarioError(f"fault {self.name}: base = {self.base!r}: no such file in "
                                f"{SCENARIOS_DIR}")
        for field in ("snapshot_error_N", "snapshot_recovery_s", "end_s"):
            value = getattr(self, field)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ScenarioError(f"fault {self.name}: {field} = {value!r}: must be a "
                                    "finite number >= 0")
        if self.safe_stop and self.safe_stop not in CAUSES:
            raise ScenarioError(f"fault {self.name}: safe_stop = {self.safe_stop!r}: not a "
                                f"cause (known: {', '.join(CAUSES)})")


def _sensor_fault(name, description, faults, window=SLIDING, base="", **kwargs):
    """A sensor fault acting in ``window`` (``APPROACH`` or ``SLIDING``); ``faults`` is the
    YAML of its ``Scenario.faults`` keys. It runs ``HOLD_S`` past its recovery deadline."""
    start, duration = window
    return Fault(name, description,
                 f"faults: {{{faults}, start_s: {start}, duration_s: {duration}}}", base=base,
                 end_s=start + duration + RECOVERY_DEADLINE_S + HOLD_S, **kwargs)


SUSTAINED_ONSET_S = 2.5
"""s: when a sustained fault starts: the tool 90 N on the wall, sliding (``SLIDING``)."""


def _sustained_fault(name, description, faults, cause):
    """A sensor fault from ``SUSTAINED_ONSET_S`` to the end, which the supervisor must turn
    into the safe state; it runs until ``HOLD_S`` into the hold (the default scenario's
    times)."""
    op = operating_point(Scenario())
    return Fault(name, description,
                 f"faults: {{{faults}, start_s: {SUSTAINED_ONSET_S}, duration_s: 1000.0}}",
                 snapshot_error_N=0.0, snapshot_recovery_s=0.0, safe_stop=cause,
                 end_s=round(SUSTAINED_ONSET_S + detection_s(op, cause) + safe_state_s(op)
                             + HOLD_S + 0.1, 1))


_DEAD_ALL = "radars_dead: [1, 2, 3, 4]"
_SPIKES = "radar_spike_m: 0.05, radar_spike_probability: 0.1"
_NOISE = "radar_noise_std: 0.005"
_TILTED, _CURVED = "tilted_wall.yaml", "curved_wall.yaml"

FAULTS = [
    Fault("none", "no fault (the base scenario)", "",
          snapshot_error_N=2.8, snapshot_recovery_s=0.0),
    # Radars during the approach (0.7-1.7 s; contact at ~1.24 s without faults).
    _sensor_fault("approach_radar_1_dead", "radar 1 gives no return 0.7-1.7 s, approaching",
                  "radars_dead: [1]", APPROACH, snapshot_error_N=2.8, snapshot_recovery_s=0.0),
    _sensor_fault("approach_radars_1_2_dead", "radars 1 and 2 give no return 0.7-1.7 s, "
                  "approaching: no wall plane, the approach holds", "radars_dead: [1, 2]",
                  APPROACH, snapshot_error_N=2.8, snapshot_recovery_s=0.0),
    _sensor_fault("approach_radars_all_dead", "all four radars give no return 0.7-1.7 s, "
                  "approaching: blind, the approach holds", _DEAD_ALL, APPROACH,
                  snapshot_error_N=2.8, snapshot_recovery_s=0.0),
    _sensor_fault("approach_radar_spikes", "each radar sample +50 mm with probability 0.1, "
                  "0.7-1.7 s, approaching", _SPIKES, APPROACH,
                  snapshot_error_N=9.1, snapshot_recovery_s=0.99),
    # The noise leaves the tool tilted 0.47 deg at contact (1.69 s): the rim touches first
    # (CoP 80 mm off centre) and the force lags the ramp by 16 N until the face squares up;
    # back in band 1.14 s after the onset.
    _sensor_fault("approach_radar_noise", "radar noise burst, 5 mm std, 0.7-1.7 s, "
                  "approaching", _NOISE, APPROACH, snapshot_error_N=21.0,
                  snapshot_recovery_s=1.5),
    # On the 10 degree wall and the 1 m column, approaching and sliding (2.5-3.5 s).
    _sensor_fault("tilted_approach_radars_2_3_dead", "10 deg wall: radars 2 and 3 (the near "
                  "side) dark 0.7-1.7 s while the tool turns to the wall",
                  "radars_dead: [2, 3]", APPROACH, _TILTED,
                  snapshot_error_N=3.7, snapshot_recovery_s=0.0),
    _sensor_fault("tilted_sliding_radars_all_dead", "10 deg wall: all four radars dark "
                  "2.5-3.5 s, sliding", _DEAD_ALL, SLIDING, _TILTED,
                  snapshot_error_N=0.7, snapshot_recovery_s=0.0),
    # The approach after the blind spell is the fault-free one: the disc touches the column
    # at 2.29 s along its centre line, a contact ~20 times softer than the face; the seek's
    # push raises the 1 N that starts the ramp by 2.343 s and the force lags the ramp by
    # up to 6.8 N, back within 5 N at 2.498 s (deadline 2.70 s).
    _sensor_fault("curved_approach_radars_all_dead", "1 m column: all four radars dark "
                  "0.7-1.7 s, approaching", _DEAD_ALL, APPROACH, _CURVED,
                  snapshot_error_N=8.7, snapshot_recovery_s=2.33),
    # Blind, the disc's face no longer turns with the column: the centre of pressure drifts
    # 22.5 mm off centre (the integral holds) and the force sags to 88.2 N; when the radars
    # return the disc turns back and the force dips to 83.6 N (3.54 s), back within 5 N at
    # 3.58 s; 91.1 N at the most after.
    _sensor_fault("curved_sliding_radars_all_dead", "1 m column: all four radars dark "
                  "2.5-3.5 s, sliding: the orientation holds while the wall's normal turns "
                  "by 0.1 rad", _DEAD_ALL, SLIDING, _CURVED,
                  snapshot_error_N=8.0, snapshot_recovery_s=1.40),
    _sensor_fault("curved_sliding_radar_spikes", "1 m column: radar samples +50 mm with "
                  "probability 0.1, 2.5-3.5 s, sliding", _SPIKES, SLIDING, _CURVED,
                  snapshot_error_N=3.6, snapshot_recovery_s=0.0),
    _sensor_fault("curved_sliding_radar_noise", "1 m column: radar noise burst, 5 mm std, "
                  "2.5-3.5 s, sliding", _NOISE, SLIDING, _CURVED,
                  snapshot_error_N=4.0, snapshot_recovery_s=0.0),
    # The F/T sensor while sliding, the disturbance, the wall.
    _sensor_fault("ft_bias_x_5N", "F/T bias of +5 N along x_S (reads 5 N less push), "
                  "appearing in contact, 2.5-3.5 s", "ft_bias: [0, 0, 0, 5, 0, 0]",
                  snapshot_error_N=6.7, snapshot_recovery_s=1.31),
    Fault("ft_bias_x_5N_from_start", "F/T bias of +5 N along x_S from the start (tared "
          "away in free space), whole run",
          "sensors: {force_torque: {bias: [0, 0, 0, 5, 0, 0]}}",
          snapshot_error_N=2.8, snapshot_recovery_s=0.0),
    _sensor_fault("ft_noise", "F/T noise burst, 5 N and 0.5 N m std, 2.5-3.5 s",
                  "ft_noise_std: [0.5, 0.5, 0.5, 5, 5, 5]",
                  snapshot_error_N=2.7, snapshot_recovery_s=0.0),
    _sensor_fault("ft_dropout", "F/T samples dropped (NaN) with probability 0.2, 2.5-3.5 s",
                  "ft_dropout_probability: 0.2", snapshot_error_N=0.6, snapshot_recovery_s=0.0),
    # Clipped below F_final the reading never reaches 90 N: the force loop pushes on and only
    # the safety layer's ceiling (f_trip = 126 N) holds the true force (36.5 N over F_d).
    _sensor_fault("ft_saturation_80N", "F/T clips at 80 N and 8 N m (below F_final), "
                  "2.5-3.5 s", "ft_saturation_N: 80",
                  snapshot_error_N=40.0, snapshot_recovery_s=1.5),
    Fault("impacts_x5", "grinding impacts 5 times stronger (10 N m), whole run",
          "faults: {impact_factor: 5}", snapshot_error_N=2.8, snapshot_recovery_s=0.0),
    Fault("wall_hole", "a 0.1 m square hole centred at y = 0.1 m (under the disc's rim from "
          "the first contact on)",
          "wall: {feature: hole, feature_y: 0.1}", snapshot_error_N=3.7,
          snapshot_recovery_s=0.0),
    # Riding over the edge on the upper level only, the disc pivots about it (the centre of
    # pressure up to 21 mm off centre: the integral holds) and the force sags to 84.9 N;
    # landing on the lower level it peaks at 94.5 N, back within 5 N at 3.484 s (deadline
    # 3.60 s).
    Fault("wall_step_5mm", "the surface steps 5 mm back past y = 0.1 m",
          "wall: {feature: step, feature_y: 0.1, step_depth: 0.005}",
          snapshot_error_N=6.6, snapshot_recovery_s=1.15),
    # The leading radars go dark past the edge: EdgeStop pulls the reference back until the
    # disc hangs over the edge as a pass along it needs (the rim 17.3 mm past it at the
    # most, the tilt 0.07 deg).
    Fault("wall_edge", "the wall ends at y = 0.1 m: the radars see it, the slide stops "
          "with the disc on the wall",
          "wall: {feature: edge, feature_y: 0.1}",
          snapshot_error_N=0.55, snapshot_recovery_s=0.0),
    Fault("wall_stiffness_x10", "the wall 10 times stiffer past y = 0.1 m",
          "wall: {feature: stiffness_change, feature_y: 0.1, stiffness_factor: 10}",
          snapshot_error_N=10.5, snapshot_recovery_s=0.98),
    # Sustained: the safe state (SAFE_STOP_REQUIREMENTS).
    _sustained_fault("ft_nonfinite_sustained", "F/T reads NaN from 2.5 s on, sliding",
                     "ft_dropout_probability: 1.0", "ft_nonfinite"),
    _sustained_fault("ft_frozen_sustained", "F/T repeats one reading from 2.5 s on, sliding",
                     "ft_frozen: true", "ft_frozen"),
    _sustained_fault("encoders_frozen_sustained", "the encoders repeat one reading from "
                     "2.5 s on, sliding", "encoders_frozen: true", "encoders_frozen"),
    _sustained_fault("encoders_joint_5_frozen_sustained", "joint 5's encoder repeats one "
                     "reading from 2.5 s on, the other joints live, sliding",
                     "encoders_frozen_joints: [5]", "encoders_frozen"),
    _sustained_fault("radars_dark_in_contact", "all four radars dark from 2.5 s on, in "
                     "contact", _DEAD_ALL, "radars_dark"),
]
"""The fault matrix, in the order it is run and reported."""

FAULTS_BY_NAME = {f.name: f for f in FAULTS}


def apply_fault(base: Scenario, fault: Fault | str) -> Scenario:
    """``base`` with the fault's ``base`` file, then its override, merged onto it (checked as
    ``load_scenario`` does)."""
    fault = FAULTS_BY_NAME[fault] if isinstance(fault, str) else fault
    texts = ([(SCENARIOS_DIR / fault.base).read_text()] if fault.base else []) \
        + [fault.override]
    # A text of comments only loads as None: nothing to merge.
    layers = [layer for layer in (yaml_load(data=t) for t in texts if t.strip()) if layer]
    if not layers:
        return base
    merged = yaml_load(data=yaml_dump_typed(base))
    for layer in layers:
        merged = merge(merged, layer)
    return load_scenario(text=yaml_text(merged))


def run_fault(base: Scenario, fault: Fault, end_time: float | None = None, progress=None):
    """Simulates ``base`` with ``fault`` to ``end_time`` (s; default ``fault.end_s``) and
    returns (run, metrics, row). ``progress(t, end_time)`` is called while it runs."""
    run = simulate(apply_fault(base, fault), progress=progress,
                   end_time=fault.end_s if end_time is None else end_time)
    metrics = compute_metrics(run)
    row = evaluate(fault, run, metrics)
    row["description"] = fault.description
    return run, metrics, row


def run_matrix(base: Scenario, names=None, end_time: float | None = None,
               progress=None, logs_dir=None, workers: int | None = 1,
               scheduler: str | None = None) -> list:
    """Runs ``base`` with each fault of ``names`` (default: all of ``FAULTS``), each to its
    ``end_s`` or to ``end_time`` (s) if given, and returns one row (a dict, see
    ``evaluate``) per fault, in the order of ``names``. With ``logs_dir`` each run's logs
    are written there as ``<fault>.npz``. One fault after the other in this process when
    ``workers`` is 1 (``progress(name, t, end_time)`` is called while each one runs), else
    several at once on ``grinding.analysis.sweep_run.executor``'s pool of ``workers`` (None:
    one per core) or the Dask cluster at ``scheduler`` (``progress(name, end_time,
    end_time)`` as each one ends): the runs do not depend on each other, and the rows are
    the same."""
    names = [f.name for f in FAULTS] if names is None else list(names)
    unknown = [n for n in names if n not in FAULTS_BY_NAME]
    if unknown:
        raise ScenarioError(f"faults {unknown}: unknown (known: {', '.join(FAULTS_BY_NAME)})")
    if scheduler is None and (workers == 1 or len(names) < 2):
        rows = []
        for name in names:
            report = None if progress is None else (
                lambda t, end, name=name: progress(name, t, end))
            rows.append(_matrix_row(base, name, end_time, logs_dir, report))
        return rows
    import concurrent.futures as cf

    from grinding.analysis.sweep_run import executor

    text = yaml_dump_typed(base)
    with executor(workers, scheduler) as (pool, _):
        futures = {pool.submit(_matrix_row, text, name, end_time, logs_dir): name
                   for name in names}
        for future in cf.as_completed(futures):
            if progress is not None:
                end = FAULTS_BY_NAME[futures[future]].end_s if end_time is None else end_time
                progress(futures[future], end, end)
        return [future.result() for future in futures]


def _matrix_row(base, name: str, end_time, logs_dir, progress=None) -> dict:
    """``run_matrix``'s row of the fault ``name`` on ``base`` (a Scenario, or its YAML in a
    worker process), its logs written into ``logs_dir`` unless it is None."""
    base = load_scenario(text=base) if isinstance(base, str) else base
    run, _, row = run_fault(base, FAULTS_BY_NAME[name], end_time, progress)
    if logs_dir is not None:
        save_logs(run, Path(logs_dir) / f"{name}.npz")
    return row
