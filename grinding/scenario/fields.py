"""Scenario fields by dotted name (``task.force``, ``wall.pressure_stiffness``): what sweep
axes, ``--set key=value`` and a scenario file's ``base`` layers are written in."""

import dataclasses as dc
import difflib
import functools
import typing

from grinding.scenario.schema import Scenario


def leaf_type(field: str):
    """The type of the scenario field ``field`` (dotted), or None if it is not a leaf field."""
    schema = Scenario
    for part in field.split("."):
        if not dc.is_dataclass(schema):
            return None
        hints = typing.get_type_hints(schema)
        if part not in hints:
            return None
        schema = hints[part]
    return None if dc.is_dataclass(schema) else schema


@functools.cache
def all_fields(schema=Scenario, prefix: str = "") -> tuple:
    """Every leaf field of ``schema``, dotted, in the dataclasses' order."""
    out = []
    for name, hint in typing.get_type_hints(schema).items():
        if dc.is_dataclass(hint):
            out += all_fields(hint, f"{prefix}{name}.")
        else:
            out.append(f"{prefix}{name}")
    return tuple(out)


def not_a_field(where: str, field) -> str:
    """``where: 'x' is not a scenario field (did you mean 'y'?)``."""
    close = difflib.get_close_matches(str(field), all_fields(), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"{where}: {field!r} is not a scenario field{hint}"


def set_field(tree: dict, field: str, value) -> None:
    """``tree`` (a scenario as plain data) with the dotted ``field`` set to ``value``; the
    sections on the way are made if ``tree`` does not give them."""
    *parents, leaf = field.split(".")
    for part in parents:
        tree = tree.setdefault(part, {})
    tree[leaf] = value


def get_field(tree: dict, field: str):
    """The dotted ``field`` of ``tree`` (a scenario as plain data)."""
    for part in field.split("."):
        tree = tree[part]
    return tree


def merge(base: dict, override: dict) -> dict:
    """``override`` deep-merged onto ``base`` (plain data): mappings field by field, any other
    value (a list too) replaced whole. Neither argument is changed."""
    out = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merge(out[key], value)
        else:
            out[key] = value
    return out
