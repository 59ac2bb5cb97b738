"""YAML -> a typed scenario (``load_scenario``), with one-line errors.

Every key is checked against the schema (``grinding.scenario.schema``) before Drake's
``yaml_load_typed`` builds the objects, so a misspelled key or a value of the wrong type
fails with one message that names the field (``wall.distance``), the value and what is
allowed; then the ranges (``grinding.scenario.ranges.check_ranges``). ``read_text`` and
``parse_yaml`` read any YAML file of the project (a sweep file too) the same way.
"""

import dataclasses as dc
import difflib
import math
import re
import typing
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_load_typed

from grinding.scenario.errors import ScenarioError, show
from grinding.scenario.ranges import check_ranges
from grinding.scenario.schema import PROJECT_ARM, Scenario


def load_scenario(path=None, *, text=None, schema: type = Scenario):
    """Reads a scenario from a YAML file (or ``text``); no file and no text give the defaults.

    Raises ScenarioError, one line, for anything that is not a valid scenario: a file that
    is missing, a directory, unreadable, not UTF-8 or empty; YAML that does not parse (with
    its line and column), a tag, a key given twice; an unknown key, a wrong type or a
    non-finite number (naming the field); a value out of its range (``check_ranges``).
    """
    if path is not None:
        source = f"scenario file {str(path)!r}"
        text = read_text(Path(path), source)
    elif text is None:
        scenario = schema()
        check_ranges(scenario)
        return scenario
    else:
        source = "scenario text"
    data = parse_yaml(text, source)
    _check(data, schema, "")
    scenario = yaml_load_typed(schema=schema, data=text)
    if schema is Scenario:
        folder = Path(path).resolve().parent if path is not None else Path.cwd()
        scenario = _with_arm_file(scenario, data, folder)
        if scenario.wall.mesh_file:
            mesh = (folder / scenario.wall.mesh_file).resolve()
            scenario = dc.replace(scenario, wall=dc.replace(scenario.wall, mesh_file=str(mesh)))
    check_ranges(scenario)
    return scenario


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


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, stricter: no key twice in a mapping, and YAML 1.2's floats
    (``2e6``, which YAML 1.1 reads as a string)."""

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
        line = text.count("\n", 0, error.position) + 1
        column = error.position - (text.rfind("\n", 0, error.position) + 1) + 1
        raise ScenarioError(f"{source} is not valid YAML at line {line}, column {column}: "
                            f"character #x{error.character:04x} is not allowed") from None
    except RecursionError:
        raise ScenarioError(f"{source} is nested too deeply to be a {kind}") from None
    if data is None:
        raise ScenarioError(f"{source} is empty (no YAML document; {{}} gives the defaults)")
    return data


def _with_arm_file(scenario: Scenario, data: dict, base: Path) -> Scenario:
    """``scenario`` with ``arm.urdf`` a path relative to ``base`` made absolute (the
    scenario can then be written anywhere and still name its arm), and without the project
    arm's ``q0`` if the file names another arm and no ``q0``."""
    arm = scenario.arm
    given = data.get("arm") if isinstance(data.get("arm"), dict) else {}
    urdf = arm.urdf if "://" in arm.urdf else str((base / arm.urdf).resolve())
    q0 = arm.q0 if "q0" in given or urdf == PROJECT_ARM else []
    return dc.replace(scenario, arm=dc.replace(arm, urdf=urdf, q0=q0))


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
