"""The scenarios shipped with the package (``grinding/scenarios/*.yaml``), by name.

A scenario is given as a file or as a shipped scenario's name (``paper``, ``wavy_wall``):
a name is looked up in the installed package, not in the working directory. Each shipped
file's first line is a comment that says in one line what it is (``grinding scenarios``).
"""

import difflib
import importlib.resources
from pathlib import Path

from grinding.scenario.errors import ScenarioError

SCENARIOS_DIR = Path(str(importlib.resources.files("grinding") / "scenarios"))
"""The shipped scenario files (and their sweeps/ and walls/), inside the installed package."""
SUFFIXES = (".yaml", ".yml")


def shipped() -> dict:
    """{name: path} of every shipped scenario, sorted by name."""
    return {p.stem: p for p in sorted(SCENARIOS_DIR.glob("*.yaml"))}


def summary(path: Path) -> str:
    """The first line of the file's leading ``#`` comment ('' if it has none)."""
    with open(path, encoding="utf-8") as file:
        first = file.readline()
    return first[1:].strip() if first.startswith("#") else ""


def is_name(text: str) -> bool:
    """Whether ``text`` reads as a scenario's name rather than a path: no folder, no suffix."""
    path = Path(text)
    return path.name == text and path.suffix.lower() not in SUFFIXES and text not in (".", "..")


def resolve(spec, folder: Path | None = None) -> Path:
    """The file a scenario ``spec`` names: a path (relative to ``folder``, default the
    working directory) if it is a file there, else a shipped scenario's name. ScenarioError,
    one line with the closest names, for a name that is neither."""
    path = Path(spec)
    if not isinstance(spec, str) or not is_name(spec):
        return path if folder is None else folder / path
    local = (folder or Path.cwd()) / path
    try:
        if local.is_file():
            return local
    except (OSError, ValueError):  # a NUL byte, a name too long: not a file
        pass
    names = shipped()
    if spec in names:
        return names[spec]
    close = difflib.get_close_matches(spec, list(names), n=3, cutoff=0.5)
    hint = f"did you mean {' or '.join(close)}? " if close else ""
    raise ScenarioError(f"scenario {spec!r}: no such file and no shipped scenario of that name "
                        f"({hint}grinding scenarios lists them)")
