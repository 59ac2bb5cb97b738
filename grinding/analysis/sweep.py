"""Sweeps and Monte Carlo: many runs of one scenario; the sweep file and its cases.

A sweep file (YAML) names a base scenario and axes over scenario fields by dotted name::

    base: ../realistic_sensors.yaml     # a scenario file, relative to this file, or a shipped
                                        # scenario's name (realistic_sensors); omitted: defaults
    end_time: 10.0                      # s simulated per case; omitted: each case's whole path
    seed: 0                             # seeds the draws below (not the scenarios' own ``seed``)
    cases: 100                          # random draws (default 1)
    keep_worst: 3                       # the worst cases per headline metric kept as scenarios
    axes:
      controller.K_PF: {values: [0.5, 0.8]}                 # a grid: every value, every draw
      seed: {count_from: 0}                                  # draw i gets 0 + i
      contact.pressure_stiffness: {log_uniform: [4.0e6, 8.0e7]}
      wall.yaw_deg: {uniform: [-15.0, 15.0]}
      task.force: {normal: [90.0, 5.0]}                      # [mean, standard deviation]
      wall.feature: {choice: [none, hole]}                   # one of the listed values per draw
      wall:                                                  # coupled fields: variants
        choice:
          - {wall.shape: flat}
          - wall.shape: cylinder
            wall.radius: {uniform: [0.5, 2.0]}
            controller.wall_curvature_max: {reciprocal_of: wall.radius}

An axis named by a scenario field sets that field; any other name is a group of coupled fields
whose ``values`` (grid) or ``choice`` (drawn) are variants, each a mapping of fields to values or
to draws (``uniform``, ``log_uniform``, ``normal``, ``count_from``, ``reciprocal_of``). The cases
are every combination of the grid axes times ``cases`` draws: the same draws at every grid point
(common random numbers, so a grid axis's effect is not confounded with the draws). Each axis
draws from its own stream, ``numpy.random.default_rng([seed, axis, ...])``, so adding an axis
leaves the others' draws as they were.

The file is read as a scenario file is (UTF-8, no key twice, no tags, YAML 1.2's ``4e6``).
Every case is a full scenario checked by ``grinding.scenario.load_scenario`` and against its
arm's model (``grinding.model.operating_point.checked``) before anything runs (``expand``); a
bad key, axis,
field, distribution or value raises ``SweepError`` naming it (``grinding sweep --check`` stops
there: ``check_sweep_command``). A sweep has at most ``MAX_CASES`` cases.
``grinding.analysis.sweep_run`` runs the cases and writes their results.
"""

from __future__ import annotations

import copy
import dataclasses as dc
import difflib
import hashlib
import itertools
import math
import typing
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_dump_typed, yaml_load

from grinding.model.operating_point import checked
from grinding.scenario import (Scenario, ScenarioError, load_scenario, parse_yaml, read_text,
                               show, yaml_text)
from grinding.scenario.fields import all_fields, get_field, leaf_type, not_a_field, set_field
from grinding.scenario.shipped import resolve

DRAWS = ("uniform", "log_uniform", "normal", "count_from", "reciprocal_of")
"""Per-draw values a field can take (inside a variant too)."""
KINDS = ("values", "choice") + DRAWS
KEYS = ("base", "end_time", "seed", "cases", "keep_worst", "axes")
MAX_CASES = 100_000
"""Grid points times draws: more is a typo (``cases: 1000000``), not a sweep to run."""
NUMBER_FIELDS = (float, typing.Optional[float])
"""The fields a draw (``uniform``, ...) can set and ``reciprocal_of`` can read."""


class SweepError(ScenarioError):
    """A sweep that cannot be run; the message names the file, axis, field or case."""


@dc.dataclass(frozen=True)
class Draw:
    """Where one field's value comes from: ``kind`` is ``const`` or one of ``DRAWS``."""

    kind: str
    arg: typing.Any

    def sample(self, rng: np.random.Generator, n: int) -> list:
        """The n draws' values (Python scalars; ``reciprocal_of`` is resolved per case)."""
        if self.kind == "const":
            return [self.arg] * n
        if self.kind == "uniform":
            values = rng.uniform(*self.arg, size=n)
        elif self.kind == "log_uniform":
            values = np.exp(rng.uniform(*np.log(self.arg), size=n))
        elif self.kind == "normal":
            values = rng.normal(*self.arg, size=n)
        elif self.kind == "count_from":
            return [int(self.arg) + i for i in range(n)]
        else:
            return [None] * n
        return [float(v) for v in values]


