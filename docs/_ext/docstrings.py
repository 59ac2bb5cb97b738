"""The blocks' docstrings, read as reStructuredText that forgives plain-text habits.

The docstrings are written for ``help()`` as much as for these pages: formulas such as
``|v|`` and indented continuation lines without a blank line before them are plain text
there. Before autodoc parses a docstring this hook escapes ``|`` outside literals (no
substitutions are meant) and puts a blank line where the indentation changes outside a
list item, so an indented formula becomes a block quote and a ``::`` block a literal block.
"""

import re

_ITEM = re.compile(r"^(\s*)([-*+]|\d+\.|\(\d+\))\s+")
_INLINE_LITERAL = re.compile(r"(``.+?``)")


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def _escape_bars(line: str) -> str:
    parts = _INLINE_LITERAL.split(line)
    return "".join(p if p.startswith("``") else p.replace("|", r"\|") for p in parts)


def normalize(lines: list) -> list:
    out = []
    literal_above = None  # indentation of the "::" line while inside its literal block
    continuation = None  # indentation of the current list item's text
    previous = None  # the last non-blank line
    for line in lines:
        if not line.strip():
            out.append(line)
            continue
        indent = _indent(line)
        if literal_above is not None:
            if indent > literal_above:
                out.append(line)
                previous = line
                continue
            literal_above = None
        item = _ITEM.match(line)
        if previous is not None and out and out[-1].strip():
            before = _indent(previous)
            if indent < before and not (item and indent == (continuation or 0) - 2):
                out.append("")
            elif indent > before and indent != continuation:
                out.append("")
        if item:
            continuation = item.end()
        elif continuation is not None and indent < continuation:
            continuation = None
        if line.rstrip().endswith("::"):
            literal_above = indent
            out.append(_escape_bars(line))
            out.append("")
            previous = line
            continue
        out.append(_escape_bars(line))
        previous = line
    return out


def process(app, what, name, obj, options, lines):
    lines[:] = normalize(lines)


def setup(app):
    app.connect("autodoc-process-docstring", process)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
