"""The controller drawn as the paper's Figs. 2 and 3: its blocks grouped as the paper groups
them, in two rows as Fig. 2 reads: the outer loop (sensors, estimation, radar geometry,
trajectory, blender, force loop) above the inner loop (safety, position loop, hybrid law,
wrist admittance, joint torques), each group a column, each row left to right.

Drake's own drawing (``System.GetGraphvizString``) shows every block with every port, the
logging ones included, laid out by Graphviz alone; this one reads the same diagram (its
blocks and connections, never a copy of them) and draws each block as one box inside its
group, the connections between two boxes as one arrow labelled with their signals'
symbols, a signal many blocks read as a bus named in their boxes, the telemetry multiplexers
and their inputs left out unless asked. A block that no group names (your own block, say)
is drawn in a group of its own, "other".
"""

from __future__ import annotations

from pydrake.systems.framework import Diagram, OutputPortIndex

OUTER_LOOP = {
    "sensors: encoders, F/T, radars": ("inputs", "sensor_gate"),
    "estimation": ("arm_model", "joint_state_observer", "normal_force_estimator",
                   "wrench_filter", "centre_of_pressure", "ft_tare", "surface_map",
                   "removal_estimate"),
    "radar geometry (eqs. 9, 21)": ("radar_orientation",),
    "trajectory (jerk-limited)": ("trajectory_generator", "plan_clock", "edge_stop",
                                  "surface_planner", "force_schedule"),
    "selection blender (eqs. 10-13)": ("selection_blender",),
    "force loop (eqs. 7, 14)": ("normal_force_from_ft", "force_control_loop"),
}
"""The top row, as Fig. 2 reads: from the sensors to the force command. Group label: the
controller's block names in it (``inputs``: the diagram's own input ports)."""
INNER_LOOP = {
    "safety": ("force_limiter", "supervisor", "wrench_switch", "command_switch",
               "command_stack", "command_parts", "no_wrench"),
    "position loop (eq. 8)": ("direct_kinematics", "position_control_loop"),
    "hybrid law (eqs. 1-6)": ("hybrid_force_position_law",),
    "wrist admittance (Fig. 3, eqs. 15-21)": ("orientation_command", "wrist_admittance"),
    "joint torques": ("joint_torques", "joint_limit_guard", "outputs"),
}
"""The bottom row: from the command to the joint torques (``outputs``: the diagram's own
output ports). A block no group names joins this row, in a group "other"."""
GROUPS = {**OUTER_LOOP, **INNER_LOOP}
LOGGING = ("telemetry", "telemetry_at_update")
"""The blocks that only gather signals for the logs."""
MERGED = {"supervisor": ("command_stack", "command_parts", "command_switch", "wrench_switch",
                         "no_wrench")}
"""A box drawn for several blocks: the supervisor's switches (the command and the wrench it
passes on, or the safe state's) and their plumbing, drawn as the supervisor itself."""
BUS_READERS = 4
"""A signal read by this many blocks or more (the arm's state from the encoders) is drawn
as a bus: named in each reader's box, not as one arrow per reader."""
SYMBOLS = {
    "measured_state": "q, v", "state_estimate": "q̂, v̂", "wrench": "w",
    "wrench_tared": "w - w₀", "wrench_filtered": "w̄", "ranges": "D_radar", "d_wall": "D_wall",
    "normal": "n", "normal_ref": "n_ref", "f_normal": "F_res", "f_d": "F_d", "f_cmd": "F_cmd",
    "s_f": "S_f", "s_v": "S_v", "dr_d": "ṙ_d", "ddr_d": "r̈_d", "p_tcp": "P_res",
    "v_tcp": "V_res", "alpha_v": "α_v", "theta": "θ", "tau": "τ", "actuation": "τ",
    "joint_torques": "τ", "normal_force_from_ft": "F_ft", "joint_guard_active": "guard",
    "drive_stop": "stop",
}
"""An arrow's label: its signal's symbol, in the paper's notation (eqs. 1-21) where the
paper has one (w: the F/T wrench, w₀ its tare, w̄ filtered; F_ft: the normal force from
the F/T alone), else the port's name."""
WIDTH_PX = 1600
"""The drawing's largest width at 96 px per inch (Graphviz scales a wider layout down)."""
_COLORS = ("#e8f0fe", "#fef7e0", "#e6f4ea", "#fce8e6", "#f3e8fd", "#e4f7fb")


