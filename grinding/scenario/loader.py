"""YAML -> a typed scenario (``load_scenario``), with one-line errors.

Every key is checked against the schema (``grinding.scenario.schema``) before the objects
are built from it (as Drake's ``yaml_load_typed`` builds them), so a misspelled key or a
value of the wrong type fails with one message that names the field (``wall.distance``),
the value and what is allowed; then the ranges (``grinding.scenario.ranges.check_ranges``).
``read_text`` and ``parse_yaml`` read any YAML file of the project (a sweep file too) the
same way.

A file may start from another (``base: realistic_sensors``, a shipped scenario's name, or
``base: ../walls/mine.yaml``, relative to the file), and fields may be set by dotted name
after the file (``overrides``, the command's ``--set task.force=100``)::

    base: realistic_sensors          # the real sensors, with this file's task and wall
    task: {force: 80.0}
    wall: {yaw_deg: 5.0}
"""

import dataclasses as dc
import difflib
import functools
import math
import re
import typing
from pathlib import Path

import yaml

from grinding.scenario.errors import ScenarioError, show
from grinding.scenario.fields import leaf_type, merge, not_a_field, set_field
from grinding.scenario.ranges import check_ranges
from grinding.scenario.schema import PROJECT_ARM, Scenario
from grinding.scenario.shipped import resolve


def load_scenario(path=None, *, text=None, schema: type = Scenario, overrides=None):
    """Reads a scenario from a YAML file (or ``text``); no file and no text give the defaults.

    ``path``: a file, or a shipped scenario's name (``grinding.scenario.shipped.resolve``).
    A scenario file may start from another: ``base:`` names a shipped scenario or a file
    (relative to this one), deep-merged under it (``fields.merge``), bases of bases too.
    ``overrides``: {dotted field: value}, set last (``--set``; ``parse_setting``). A relative
    ``arm.urdf`` or ``wall.mesh_file`` is relative to the file that gives it (the working
    directory for ``text`` and ``overrides``).

    Raises ScenarioError, one line, for anything that is not a valid scenario: a file that
    is missing, a directory, unreadable, not UTF-8 or empty; YAML that does not parse (with
    its line and column), a tag, a key given twice; a base that leads back to itself; an
    unknown key, a wrong type or a non-finite number (naming the field); a value out of its
    range (``check_ranges``).
    """
    if path is None and text is None and not overrides:
        scenario = schema()
        check_ranges(scenario)
        return scenario
    layered = schema is Scenario
    if path is not None:
        path = resolve(path) if layered else Path(path)
        source = f"scenario file {str(path)!r}"
        text = read_text(path, source)
    elif text is not None:
        source = "scenario text"
    data = _layers(text, source, path, layered) if text is not None else {}
    if overrides:
        given = {}
        for field, value in overrides.items():
            set_field(given, field, value)
        data = merge(data, _anchored(given, Path.cwd())) if isinstance(data, dict) else data
    _check(data, schema, "")
    scenario = typed(schema, data)
    if layered:
        scenario = _without_project_q0(scenario, data)
    check_ranges(scenario)
    return scenario


def _layers(text: str, source: str, path, layered: bool, chain: tuple = ()):
    """The plain data of a scenario document, its ``base`` (and theirs) merged under it and
    its relative file fields anchored at its folder."""
    data = parse_yaml(text, source)
    if not layered or not isinstance(data, dict):
        return data
    folder = Path(path).resolve().parent if path is not None else Path.cwd()
    data = _anchored(data, folder)
    if "base" not in data:
        return data
    base = data.pop("base")
    if not isinstance(base, str):
        raise ScenarioError(f"{source}: base = {show(base)}: must be a shipped scenario's "
                            "name or a scenario file's path")
    base_path = resolve(base, folder)
    here = chain + ((Path(path).resolve() if path is not None else source),)
    try:
        looped = base_path.resolve() in here
    except (OSError, ValueError):  # a NUL byte, a name too long: read_text says so
        looped = False
    if looped:
        names = " -> ".join(Path(p).name if isinstance(p, Path) else p
                            for p in here + (base_path.resolve(),))
        raise ScenarioError(f"{source}: base {base!r} leads back to itself ({names})")
    base_source = f"scenario file {str(base_path)!r} (the base of {source})"
    under = _layers(read_text(base_path, base_source), base_source, base_path, True, here)
    if not isinstance(under, dict):
        raise ScenarioError(f"{base_source}: expected a mapping of fields, got {show(under)}")
    return merge(under, data)


FILE_FIELDS = (("arm", "urdf"), ("wall", "mesh_file"))
"""The fields that name a file, relative to the scenario file that gives them."""


