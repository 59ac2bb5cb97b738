"""Property-based fuzzing of scenario files: a mutated scenario either loads and
runs a few closed-loop steps (``grinding check``) or the CLI exits 2 with one line naming
the field (or, for YAML that does not parse, its line and column); never a traceback.

Each example starts from a whole scenario (every field written out: the paper's, the
tilted or the curved wall) and applies one to three mutations: a wrong type, an
out-of-range or non-finite number, a list of the wrong length, a missing or an extra key,
a field nested in the wrong place, an alias, a tag, a key given twice, a syntax error, a
top-level list or scalar, bytes that are not UTF-8. The CLI's ``main`` runs in-process;
only the scenarios that load are built and stepped. Derandomized: the suite sees the same
examples every time (``FUZZ_SEED`` changes them, ``FUZZ_EXAMPLES`` their number).
"""

import copy
import dataclasses as dc
import os
import re
import typing

import yaml
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st
from pydrake.common.yaml import yaml_dump_typed

from grinding.analysis.faults import SCENARIOS_DIR
from grinding.scenario import Scenario, load_scenario
from rigs import cli

EXAMPLES = int(os.environ.get("FUZZ_EXAMPLES", 300))
STEPS = 3
"""Control periods each loading scenario is run for."""


def _plain(scenario) -> dict:
    return yaml.safe_load(yaml_dump_typed(scenario))


BASES = [_plain(Scenario())] + [_plain(load_scenario(SCENARIOS_DIR / name))
                                for name in ("tilted_wall.yaml", "curved_wall.yaml")]


def _fields(schema, prefix=()):
    """(path, type hint) of every field of the dataclass ``schema``, sections included."""
    for name, hint in typing.get_type_hints(schema).items():
        path = prefix + (name,)
        yield path, hint
        if dc.is_dataclass(hint):
            yield from _fields(hint, path)


FIELDS = list(_fields(Scenario))
LEAVES = [(p, h) for p, h in FIELDS if not dc.is_dataclass(h)]
SECTIONS = [()] + [p for p, h in FIELDS if dc.is_dataclass(h)]
NUMBERS = [(p, h) for p, h in LEAVES if h in (float, int) or typing.get_origin(h) is list]
LISTS = [(p, h) for p, h in LEAVES if typing.get_origin(h) is list]


def _get(data, path):
    for key in path:
        data = data[key]
    return data


def _set(data, path, value):
    _get(data, path[:-1])[path[-1]] = value


def _there(data, path) -> bool:
    """Whether ``path`` still leads through mappings (and lists) to a value: an earlier
    mutation may have removed, moved or retyped what it passed through."""
    for key in path:
        if isinstance(data, dict) and key in data or \
                isinstance(data, list) and isinstance(key, int) and key < len(data):
            data = data[key]
        else:
            return False
    return True


WRONG_TYPES = st.sampled_from(["abc", "", True, None, [], [1, 2], {"a": 1}, {}, 3, 1.5,
                               [[1.0, 2.0]], "1.0", "nan"])
BAD_NUMBERS = st.one_of(
    st.sampled_from([float("nan"), float("inf"), float("-inf"), 0, 0.0, -1, -1.0, 1e-300,
                     -1e-300, 1e300, -1e300, 10**30, -(10**30), 2**32, 2**64, 10**400,
                     1e-9, 1e9, 0.5, 1.0, 1.5, 2.0, 100.0]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-10.0, 10.0),
    st.integers(-(10**20), 10**20))


MUTATIONS = ["type", "number", "scale", "scale", "length", "missing", "extra", "nesting",
             "alias"]


@st.composite
def mutate(draw, data, kind):
    """Applies the mutation ``kind`` (of ``MUTATIONS``) to ``data`` (in place); returns the
    path it touched."""
    if kind == "type":
        path, _ = draw(st.sampled_from(LEAVES + [(s, None) for s in SECTIONS[1:]]))
        if _there(data, path):
            _set(data, path, draw(WRONG_TYPES))
    elif kind == "number":
        path, hint = draw(st.sampled_from(NUMBERS))
        if not _there(data, path):
            return path
        value = _get(data, path)
        if isinstance(value, list):  # an item of a list, or of a list of lists
            if not value:
                _set(data, path, [draw(BAD_NUMBERS)])
                return path
            i = draw(st.integers(0, len(value) - 1))
            path = path + (i,)
            if isinstance(value[i], list) and value[i]:
                path = path + (draw(st.integers(0, len(value[i]) - 1)),)
        _set(data, path, draw(BAD_NUMBERS))
    elif kind == "scale":  # a plausible change: often still a valid scenario
        path, hint = draw(st.sampled_from([(p, h) for p, h in NUMBERS if h is float]))
        if _there(data, path) and isinstance(_get(data, path), (int, float)):
            _set(data, path, _get(data, path) * draw(st.floats(0.5, 2.0)))
    elif kind == "length":
        path, _ = draw(st.sampled_from(LISTS))
        if not _there(data, path) or not isinstance(_get(data, path), list):
            return path
        value = _get(data, path)
        n = draw(st.integers(0, len(value) + 3).filter(lambda n: n != len(value)))
        filler = value[-1] if value else draw(BAD_NUMBERS)
        _set(data, path, (value + [copy.deepcopy(filler)] * n)[:n])
    elif kind == "missing":
        path, _ = draw(st.sampled_from(FIELDS))
        if _there(data, path):
            _get(data, path[:-1]).pop(path[-1])
    elif kind == "extra":
        section = draw(st.sampled_from(SECTIONS))
        if not (_there(data, section) and isinstance(_get(data, section), dict)):
            return section
        key = draw(st.sampled_from(["extra", "Seed", "radius", "wall", "_private", "k p",
                                    "force", "1"]))
        path = section + (key,)
        target = _get(data, section)
        if key in target:
            return path
        target[key] = draw(WRONG_TYPES)
    elif kind == "nesting":  # a field or a section moved under another section
        path, _ = draw(st.sampled_from(FIELDS))
        section = draw(st.sampled_from(SECTIONS))
        if section[:len(path)] == path or not _there(data, path) or not (
                _there(data, section) and isinstance(_get(data, section), dict)):
            return path
        value = _get(data, path[:-1]).pop(path[-1])
        target = _get(data, section)
        moved = section + (path[-1],)
        if path[-1] in target:
            return moved
        target[path[-1]] = value
        return moved
    else:  # the same object at two places: YAML writes an anchor and an alias
        (a, _), (b, _) = draw(st.sampled_from(FIELDS)), draw(st.sampled_from(FIELDS))
        if b[:len(a)] == a or a[:len(b)] == b or not (_there(data, a) and _there(data, b)):
            return a
        _set(data, b, _get(data, a))
        path = b
    return path


