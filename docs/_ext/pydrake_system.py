"""The ``.. pydrake_system::`` directive of the blocks' docstrings, drawn as a text box.

pydrake's own documentation renders the directive's YAML (``name``, ``input_ports``,
``output_ports``) as a block with its ports; here it is a literal block of the same shape:
inputs on the left, outputs on the right.
"""

import yaml
from docutils import nodes
from docutils.parsers.rst import Directive


def draw(spec: dict) -> str:
    """The block as text: its name in a box, input ports left of it, outputs right."""
    name = str(spec.get("name", ""))
    inputs = [str(p) for p in spec.get("input_ports") or []]
    outputs = [str(p) for p in spec.get("output_ports") or []]
    rows = max(len(inputs), len(outputs), 1)
    width = len(name) + 4
    left = max((len(p) for p in inputs), default=0)
    lines = [" " * (left + 2) + "+" + "-" * width + "+"]
    for i in range(rows):
        label = name if i == (rows - 1) // 2 else ""
        port_in = inputs[i] if i < len(inputs) else ""
        port_out = outputs[i] if i < len(outputs) else ""
        wire_in = "->" if port_in else "  "
        wire_out = "-> " + port_out if port_out else ""
        lines.append(f"{port_in:>{left}}{wire_in}|{label:^{width}}|{wire_out}".rstrip())
    lines.append(" " * (left + 2) + "+" + "-" * width + "+")
    return "\n".join(lines)


class PydrakeSystem(Directive):
    has_content = True

    def run(self):
        text = "\n".join(self.content)
        try:
            spec = yaml.safe_load(text) or {}
            drawing = draw(spec)
        except (yaml.YAMLError, AttributeError, TypeError):
            drawing = text
        block = nodes.literal_block(drawing, drawing)
        block["classes"].append("pydrake-system")
        return [block]


def setup(app):
    app.add_directive("pydrake_system", PydrakeSystem)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