def _anchored(data: dict, folder: Path) -> dict:
    """``data`` with each relative path of ``FILE_FIELDS`` made absolute from ``folder``."""
    out = dict(data)
    for section, key in FILE_FIELDS:
        given = out.get(section)
        value = given.get(key) if isinstance(given, dict) else None
        if isinstance(value, str) and value and "://" not in value:
            try:
                out[section] = {**given, key: str((folder / value).resolve())}
            except (OSError, ValueError):  # a NUL byte: the model's loader names it
                pass
    return out


def parse_setting(text: str):
    """``("task.force", 100)`` from ``--set``'s ``task.force=100``: a leaf field by its dotted
    name, the value read as YAML (``2e5`` a number, ``[0, 1]`` a list, ``null`` None for a
    field that may be null, ``none`` a string); ScenarioError naming what is wrong."""
    field, equals, value = text.partition("=")
    where = f"--set {text!r}"
    if not equals:
        raise ScenarioError(f"{where}: expected FIELD=VALUE (a dotted field such as "
                            "task.force=100)")
    field = field.strip()
    if leaf_type(field) is None:
        raise ScenarioError(not_a_field(where, field))
    if not value.strip():
        raise ScenarioError(f"{where}: no value after '='")
    if value.strip() in ("null", "Null", "NULL", "~"):
        return field, None
    return field, parse_yaml(value, where, "value")


def read_text(path: Path, source: str) -> str:
    """The file's text; ScenarioError saying why a file cannot be a scenario."""
    try:
        exists, is_dir, is_file = path.exists(), path.is_dir(), path.is_file()
    except (OSError, ValueError) as error:  # a name too long, a NUL byte
        reason = getattr(error, "strerror", None) or str(error)
        raise ScenarioError(f"{source} cannot be read ({reason})") from None
    if not exists:
        raise ScenarioError(f"{source} does not exist")
    if is_dir:
        raise ScenarioError(f"{source} is a directory, not a YAML file")
    if not is_file:
        raise ScenarioError(f"{source} is not a regular file")
    try:
        data = path.read_bytes()
    except OSError as error:
        raise ScenarioError(f"{source} cannot be read ({error.strerror})") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        line = data.count(b"\n", 0, error.start) + 1
        column = error.start - (data.rfind(b"\n", 0, error.start) + 1) + 1
        raise ScenarioError(f"{source} is not UTF-8 text (byte 0x{data[error.start]:02x} at "
                            f"line {line}, column {column})") from None


class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """PyYAML's safe loader (on libyaml's parser where PyYAML has it), stricter: no key twice
    in a mapping, and YAML 1.2's floats (``2e6``, which YAML 1.1 reads as a string)."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                if not isinstance(key_node, yaml.ScalarNode):
                    raise yaml.constructor.ConstructorError(
                        None, None, "a key must be a field name, not a list or a mapping",
                        key_node.start_mark)
                if key_node.value in seen:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"key {key_node.value!r} given twice", key_node.start_mark)
                seen.add(key_node.value)
        return super().construct_mapping(node, deep)


# YAML 1.2's floats that YAML 1.1 misses (2e6, +.5); tried after 1.1's int and float.
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:\.[0-9]+|[0-9][0-9_]*(?:\.[0-9_]*)?)(?:[eE][-+]?[0-9]+)?$"),
    list("-+.0123456789"))


def yaml_text(data) -> str:
    """Plain data (dicts, lists, numbers, strings) as YAML text that ``parse_yaml`` reads back
    to the same data (on libyaml's emitter where PyYAML has it)."""
    return yaml.dump(data, Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper))


def parse_yaml(text: str, source: str, kind: str = "scenario"):
    """The YAML document of ``text`` as plain data; ScenarioError with the line and column
    of what does not parse, or saying the document is empty. ``kind``: what the document
    is, in messages."""
    try:
        data = yaml.load(text, Loader=_Loader)
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        what = " ".join(str(error.problem or error.context).split())
        tag = re.match(r"could not determine a constructor for the tag '(.*)'$", what)
        if tag:
            what = f"a tag ({tag[1]}) has no meaning in a {kind}"
        raise ScenarioError(f"{source} is not valid YAML{where}: {what}") from None
    except yaml.reader.ReaderError as error:  # a character YAML does not allow
        # The reader stops at the first one: its first occurrence (libyaml counts the
        # position in bytes, PyYAML's own reader in characters).
        position = text.find(chr(error.character))
        line = text.count("\n", 0, position) + 1
        column = position - (text.rfind("\n", 0, position) + 1) + 1
        raise ScenarioError(f"{source} is not valid YAML at line {line}, column {column}: "
                            f"character #x{error.character:04x} is not allowed") from None
    except RecursionError:
        raise ScenarioError(f"{source} is nested too deeply to be a {kind}") from None
    if data is None:
        raise ScenarioError(f"{source} is empty (no YAML document; {{}} gives the defaults)")
    return data


