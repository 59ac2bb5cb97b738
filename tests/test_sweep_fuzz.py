"""Property-based fuzzing of sweep files: a mutated sweep file either validates
(``grinding sweep --check``: every case expanded and checked as a scenario against its
arm, nothing run) or the CLI exits 2 with one line naming the key, axis, field or
distribution (or, for YAML that does not parse, its line and column); never a traceback.

Each example starts from a shipped sweep (``grinding/scenarios/sweeps/``, its ``base:``
made absolute so that it loads from a temporary folder, at most 2 draws and 2 values per
grid so that a valid one checks in well under a second) or a small generated one, and
applies one to three mutations: a top-level key set to a wrong type or an out-of-range or
non-finite number (``cases: 0``, ``-1``, ``1.5``, huge), a distribution renamed or given
bad parameters (uniform with low > high, log_uniform with a bound <= 0, normal with a
negative standard deviation, the wrong number of them, count_from of a float field,
reciprocal_of no field), a ``values`` or ``choice`` list emptied, retyped or given a bad
item, an axis renamed, retyped or given a second kind, an unknown or a missing key, a
field or a key nested in the wrong place, an alias; then maybe damages the text: a tag, a
key given twice, a syntax error, a top-level list or scalar, bytes that are not UTF-8, an
empty file. The CLI's ``main`` runs in-process. Derandomized: the suite sees the same
examples every time (``FUZZ_SEED`` changes them, ``FUZZ_EXAMPLES`` their number).
"""

import copy
import dataclasses as dc
import datetime
import os
import re

import yaml
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

from grinding.analysis.faults import SCENARIOS_DIR
from grinding.scenario import Scenario
from grinding.analysis.sweep import DRAWS, KEYS, KINDS
from rigs import cli

EXAMPLES = int(os.environ.get("FUZZ_EXAMPLES", 300))
SWEEPS = SCENARIOS_DIR / "sweeps"


def _shipped(path) -> dict:
    data = yaml.safe_load(path.read_text())
    if "base" in data:
        data["base"] = str((path.parent / data["base"]).resolve())
    return data


SHIPPED = [_shipped(p) for p in sorted(SWEEPS.glob("*.yaml"))]
BASE_FILES = [None] + [str(SCENARIOS_DIR / n) for n in (
    "paper.yaml", "tilted_wall.yaml", "curved_wall.yaml", "realistic_sensors.yaml")]
AXES = {  # valid specs the generated sweeps pick from
    "seed": {"count_from": 0},
    "controller.K_PF": {"values": [0.5, 0.8]},
    "controller.transition": {"choice": ["smooth", "direct"]},
    "contact.pressure_stiffness": {"log_uniform": [4.0e6, 8.0e7]},
    "wall.yaw_deg": {"uniform": [-15.0, 15.0]},
    "wall.pitch_deg": {"uniform": [-10.0, 10.0]},
    "task.force": {"normal": [90.0, 5.0]},
    "wall.feature": {"choice": ["none", "hole"]},  # on a cylinder: a case the scenario refuses
    "sensors.radars.noise_std": {"values": [0.0, 1.0e-4]},
    "wall": {"choice": [{"wall.shape": "flat"},
                        {"wall.shape": "cylinder", "wall.radius": {"uniform": [0.5, 2.0]},
                         "controller.wall_curvature_max": {"reciprocal_of": "wall.radius"}}]},
}
RANDOM = {"seed", "controller.transition", "contact.pressure_stiffness", "wall.yaw_deg",
          "wall.pitch_deg", "task.force", "wall.feature", "wall"}


@st.composite
def base_sweep(draw) -> dict:
    """A valid sweep of at most a few cases: a shipped one cut short, or a generated one."""
    if draw(st.booleans()):
        data = copy.deepcopy(draw(st.sampled_from(SHIPPED)))
        if "cases" in data:
            data["cases"] = min(data["cases"], draw(st.integers(1, 2)))
        for spec in data.get("axes", {}).values():
            if len(spec.get("values", [])) > 2:
                n = len(spec["values"])
                keep = draw(st.sets(st.integers(0, n - 1), min_size=1, max_size=2))
                spec["values"] = [spec["values"][i] for i in sorted(keep)]
        return data
    data = {}
    base = draw(st.sampled_from(BASE_FILES))
    if base is not None:
        data["base"] = base
    for key, values in (("end_time", st.sampled_from([0.5, 2.0, 10.0])),
                        ("seed", st.integers(0, 100)), ("keep_worst", st.integers(0, 5))):
        if draw(st.booleans()):
            data[key] = draw(values)
    names = draw(st.lists(st.sampled_from(sorted(AXES)), min_size=1, max_size=3, unique=True))
    if any(n in RANDOM for n in names) and draw(st.booleans()):
        data["cases"] = draw(st.integers(1, 2))
    data["axes"] = {n: copy.deepcopy(AXES[n]) for n in names}
    return data