def _group_of(name: str) -> str:
    return next((label for label, names in GROUPS.items() if name in names), "other")


def _quoted(text: str) -> str:
    return '"' + text.replace('"', r"\"") + '"'


def edges(controller: Diagram, logging: bool = False) -> list[tuple[str, str, str]]:
    """(from, to, signal) for every connection of ``controller``: between its blocks, from
    its input ports (``inputs``) and to its output ports (``outputs``); without the logging
    blocks and the outputs they feed unless ``logging``."""
    links = controller.connection_map()
    found = []
    for (to_system, to_port), (from_system, from_port) in links.items():
        found.append((from_system.get_name(), to_system.get_name(),
                      _signal(links, from_system, from_port)))
    for i in range(controller.num_input_ports()):
        name = controller.get_input_port(i).get_name()
        for system, _ in controller.GetInputPortLocators(controller.get_input_port(i)
                                                         .get_index()):
            found.append(("inputs", system.get_name(), name))
    for i in range(controller.num_output_ports()):
        system, port = controller.get_output_port_locator(OutputPortIndex(i))
        found.append((system.get_name(), "outputs", controller.get_output_port(i).get_name()))
    if not logging:
        found = [e for e in found if e[0] not in LOGGING and e[1] not in LOGGING]
    drawn = {name: box for box, names in MERGED.items() for name in names}
    found = [(drawn.get(a, a), drawn.get(b, b), signal) for a, b, signal in found]
    return list(dict.fromkeys(e for e in found if e[0] != e[1]))


def _signal(links: dict, system, port) -> str:
    """The name of ``system``'s output ``port``; a switch's or a demultiplexer's output is
    named after what goes in (the switch's healthy input, the stack's matching input)."""
    kind = type(system).__name__
    name = system.get_output_port(port).get_name()
    if kind == "PortSwitch":
        source = links.get((system, system.GetInputPort("healthy").get_index()))
        return _signal(links, *source) if source else name
    if kind == "Demultiplexer":
        source = links.get((system, system.get_input_port(0).get_index()))
        stacked = source and source[0]
        while stacked is not None and type(stacked).__name__ == "PortSwitch":
            source = links.get((stacked, stacked.GetInputPort("healthy").get_index()))
            stacked = source and source[0]
        if stacked is not None and type(stacked).__name__ == "Multiplexer":
            part = links.get((stacked, stacked.get_input_port(int(port)).get_index()))
            return _signal(links, *part) if part else name
    if name == "y0" and system.num_output_ports() == 1:
        return system.get_name()  # a Drake primitive's only output: the block says what
    return name


def paper_graph_dot(controller: Diagram, logging: bool = False) -> str:
    """Graphviz source of ``controller`` (the ``controller`` diagram of ``build_diagram``)
    grouped as the paper's Figs. 2 and 3 in two rows, each left to right; the logging
    blocks only with ``logging``."""
    merged = {name for names in MERGED.values() for name in names}
    blocks = {s.get_name(): type(s).__name__ for s in controller.GetSystems()
              if s.get_name() not in merged and (logging or s.get_name() not in LOGGING)}
    for box in MERGED.keys() & blocks.keys():
        blocks[box] += " and its switches"
    blocks["inputs"], blocks["outputs"] = "the robot's sensors", "to the robot"
    arrows = edges(controller, logging)
    buses, notes = _buses(arrows)
    groups = {}
    for name in blocks:
        groups.setdefault(_group_of(name), []).append(name)
    lines = ["digraph controller {", "  rankdir=LR; newrank=true;",
             f'  graph [fontname="Helvetica", fontsize=12, nodesep=0.3, ranksep=0.25, '
             f'size="{WIDTH_PX / 96:.2f},40"];',
             '  node [shape=box, style="rounded,filled", fillcolor=white, '
             'fontname="Helvetica", fontsize=11, margin="0.06,0.03"];',
             '  edge [fontname="Helvetica", fontsize=10, color="#555555", arrowsize=0.6];']
    ordered = sorted(groups, key=_order)
    rows = ([g for g in ordered if g in OUTER_LOOP],
            [g for g in ordered if g not in OUTER_LOOP])
    for row, labels in zip(("outer", "inner"), rows):  # a box per row keeps the rows apart
        lines.append(f'  subgraph cluster_{row}_loop {{\n    label=""; peripheries=0;')
        for label in labels:
            lines += _group(ordered.index(label), label, groups[label], blocks, notes)
        lines.append("  }")
    lines += _arrows(arrows, buses, groups) + _columns(groups, rows)
    lines.append("}")
    return "\n".join(lines) + "\n"


