"""The references, written from the code each time the docs are built.

- ``reference/scenario.md``: every field of the scenario dataclasses
  (``grinding.scenario.schema`` and ``control``) by its dotted name, with its type, its
  default, what the loader allows (the messages of ``grinding.scenario.ranges``' checks,
  recorded while they check the default and the shipped scenarios) and its docstring.
- ``reference/cli.md``: ``grinding --help`` and each subcommand's help, from the parser
  (``grinding.cli.parser``).
- ``reference/api.md``: autodoc of every module of ``grinding.systems``.
- ``notebooks/``: copies of the repository's notebooks, rendered without outputs.

Run as a script (``python docs/_ext/references.py``) it writes them without Sphinx.
"""

import ast
import dataclasses as dc
import inspect
import pkgutil
import re
import textwrap
import typing
from pathlib import Path

DOCS = Path(__file__).resolve().parents[1]
OUT = DOCS / "reference"


def attribute_docs(cls) -> dict:
    """{field: docstring} from the string literal after each field in ``cls``'s source."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = tree.body[0].body
    docs = {}
    for node, after in zip(body, body[1:]):
        if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                and isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant)
                and isinstance(after.value.value, str)):
            docs[node.target.id] = inspect.cleandoc(after.value.value)
    return docs


def type_name(hint) -> str:
    """``float``, ``list[float]``, ``float or null`` ... as a YAML writer meets them."""
    origin = typing.get_origin(hint)
    if origin is typing.Union:
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        return " or ".join(type_name(a) for a in args) + " or null"
    if origin is list:
        return f"list[{type_name(typing.get_args(hint)[0])}]"
    return getattr(hint, "__name__", str(hint))


def allowed_by_field() -> dict:
    """{dotted field: [what it must be]}: the range checks' own messages, recorded while they
    pass the default scenario, then the shipped ones (for the fields only they reach)."""
    from grinding.scenario import Scenario, load_scenario
    from grinding.scenario import ranges

    found: dict = {}
    seen_here: dict = {}

    def record(ok, field, value, allowed):
        seen_here.setdefault(field, [])
        if allowed not in seen_here[field]:
            seen_here[field].append(allowed)

    original = ranges.require
    ranges.require = record
    try:
        scenarios = [lambda: ranges.check_ranges(Scenario())]
        folder = Path(ranges.__file__).resolve().parents[1] / "scenarios"
        scenarios += [lambda p=p: load_scenario(p) for p in sorted(folder.glob("*.yaml"))]
        for check in scenarios:
            seen_here.clear()
            check()
            for field, texts in seen_here.items():
                found.setdefault(field, list(texts))
    finally:
        ranges.require = original
    return found


def markdown_text(text: str) -> str:
    """A docstring as MyST text: ``code`` as code, markup characters escaped elsewhere."""
    parts = re.split(r"(``[^`]+``)", " ".join(text.split()))
    out = []
    for part in parts:
        if part.startswith("``") and part.endswith("``"):
            out.append("`" + part[2:-2] + "`")
        else:
            out.append(re.sub(r"([*_<>\[\]|`\\#])", r"\\\1", part))
    return "".join(out)


def default_text(value) -> str:
    if dc.is_dataclass(value):
        return "(a section)"
    if value is None:
        return "null"
    return repr(value) if isinstance(value, str) else str(value)


def scenario_reference() -> str:
    from grinding.scenario import Scenario

    allowed = allowed_by_field()
    lines = ["# Scenario reference", "",
             "Every field of a scenario file, by its dotted name (the name sweep axes use), with its type, its default (the paper's "
             "scenario), what the loader allows and what it means. Units are SI (m, s, kg, "
             "N, rad) unless the name or the text says otherwise. Written from the "
             "dataclasses of `grinding.scenario.schema` and `grinding.scenario.control` "
             "and the range checks of `grinding.scenario.ranges` when these pages are built; "
             "the checks against the arm's model (the start, the derived gains) run when a "
             "scenario is run and are described in [Scenarios](../guide/scenarios.md).", ""]

    def section(cls, prefix: str, instance, level: int, field_doc: str = "",
                optional: bool = False):
        title = f"`{prefix}`" if prefix else "Top level"
        lines.extend([f"{'#' * level} {title}" + (" (optional)" if optional else ""), ""])
        if optional:
            lines.extend(["Default `null`: none. " + markdown_text(field_doc), ""])
        elif field_doc:
            lines.extend([markdown_text(field_doc), ""])
        doc = inspect.getdoc(cls)
        if doc and doc != inspect.getdoc(object) and not doc.startswith(cls.__name__ + "("):
            lines.extend([f"*{cls.__name__}*: " + markdown_text(doc), ""])
        docs = attribute_docs(cls)
        hints = typing.get_type_hints(cls)
        nested = []
        for field in dc.fields(cls):
            name = f"{prefix}.{field.name}" if prefix else field.name
            value = getattr(instance, field.name)
            hint = hints[field.name]
            inner = [a for a in typing.get_args(hint) if dc.is_dataclass(a)]
            if dc.is_dataclass(value) or inner:
                nested.append((field.name, inner[0] if inner else type(value), value))
                continue
            lines.append(f"`{name}`")
            detail = f"`{type_name(hint)}`, default `{default_text(value)}`"
            for text in allowed.get(name, []):
                detail += ". Must be " + markdown_text(text)
            lines.append(f": {detail}.")
            if field.name in docs:
                lines.extend(["", "  " + markdown_text(docs[field.name])])
            lines.append("")
        for field_name, sub, value in nested:
            name = f"{prefix}.{field_name}" if prefix else field_name
            section(sub, name, sub() if value is None else value, level + 1,
                    docs.get(field_name, ""), optional=value is None)

    section(Scenario, "", Scenario(), 2)
    return "\n".join(lines) + "\n"


def cli_reference() -> str:
    import argparse
    import os

    from grinding.cli import parser

    columns = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "88"  # argparse wraps to the terminal's width: a fixed one
    try:
        main = parser()
        helps = [("grinding", main.format_help())]
        for action in main._actions:
            if isinstance(action, argparse._SubParsersAction):
                helps += [(f"grinding {name}", sub.format_help())
                          for name, sub in action.choices.items()]
    finally:
        if columns is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = columns
    lines = ["# Command-line reference", "",
             "Written from the `grinding` command's argument parser when these pages are "
             "built: what `grinding --help` and `grinding COMMAND --help` print.", ""]
    for title, text in helps:
        lines.extend([f"## `{title}`", "", "```text", text.rstrip(), "```", ""])
    return "\n".join(lines)


def api_reference() -> str:
    import grinding.systems as systems

    lines = ["# API reference: the blocks", "",
             "Every block of the controller is one Drake `LeafSystem` in `grinding.systems`: "
             "the paper's blocks in `paper`, the estimators in `estimation`, the safety layer "
             "in `safety`. Each class's docstring draws its ports (inputs on the left, "
             "outputs on the right) and gives their sizes, units and frames. Written from "
             "the modules' docstrings when these pages are built.", ""]
    modules = sorted(m.name for m in pkgutil.walk_packages(systems.__path__,
                                                          systems.__name__ + "."))
    for name in modules:
        lines.extend([f"## `{name}`", "", "```{eval-rst}", f".. automodule:: {name}",
                      "   :members:", "```", ""])
    return "\n".join(lines)


def copy_notebooks() -> None:
    """The repository's notebooks into ``notebooks/`` of the docs, rendered as they are
    stored (without outputs)."""
    into = DOCS / "notebooks"
    into.mkdir(exist_ok=True)
    for notebook in sorted((DOCS.parent / "notebooks").glob("*.ipynb")):
        target = into / notebook.name
        if not target.exists() or target.read_bytes() != notebook.read_bytes():
            target.write_bytes(notebook.read_bytes())


def write_all(*_) -> None:
    copy_notebooks()
    OUT.mkdir(exist_ok=True)
    for file, make in (("scenario.md", scenario_reference), ("cli.md", cli_reference),
                       ("api.md", api_reference)):
        text = make()
        path = OUT / file
        if not path.exists() or path.read_text() != text:  # unchanged: not rebuilt
            path.write_text(text)


def setup(app):
    app.connect("builder-inited", write_all)
    return {"parallel_read_safe": True, "parallel_write_safe": True}


if __name__ == "__main__":
    import sys
    sys.path.insert(0, str(DOCS.parent))
    write_all()