def typed(schema: type, data: dict):
    """The dataclass ``schema`` from plain ``data`` that ``_check`` has passed: each field that
    ``data`` gives set on the default instance, nested dataclasses merged field by field, a
    whole number where a number is asked for as a float. This is what Drake's
    ``yaml_load_typed`` (which mimics C++ ``LoadYamlFile``) makes of the same data, without
    writing it as YAML and parsing it again."""
    return _merged(schema(), schema, data)


def _merged(target, schema: type, data: dict):
    hints = _hints(schema)
    for key, value in data.items():
        setattr(target, key, _typed_value(hints[key], value, getattr(target, key)))
    return target


@functools.cache
def _hints(schema: type) -> dict:
    return typing.get_type_hints(schema)


def _typed_value(hint, value, current):
    if dc.is_dataclass(hint):
        return _merged(hint() if current is None else current, hint, value)
    origin = typing.get_origin(hint)
    if origin is typing.Union:  # Optional[X]
        if value is None:
            return None
        (item,) = [a for a in typing.get_args(hint) if a is not type(None)]
        return _typed_value(item, value, current)
    if origin is list:
        (item,) = typing.get_args(hint)
        return [_typed_value(item, v, None) for v in value]
    return float(value) if hint is float else value


def _without_project_q0(scenario: Scenario, data: dict) -> Scenario:
    """``scenario`` without the project arm's ``q0`` if its data names another arm and no
    ``q0`` (that ``q0`` is the project arm's, not this one's)."""
    arm = scenario.arm
    given = data.get("arm") if isinstance(data.get("arm"), dict) else {}
    q0 = arm.q0 if "q0" in given or arm.urdf == PROJECT_ARM else []
    return dc.replace(scenario, arm=dc.replace(arm, q0=q0))


def _check(data, schema, where: str) -> None:
    """Walks ``data`` against the dataclass ``schema``, naming the first bad field."""
    name = where or "the scenario"
    if not isinstance(data, dict):
        raise ScenarioError(f"{name}: expected a mapping of fields, got {show(data)}")
    hints = typing.get_type_hints(schema)
    fields = {f.name for f in dc.fields(schema)}
    for key, value in data.items():
        if not isinstance(key, str):
            raise ScenarioError(f"{name}: key {show(key)} is not a field name (fields of "
                                f"{name}: {', '.join(sorted(fields))})")
        path = (f"{where}.{key}" if where else key) if key.isidentifier() \
            else f"{where}[{key!r}]" if where else f"[{key!r}]"
        if key not in fields:
            close = difflib.get_close_matches(key, sorted(fields), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ScenarioError(
                f"{path}: unknown field{hint} (fields of {name}: {', '.join(sorted(fields))})")
        _check_value(value, hints[key], path)


def _check_value(value, hint, path: str) -> None:
    if dc.is_dataclass(hint):
        _check(value, hint, path)
        return
    origin = typing.get_origin(hint)
    if origin is typing.Union:  # Optional[X]: None or an X
        if value is not None:
            (item,) = [a for a in typing.get_args(hint) if a is not type(None)]
            _check_value(value, item, path)
        return
    if origin is list:
        (item,) = typing.get_args(hint)
        if not isinstance(value, list):
            raise ScenarioError(f"{path}: expected {_type_name(hint)}, got {show(value)}")
        for i, v in enumerate(value):
            _check_value(v, item, f"{path}[{i}]")
        return
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    ok = {
        float: number,
        int: number and isinstance(value, int),
        str: isinstance(value, str),
        bool: isinstance(value, bool),
    }[hint]
    if not ok:
        raise ScenarioError(f"{path}: expected {_type_name(hint)}, got {show(value)}")
    if hint is float:
        try:
            finite = math.isfinite(float(value))
        except OverflowError:
            finite = False
        if not finite:
            raise ScenarioError(f"{path} = {show(value)}: must be a finite number")


def _type_name(hint, plural=False) -> str:
    if typing.get_origin(hint) is list:
        inner = _type_name(typing.get_args(hint)[0], plural=True)
        return f"lists of {inner}" if plural else f"a list of {inner}"
    singular, many = {float: ("a number", "numbers"), int: ("a whole number", "whole numbers"),
                      str: ("a string", "strings"), bool: ("true or false", "true/false")}[hint]
    return many if plural else singular


def writable_dir(path) -> Path:
    """The out folder ``path``, made if needed; ScenarioError naming it if it cannot be
    written (the CLI exits 2)."""
    out = Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write_test"
        probe.write_text("")
        probe.unlink()
    except OSError as error:
        raise ScenarioError(f"--out {str(path)!r}: cannot write there ({error.strerror})") \
            from None
    return out