def _paths(data, prefix=()):
    """Every path into ``data`` (through mappings and lists), the root's () first."""
    yield prefix
    items = data.items() if isinstance(data, dict) else enumerate(data) \
        if isinstance(data, list) else ()
    for key, value in list(items):
        yield from _paths(value, prefix + (key,))


def _get(data, path):
    for key in path:
        data = data[key]
    return data


def _inside(target, value) -> bool:
    """Whether ``target`` is ``value`` or in it (by identity: an alias shares objects)."""
    if target is value:
        return True
    items = value.values() if isinstance(value, dict) else value \
        if isinstance(value, list) else ()
    return any(_inside(target, v) for v in items)


def _is_draw(value) -> bool:
    return isinstance(value, dict) and len(value) == 1 and next(iter(value)) in DRAWS


HUGE = [10**6, 10**9, 2**64, 10**400]
BAD = {  # per top-level key: values out of range or of the wrong type (some are fine)
    "cases": [0, -1, 1.5, True, "3", None, float("nan"), 1e300, 1, 2] + HUGE,
    "seed": [-1, 1.5, "0", True, None, float("inf"), 0, 7, 2**64, 10**400],
    "end_time": [0, -1, -0.0, float("nan"), float("inf"), "1.0", True, None, 1e-300,
                 10**400, 0.5],
    "keep_worst": [-1, 1.5, True, None, "3", 0, 10**9],
    "base": [None, 3, "", "nothing.yaml", "/", "a\x00b", "a" * 300,
             str(SWEEPS / "realistic_seeds.yaml"), str(SCENARIOS_DIR / "walls"),
             str(SCENARIOS_DIR / "tilted_wall.yaml")],
}
WRONG_TYPES = st.sampled_from(["abc", "", True, None, [], [1, 2], {"a": 1}, {}, 3, 1.5,
                               [[1.0, 2.0]], "1.0", "nan", datetime.date(2024, 1, 1),
                               b"\x00\x01", {1, 2}])


def _nested(n: int) -> list:
    """1.0 in n lists, one in the other."""
    value = 1.0
    for _ in range(n):
        value = [value]
    return value


DEEP = st.sampled_from([3, 17, 40, 300]).map(_nested)
BAD_NUMBERS = st.one_of(
    st.sampled_from([float("nan"), float("inf"), float("-inf"), 0, 0.0, -1, -1.0, 1e-300,
                     1e300, -1e300, 1e308, -1e308, 2**64, 10**400, 0.5, 1.5, 100.0]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**20), 10**20))
BAD_PAIRS = st.sampled_from([
    [1.0, 0.0], [0.0, 0.0], [-1.0, 0.0], [0.0, -1.0], [-5.0, 5.0], [5.0], [], [1, 2, 3],
    [float("nan"), 1.0], [0.0, float("inf")], [-1e308, 1e308], [1e-300, 1e300], ["a", 1],
    [True, 2], None, 3, "0, 1", {"low": 0, "high": 1}, [[0, 1], [1, 2]], [10**400, 1],
    [0, 10**400], [90.0, -5.0], [4.0e6, 8.0e7]])
DRAW_NAMES = ["gauss", "Uniform", "loguniform", "log-uniform", "lognormal", "range", "value",
              "", "normal ", 1] + list(KINDS)
UNKNOWN_KEYS = ["case", "axis", "Seed", "_private", "runs", "ends_time", 1, "base ", "x.y"]
UNKNOWN_FIELDS = ["wall.radiu", "wall.yaw", "wall", "controller", "K_PF", "seed ",
                  "task.force.value", "controller.wrist", "foo", "Wall.radius", "task.area"]