def _group(i: int, label: str, names: list, blocks: dict, notes: dict) -> list[str]:
    """The ``i``-th group's box, holding its blocks' boxes."""
    lines = [f"    subgraph cluster_{i} {{",
             f'      label={_quoted(label)}; style="rounded,filled"; peripheries=1; '
             f'fillcolor="{_COLORS[i % len(_COLORS)]}"; color="#999999";']
    for name in names:
        text = "\n".join([name, _wrapped(blocks[name]), *notes.get(name, [])])
        lines.append(f"      {_quoted(name)} [label={_quoted(text)}];")
    return lines + ["    }"]


def _buses(arrows: list) -> tuple[set, dict]:
    """The (source, signal) pairs drawn as a bus, and the lines they add to each box."""
    readers = {}
    for source, target, signal in arrows:
        readers.setdefault((source, signal), []).append(target)
    buses = {key for key, targets in readers.items() if len(targets) >= BUS_READERS}
    notes = {}
    for (source, signal) in sorted(buses):
        notes.setdefault(source, []).append(f"{signal}: {len(readers[source, signal])} readers")
        for target in readers[source, signal]:
            notes.setdefault(target, []).append(f"reads {signal}")
    return buses, notes


def _arrows(arrows: list, buses: set, groups: dict) -> list[str]:
    """One arrow per pair of boxes, labelled with the symbols of what it carries; an arrow
    between the rows does not set the columns (each row starts at the left), an arrow back
    to an earlier group (feedback) is dashed."""
    carried = {}
    for source, target, signal in arrows:
        if (source, signal) not in buses:
            carried.setdefault((source, target), []).append(SYMBOLS.get(signal, signal))
    group = {name: _order(label) for label, names in groups.items() for name in names}
    lines = []
    for (source, target), symbols in carried.items():
        back = group[target] < group[source]
        across = (group[source] < len(OUTER_LOOP)) != (group[target] < len(OUTER_LOOP))
        style = (", constraint=false" if back or across else "") + (
            ", style=dashed" if back else "")
        lines.append(f"  {_quoted(source)} -> {_quoted(target)} "
                     f"[xlabel={_quoted(', '.join(symbols))}{style}];")
    return lines


def _columns(groups: dict, rows: tuple) -> list[str]:
    """Each group one column, the groups of a row one after the other (invisible arrows)."""
    lines = [f"  {{rank=same; {'; '.join(map(_quoted, names))}}}" for names in groups.values()]
    for row in rows:
        lines += [f"  {_quoted(groups[a][0])} -> {_quoted(groups[b][0])} [style=invis];"
                  for a, b in zip(row, row[1:])]
    return lines


def _wrapped(text: str, width: int = 28) -> str:
    words, lines = text.split(" "), [""]
    for word in words:
        if lines[-1] and len(lines[-1]) + len(word) > width:
            lines.append("")
        lines[-1] = f"{lines[-1]} {word}".strip()
    return "\n".join(lines)


def _order(label: str) -> int:
    return list(GROUPS).index(label) if label in GROUPS else len(GROUPS)