@dc.dataclass(frozen=True)
class Axis:
    """One axis: ``mode`` grid (every variant), choice (one drawn per draw) or fixed (one
    variant); each variant maps fields to ``Draw``s."""

    name: str
    mode: str
    variants: tuple


@dc.dataclass(frozen=True)
class Case:
    index: int
    values: dict
    """field -> value set by the axes (absent: a variant that does not set it)."""
    scenario: Scenario
    yaml: str
    """The scenario as YAML, what a worker receives."""
    digest: str
    """sha256 of ``yaml``, first 16 hex digits: how a resumed sweep recognises the case."""


@dc.dataclass(frozen=True)
class Sweep:
    path: Path
    base: Scenario
    axes: tuple
    end_time: float | None = None
    seed: int = 0
    cases: int = 1
    keep_worst: int = 3

    @property
    def fields(self) -> list:
        """Every swept field, in the order the axes name them (results.csv's columns)."""
        return list(dict.fromkeys(f for a in self.axes for v in a.variants for f in v))


def _number(value) -> float | None:
    """A finite YAML number as a float (an int too big for a float is not one), else None."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    try:
        number = float(value)
    except OverflowError:
        return None
    return number if math.isfinite(number) else None


def _kind_of(hint) -> str:
    """What a field of type ``hint`` holds, in words (for messages)."""
    if typing.get_origin(hint) is typing.Union:
        (item,) = [a for a in typing.get_args(hint) if a is not type(None)]
        return f"{_kind_of(item)} or null"
    if typing.get_origin(hint) is list:
        return "a list"
    return {float: "a number", int: "a whole number", str: "a string",
            bool: "true or false"}.get(hint, getattr(hint, "__name__", str(hint)))


def _plain(value, depth: int = 0) -> bool:
    """Whether ``value`` is YAML's plain data, lists and mappings at most 16 deep: what a
    scenario field can be given."""
    if isinstance(value, (list, dict)) and depth >= 16:
        return False
    if isinstance(value, list):
        return all(_plain(v, depth + 1) for v in value)
    if isinstance(value, dict):
        return all(isinstance(k, str) and _plain(v, depth + 1) for k, v in value.items())
    return value is None or isinstance(value, (str, int, float, bool))


def _field_error(where: str, field) -> SweepError:
    return SweepError(not_a_field(where, field))


def _const(at: str, value) -> Draw:
    if not _plain(value):
        raise SweepError(f"{at}: {show(value)} is not a plain YAML value (a number, a string, "
                         "true/false, null, or lists and mappings of them, at most 16 deep)")
    return Draw("const", value)


def _parse_draw(where: str, field: str, spec) -> Draw:
    """A field's value in a variant: a constant, or a mapping naming one of ``DRAWS``."""
    hint = leaf_type(field)
    if hint is None:
        raise _field_error(where, field)
    if not isinstance(spec, dict):
        return _const(f"{where}.{field}", spec)
    if len(spec) != 1 or next(iter(spec)) not in DRAWS:
        raise SweepError(f"{where}.{field}: {show(spec)} must be a value or one mapping with "
                         f"a key among {', '.join(DRAWS)}")
    (kind, arg), = spec.items()
    at = f"{where}.{field}.{kind}"
    if kind == "count_from":
        if hint is not int or isinstance(arg, bool) or not isinstance(arg, int):
            raise SweepError(f"{at}: counts whole numbers: needs an int field and an int start "
                             f"(got {field}, {_kind_of(hint)}, from {show(arg)})")
        return Draw(kind, arg)
    if hint not in NUMBER_FIELDS:
        raise SweepError(f"{at}: draws numbers, but {field} is {_kind_of(hint)} (use values "
                         "or choice)")
    if kind == "reciprocal_of":
        if not isinstance(arg, str) or leaf_type(arg) not in NUMBER_FIELDS:
            raise SweepError(f"{at}: {show(arg)} is not a scenario field holding a number")
        return Draw(kind, arg)
    pair = [_number(x) for x in arg] if isinstance(arg, list) and len(arg) == 2 else None
    if pair is None or None in pair:
        raise SweepError(f"{at}: {show(arg)} must be two finite numbers "
                         + {"normal": "[mean, standard deviation]"}.get(kind, "[low, high]"))
    lo, hi = pair
    ok = {"uniform": lo <= hi and math.isfinite(hi - lo), "log_uniform": 0 < lo <= hi,
          "normal": hi >= 0}[kind]
    if not ok:
        raise SweepError(f"{at}: {show(arg)} must be " + {
            "uniform": "[low, high] with low <= high (and high - low a finite number)",
            "log_uniform": "[low, high] with 0 < low <= high",
            "normal": "[mean, standard deviation] with a standard deviation >= 0"}[kind])
    return Draw(kind, (lo, hi))