TEXT_DAMAGE = ["none"] * 6 + ["truncate", "insert", "tag", "duplicate", "top-level",
                              "bytes"]


@st.composite
def scenario_file(draw):
    """(bytes of a scenario file, [(mutation, path touched)], how its text was damaged)."""
    data = copy.deepcopy(draw(st.sampled_from(BASES)))
    kinds = [draw(st.sampled_from(MUTATIONS)) for _ in range(draw(st.integers(1, 3)))]
    paths = [(kind, draw(mutate(data, kind))) for kind in kinds]
    text = yaml.safe_dump(data, sort_keys=False, default_flow_style=None)
    damage = draw(st.sampled_from(TEXT_DAMAGE))
    if damage == "truncate":
        text = text[:draw(st.integers(0, len(text)))]
    elif damage == "insert":
        i = draw(st.integers(0, len(text)))
        text = text[:i] + draw(st.sampled_from(["{", "]", ": :", "\t", "- ", "'", "&", "*x",
                                                "!", "%", "\n  -", "\x00"])) + text[i:]
    elif damage == "tag":
        text = draw(st.sampled_from(["!!python/object:os.system ", "!Gaussian ", "!!set "])) \
            + "\n" + text if draw(st.booleans()) else text.replace(
                "wall:", "wall: !Box", 1)
    elif damage == "duplicate":
        line = draw(st.sampled_from([ln for ln in text.splitlines() if ln] or ["seed: 0"]))
        text = text + line + "\n"
    elif damage == "top-level":
        text = draw(st.sampled_from(["- " + text.replace("\n", "\n  "), "42\n", "null\n",
                                     "just words\n", "[1, 2, 3]\n"]))
    raw = text.encode()
    if damage == "bytes":
        i = draw(st.integers(0, len(raw)))
        raw = raw[:i] + draw(st.sampled_from([b"\xff", b"\xc3\x28", b"\x80abc"])) + raw[i:]
    return raw, paths, damage


TOP_LEVEL = {f.name for f in dc.fields(Scenario)}
NAMED = re.compile(r"^grinding: (?P<where>the scenario|(?:[^:=\[]|\[[^\]]*\])+?)(?::| =) ")


def _names_what_is_wrong(message: str) -> bool:
    """A file-level error says what (YAML's line and column, not UTF-8, empty); any other
    names the field it is about first: a dotted path from a top-level field of the scenario
    (``wall.radius``, ``task.waypoints[1]``, an unknown ``wall.extra``) or the scenario."""
    if message.startswith("grinding: scenario file "):
        return bool(re.search(r"YAML at line \d+, column \d+: |is not UTF-8 text \(byte "
                              r"0x[0-9a-f]{2} at line \d+, column \d+\)|is empty ", message))
    match = NAMED.match(message)
    if match is None:
        return False
    where, rest = match["where"], message[match.end():]
    return where == "the scenario" or re.split(r"[.\[]", where)[0] in TOP_LEVEL \
        or rest.startswith("unknown field")  # names the key that is no field


def test_fuzzed_scenarios_load_and_run_or_exit_2_naming_the_field(tmp_path):
    path = tmp_path / "fuzzed.yaml"
    seen = {"loaded": 0, "rejected": 0}
    tried = set()

    @seed(int(os.environ.get("FUZZ_SEED", 15)))
    @settings(max_examples=EXAMPLES, deadline=None, database=None,
              suppress_health_check=list(HealthCheck))
    @given(scenario_file())
    def check(example):
        raw, paths, damage = example
        tried.add(damage)
        tried.update(kind for kind, _ in paths)
        path.write_bytes(raw)
        code, out, err = cli(["check", str(path), "--steps", str(STEPS)])
        assert "Traceback" not in err
        if code == 0:
            seen["loaded"] += 1
            assert out.startswith("scenario ok") and not err, (out, err)
            return
        seen["rejected"] += 1
        assert code == 2, (code, err, raw[:300])
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("grinding: "), err
        assert _names_what_is_wrong(lines[0]), (lines[0], paths, damage)

    check()
    print(seen)
    # Every mutation and every damage of the text the docstring lists was tried.
    assert tried == set(MUTATIONS) | set(TEXT_DAMAGE), tried
    # Both outcomes are exercised: some mutations keep a valid scenario (a missing key takes
    # its default, a number within its range), most do not.
    assert seen["loaded"] >= EXAMPLES // 20 and seen["rejected"] >= EXAMPLES // 2, seen