MUTATIONS = ["top", "top", "distribution", "distribution", "list", "list", "variant", "axis",
             "axis", "missing", "extra", "nesting", "alias", "scale"]


@st.composite
def mutate(draw, data):
    """Applies one of ``MUTATIONS`` to ``data`` (the sweep, in place); returns (the
    mutation, the path it touched)."""
    kind = draw(st.sampled_from(MUTATIONS))
    paths = list(_paths(data))
    if kind == "top":
        key = draw(st.sampled_from(sorted(BAD) + ["axes"] + UNKNOWN_KEYS[:4]))
        value = draw(st.sampled_from(BAD[key]) if key in BAD else WRONG_TYPES)
        if key == "axes" and isinstance(value, dict) and value:
            value = {"seed": value}  # an axis whose spec is no kind
        data[key] = value
        return kind, key
    if kind == "distribution":
        sites = [p for p in paths if _is_draw(_get(data, p))]
        if not sites:
            return kind, None
        path = draw(st.sampled_from(sites))
        spec = _get(data, path)
        (name, arg), = spec.items()
        what = draw(st.sampled_from(["rename", "params", "params", "second", "wrong"]))
        if what == "rename":
            spec[draw(st.sampled_from(DRAW_NAMES))] = spec.pop(name)
        elif what == "params":
            spec[name] = draw(
                st.sampled_from([1.5, -1, "0", True, None, 10**400, [0], 3]) if name ==
                "count_from" else st.sampled_from(["wall.radiu", "wall.shape", "seed", 3, [],
                                                   None, "task.force", "controller.K_PF"])
                if name == "reciprocal_of" else BAD_PAIRS)
        elif what == "second":
            spec[draw(st.sampled_from([k for k in KINDS if k != name]))] = copy.deepcopy(arg)
        else:  # a draw where a list of values or a variant's value was expected
            spec[name] = draw(st.sampled_from([{"uniform": [0, 1]}, {"values": [1, 2]},
                                               [{"normal": [0, 1]}]]))
        return kind, path
    if kind == "list":
        sites = [p for p in paths if p and p[-1] in ("values", "choice")
                 and isinstance(_get(data, p), list)]
        if not sites:
            return kind, None
        path = draw(st.sampled_from(sites))
        items = _get(data, path)
        what = draw(st.sampled_from(["empty", "retype", "append", "append", "remove",
                                     "nest", "item"]))
        if what == "empty":
            items.clear()
        elif what == "retype":
            _get(data, path[:-1])[path[-1]] = draw(WRONG_TYPES)
        elif what == "append":
            items.append(draw(st.one_of(
                st.sampled_from(items or [0]).map(copy.deepcopy), WRONG_TYPES, BAD_NUMBERS,
                st.sampled_from([{}, {"uniform": [0, 1]}, {"wall.shape": "round"},
                                 {"wall.radius": {"uniform": [0.1, 0.2]}}]))))
        elif what == "remove" and items:
            items.pop(draw(st.integers(0, len(items) - 1)))
        elif what == "nest":
            _get(data, path[:-1])[path[-1]] = [items]
        elif items:
            items[draw(st.integers(0, len(items) - 1))] = draw(st.one_of(WRONG_TYPES,
                                                                        BAD_NUMBERS, DEEP))
        return kind, path
    if kind == "variant":  # a mapping of fields inside a group's values or choice
        sites = [p for p in paths if len(p) >= 2 and p[-2] in ("values", "choice")
                 and isinstance(_get(data, p), dict)]
        if not sites:
            return kind, None
        path = draw(st.sampled_from(sites))
        variant = _get(data, path)
        what = draw(st.sampled_from(["unknown", "remove", "value", "value"]))
        if what == "unknown":
            variant[draw(st.sampled_from(UNKNOWN_FIELDS))] = draw(WRONG_TYPES)
        elif what == "remove" and variant:
            variant.pop(draw(st.sampled_from(sorted(variant, key=str))))
        elif variant:
            field = draw(st.sampled_from(sorted(variant, key=str)))
            variant[field] = draw(st.one_of(WRONG_TYPES, BAD_NUMBERS, DEEP))
        return kind, path
    if kind == "axis":
        axes = data.get("axes")
        if not isinstance(axes, dict) or not axes:
            return kind, None
        name = draw(st.sampled_from(sorted(axes, key=str)))
        what = draw(st.sampled_from(["rename", "rekind", "second", "retype", "conflict"]))
        if what == "rename":
            new = draw(st.sampled_from(UNKNOWN_FIELDS + sorted(AXES) + ["wall.shape", 7]))
            axes[new] = axes.pop(name)
            return kind, ("axes", new)
        spec = axes[name]
        if what == "rekind" and isinstance(spec, dict) and len(spec) == 1:
            (old, arg), = spec.items()
            spec[draw(st.sampled_from(DRAW_NAMES))] = spec.pop(old)
        elif what == "second" and isinstance(spec, dict):
            spec[draw(st.sampled_from(KINDS))] = draw(st.sampled_from([[1, 2], [0.5, 1.0],
                                                                       0]))
        elif what == "retype":
            axes[name] = draw(WRONG_TYPES)
        elif what == "conflict":  # two axes setting one field
            axes[draw(st.sampled_from(["wall.shape", "seed", "wall.radius", "grid"]))] = \
                {"values": [{"wall.shape": "flat"}] if draw(st.booleans()) else ["flat"]}
        return kind, ("axes", name)
    if kind == "missing":
        path = draw(st.sampled_from(paths[1:] or [()]))
        if path:
            parent = _get(data, path[:-1])
            parent.pop(path[-1])
        return kind, path
    if kind == "extra":
        sites = [p for p in paths if isinstance(_get(data, p), dict)]
        path = draw(st.sampled_from(sites or [()]))
        target = _get(data, path) if sites else data
        target[draw(st.sampled_from(UNKNOWN_KEYS + UNKNOWN_FIELDS + list(KEYS)))] = draw(
            st.one_of(WRONG_TYPES, st.sampled_from([{"uniform": [0, 1]}, {"values": [1]}])))
        return kind, path
    if kind == "nesting":  # a key and its value moved into another mapping
        a = draw(st.sampled_from(paths[1:] or [()]))
        sites = [p for p in paths if isinstance(_get(data, p), dict) and p[:len(a)] != a]
        if not a or not sites or not isinstance(_get(data, a[:-1]), dict):
            return kind, a
        b = draw(st.sampled_from(sites))
        value = _get(data, a[:-1]).pop(a[-1])
        _get(data, b)[a[-1]] = value
        return kind, b + (a[-1],)
    if kind == "alias":  # the same object at two places: YAML writes an anchor and an alias
        a, b = (draw(st.sampled_from(paths[1:] or [()])) for _ in "ab")
        if not a or not b or b[:len(a)] == a or a[:len(b)] == b \
                or _inside(_get(data, b[:-1]), _get(data, a)):  # no cycle
            return kind, a
        _get(data, b[:-1])[b[-1]] = _get(data, a)
        return kind, b
    # A plausible change of a number: often still a valid sweep.
    sites = [p for p in paths if p and isinstance(_get(data, p), float)]
    if sites:
        path = draw(st.sampled_from(sites))
        _get(data, path[:-1])[path[-1]] *= draw(st.floats(0.5, 2.0))
        return kind, path
    return kind, None