def _parse_axis(prefix: str, name: str, spec) -> Axis:
    """Axis ``name`` of ``axes`` (``prefix`` names the file and ``axes`` in messages)."""
    where = f"{prefix}.{name}"
    if not isinstance(spec, dict) or len(spec) != 1 or next(iter(spec)) not in KINDS:
        raise SweepError(f"{where}: {show(spec)} must be one mapping with a key among "
                         + ", ".join(KINDS))
    (kind, arg), = spec.items()
    is_field = leaf_type(name) is not None
    if kind in DRAWS:
        if not is_field:
            raise _field_error(where, name)
        return Axis(name, "fixed", ({name: _parse_draw(prefix, name, spec)},))
    if not isinstance(arg, list) or not arg:
        raise SweepError(f"{where}.{kind}: {show(arg)} must be a non-empty list")
    mode = "grid" if kind == "values" else "choice"
    if is_field:
        return Axis(name, mode, tuple({name: _const(f"{where}.{kind}[{i}]", v)}
                                      for i, v in enumerate(arg)))
    variants = []
    for i, variant in enumerate(arg):
        at = f"{where}.{kind}[{i}]"
        if not isinstance(variant, dict):
            close = difflib.get_close_matches(name, all_fields(), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise SweepError(f"{at}: {show(variant)} is not a mapping of scenario fields to "
                             f"values ({name!r} is not a scenario field, so its {kind} are "
                             f"variants{hint})")
        if not variant:
            raise SweepError(f"{at}: an empty variant (a group's variants are mappings of "
                             "scenario fields)")
        variants.append({str(f): _parse_draw(at, str(f), v) for f, v in variant.items()})
    return Axis(name, mode, tuple(variants))


def _whole(where: str, value, low: int, high: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low \
            or high is not None and value > high:
        allowed = f">= {low}" + ("" if high is None else f" and <= {high}")
        raise SweepError(f"{where} = {show(value)}: must be a whole number {allowed}")
    return value


def load_sweep(path) -> Sweep:
    """Reads and checks a sweep file (the module docstring); SweepError names what is wrong."""
    path = Path(path)
    source = f"sweep file {str(path)!r}"
    try:
        data = parse_yaml(read_text(path, source), source, "sweep file")
    except ScenarioError as error:
        raise SweepError(str(error)) from None
    if not isinstance(data, dict):
        raise SweepError(f"{path}: expected a mapping with keys {', '.join(KEYS)}, got "
                         f"{show(data)}")
    for key in data:
        if key not in KEYS:
            close = difflib.get_close_matches(str(key), KEYS, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise SweepError(f"{path}: {show(key)}: unknown key{hint} (keys: "
                             f"{', '.join(KEYS)})")
    base = data.get("base")
    if base is None:
        scenario = Scenario()
    elif not isinstance(base, str):
        raise SweepError(f"{path}: base = {show(base)}: must be a shipped scenario's name or "
                         "a scenario file's path")
    else:
        try:
            scenario = load_scenario(resolve(base, path.parent).resolve())
        except ScenarioError as error:
            raise SweepError(f"{path}: base: {error}") from None
        except ValueError as error:  # a NUL byte in the path
            raise SweepError(f"{path}: base = {show(base)}: not a path ({error})") from None
    end_time = data.get("end_time")
    if end_time is not None:
        end_time = _number(end_time)
        if end_time is None or end_time <= 0:
            raise SweepError(f"{path}: end_time = {show(data['end_time'])}: must be a "
                             "positive number of seconds (or omitted: each case's whole path)")
    axes_data = data.get("axes")
    if axes_data is None:
        axes_data = {}
    if not isinstance(axes_data, dict):
        raise SweepError(f"{path}: axes = {show(axes_data)}: expected a mapping of axis names "
                         "to specs")
    axes = tuple(_parse_axis(f"{path}: axes", str(name), spec)
                 for name, spec in axes_data.items())
    seen = {}
    for axis in axes:
        for field in dict.fromkeys(f for v in axis.variants for f in v):
            if field in seen:
                raise SweepError(f"{path}: axes {seen[field]!r} and {axis.name!r} both set "
                                 f"{field}")
            seen[field] = axis.name
    sweep = Sweep(path, scenario, axes, end_time,
                  seed=_whole(f"{path}: seed", data.get("seed", 0), 0),
                  cases=_whole(f"{path}: cases", data.get("cases", 1), 1, MAX_CASES),
                  keep_worst=_whole(f"{path}: keep_worst", data.get("keep_worst", 3), 0))
    random = any(a.mode == "choice" or any(d.kind in DRAWS for v in a.variants
                                           for d in v.values()) for a in axes)
    if sweep.cases > 1 and not random:
        raise SweepError(f"{path}: cases = {sweep.cases}: no axis draws anything, so the "
                         "cases would be identical (use a grid, or a draw)")
    grid = [len(a.variants) for a in axes if a.mode == "grid"]
    if math.prod(grid) * sweep.cases > MAX_CASES:
        raise SweepError(f"{path}: axes: the grid ({' x '.join(map(str, grid))} points) times "
                         f"cases = {sweep.cases} is {math.prod(grid) * sweep.cases} cases, more "
                         f"than {MAX_CASES} (grinding.analysis.sweep.MAX_CASES)")
    return sweep


def expand(sweep: Sweep) -> list:
    """Every case of ``sweep``, each checked as ``load_scenario`` checks a file."""
    n = sweep.cases
    # Per axis: the variant of each grid point (grid) or draw (choice), and each variant's
    # fields' n draws.
    picks, samples = [], []
    for a, axis in enumerate(sweep.axes):
        rng = np.random.default_rng([sweep.seed, a])
        picks.append(rng.integers(len(axis.variants), size=n) if axis.mode == "choice"
                     else None)
        samples.append([{f: d.sample(np.random.default_rng([sweep.seed, a, v, k]), n)
                         for k, (f, d) in enumerate(variant.items())}
                        for v, variant in enumerate(axis.variants)])
    grid = [a for a, axis in enumerate(sweep.axes) if axis.mode == "grid"]
    base = yaml_load(data=yaml_dump_typed(sweep.base))
    cases = []
    points = itertools.product(*(range(len(sweep.axes[a].variants)) for a in grid))
    for point in points:
        chosen = dict(zip(grid, point))
        for i in range(n):
            values, derived = {}, {}
            for a, axis in enumerate(sweep.axes):
                v = chosen[a] if a in chosen else int(picks[a][i]) if axis.mode == "choice" \
                    else 0
                for field, draw in axis.variants[v].items():
                    if draw.kind == "reciprocal_of":
                        derived[field] = draw.arg
                    else:
                        values[field] = samples[a][v][field][i]
            cases.append(_make_case(sweep, len(cases), base, values, derived))
    return cases


def _make_case(sweep: Sweep, index: int, base: dict, values: dict, derived: dict) -> Case:
    tree = copy.deepcopy(base)
    for field, value in values.items():
        set_field(tree, field, value)
    where = f"{sweep.path}: case {index}"
    for field, source in derived.items():
        x = values.get(source, get_field(tree, source))
        if not _number(x) or not math.isfinite(1.0 / x):
            raise SweepError(f"{where}: {field}: reciprocal_of {source} = {show(x)}, not a "
                             "finite number whose reciprocal is finite")
        values[field] = 1.0 / x
        set_field(tree, field, values[field])
    ordered = {f: values[f] for f in sweep.fields if f in values}
    try:
        scenario = load_scenario(text=yaml_text(tree))
        checked(scenario)  # against the arm's model too, before anything runs
    except ScenarioError as error:
        shown = ", ".join(f"{f} = {_short(v)}" for f, v in ordered.items())
        raise SweepError(f"{where}{f' ({shown})' if shown else ''}: {error}") from None
    text = yaml_dump_typed(scenario)
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    return Case(index, ordered, scenario, text, digest)


def _short(value) -> str:
    return f"{value:.6g}" if isinstance(value, float) else show(value, limit=40)


def check_sweep_command(path) -> int:
    """What ``grinding sweep --check`` runs: reads the sweep file and expands every case,
    each checked as a scenario and against its arm as a run checks it (``expand``), runs
    none; prints ``sweep ok: N cases ...`` and returns 0 (a bad file raises SweepError)."""
    sweep = load_sweep(path)
    cases = expand(sweep)
    points = len(cases) // sweep.cases
    print(f"sweep ok: {len(cases)} case{'s' * (len(cases) != 1)} ({points} grid "
          f"point{'s' * (points != 1)} x {sweep.cases} draw{'s' * (sweep.cases != 1)}), "
          "each a valid scenario for its arm; nothing run")
    return 0
