"""How a scenario that cannot be run says so: one line naming the field, the value and what
is allowed (the CLI prints it and exits 2)."""

import reprlib


class ScenarioError(ValueError):
    """A scenario that cannot be run; the message names the field and what is allowed."""


_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 60
_REPR.maxlist = _REPR.maxdict = 6
_REPR.maxlevel = 2


def show(value, limit=80) -> str:
    """``repr(value)``, cut short (YAML aliases can make a value huge)."""
    text = _REPR.repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def require(ok: bool, field: str, value, allowed: str) -> None:
    """ScenarioError ``field = value: must be allowed`` unless ``ok``."""
    if not ok:
        raise ScenarioError(f"{field} = {show(value, 120)}: must be {allowed}")