TEXT_DAMAGE = ["none"] * 8 + ["truncate", "insert", "tag", "duplicate", "top-level", "bytes",
                              "empty"]


@st.composite
def sweep_file(draw):
    """(bytes of a sweep file, the mutations, how its text was damaged, the data)."""
    data = draw(base_sweep())
    done = [draw(mutate(data)) for _ in range(draw(st.integers(1, 3)))]
    text = yaml.safe_dump(data, sort_keys=False, default_flow_style=None)
    damage = draw(st.sampled_from(TEXT_DAMAGE))
    if damage == "truncate":
        text = text[:draw(st.integers(0, len(text)))]
    elif damage == "insert":
        i = draw(st.integers(0, len(text)))
        text = text[:i] + draw(st.sampled_from(["{", "]", ": :", "\t", "- ", "'", "&", "*x",
                                                "!", "%", "\n  -", "\x00", "<<: *x\n"])) \
            + text[i:]
    elif damage == "tag":
        tag = draw(st.sampled_from(["!!python/object:os.system", "!Gaussian", "!!set",
                                    "!!omap", "!!binary", "!!timestamp", "!uniform"]))
        at = draw(st.sampled_from(["top", "axes:", "values:", "choice:", "uniform:"]))
        text = f"{tag}\n{text}" if at == "top" else text.replace(at, f"{at} {tag}", 1)
    elif damage == "duplicate":
        line = draw(st.sampled_from([ln for ln in text.splitlines() if ln] or ["seed: 0"]))
        text = text + line + "\n"
    elif damage == "top-level":
        text = draw(st.sampled_from(["- " + text.replace("\n", "\n  "), "42\n", "null\n",
                                     "0\n", "false\n", "''\n", "just words\n",
                                     "[1, 2, 3]\n"]))
    elif damage == "empty":
        text = draw(st.sampled_from(["", "\n", "# nothing here\n", "---\n"]))
    raw = text.encode()
    if damage == "bytes":
        i = draw(st.integers(0, len(raw)))
        raw = raw[:i] + draw(st.sampled_from([b"\xff", b"\xc3\x28", b"\x80abc"])) + raw[i:]
    return raw, done, damage, data


SCENARIO_TOP = tuple(f.name for f in dc.fields(Scenario))
SCENARIO_FIELD = re.compile(r"(?:the scenario|arm\.urdf = |(?:%s)\b)" % "|".join(SCENARIO_TOP))
WHERE = re.compile(
    r"(?P<key>base|end_time|seed|cases|keep_worst)(?::| =) "
    r"|(?P<unknown>.+?): unknown key"
    r"|expected a mapping with keys "
    r"|axes(?::| =) "
    r"|axes '.*' and '.*' both set \S"
    r"|axes\.(?P<axis>.+?)(?:[.\[:]|$)"
    r"|case \d+(?: \(.*?\))?: (?P<case>.*)")


def _names_what_is_wrong(message: str, path, damage: str, data) -> bool:
    """A file-level error says what (YAML's line and column, not UTF-8, empty); any other
    names, after the file, what it is about: a top-level key (``cases = 0``), an unknown
    key, an axis (``axes.wall.yaw_deg.uniform``, an axis the file has), two axes setting one
    field, or a case with the scenario field it breaks (``case 1 (...): wall.yaw_deg``)."""
    if message.startswith(f"grinding: sweep file {str(path)!r} "):
        return bool(re.search(r"YAML at line \d+, column \d+: |is not UTF-8 text \(byte "
                              r"0x[0-9a-f]{2} at line \d+, column \d+\)|is empty ", message))
    prefix = f"grinding: {path}: "
    if not message.startswith(prefix):
        return False
    rest = message[len(prefix):]
    match = WHERE.match(rest)
    if match is None:
        return False
    if match["case"] is not None:
        return bool(SCENARIO_FIELD.match(match["case"]))
    if match["axis"] is not None and damage == "none" and isinstance(data.get("axes"), dict):
        return any(rest.startswith(f"axes.{name}") for name in data["axes"])
    return True


def test_fuzzed_sweeps_validate_or_exit_2_naming_what_is_wrong(tmp_path):
    path = tmp_path / "fuzzed.yaml"
    seen = {"loaded": 0, "rejected": 0}
    tried = {"damage": set(), "mutation": set()}

    @seed(int(os.environ.get("FUZZ_SEED", 15)))
    @settings(max_examples=EXAMPLES, deadline=None, database=None,
              suppress_health_check=list(HealthCheck))
    @given(sweep_file())
    def check(example):
        raw, done, damage, data = example
        tried["damage"].add(damage)
        tried["mutation"].update(kind for kind, _ in done)
        path.write_bytes(raw)
        code, out, err = cli(["sweep", str(path), "--check"])
        assert "Traceback" not in err
        if code == 0:
            seen["loaded"] += 1
            assert re.match(r"sweep ok: \d+ cases? ", out) and not err, (out, err)
            return
        seen["rejected"] += 1
        assert code == 2, (code, err, raw[:300])
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("grinding: "), err
        assert _names_what_is_wrong(lines[0], path, damage, data), (lines[0], done, damage)

    check()
    print(seen)
    # Every mutation and every damage of the text the docstring lists was tried.
    assert tried["damage"] == set(TEXT_DAMAGE) and tried["mutation"] == set(MUTATIONS), tried
    # Both outcomes are exercised: some mutations keep a valid sweep (a missing key takes
    # its default, a number within its range), most do not.
    assert seen["loaded"] >= EXAMPLES // 20 and seen["rejected"] >= EXAMPLES // 2, seen
