"""The controller drawn as the paper's Figs. 2 and 3 (grinding/paper_graph.py): every block
in the paper's groups, every connection of the diagram drawn once (or named as a bus), the
outer loop's row above the inner loop's, at most 1600 px wide with no text under 11 px
there, and ``grinding graph`` draws it by default."""

import collections
import json
import re

import pytest
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import PassThrough

from grinding.cli import main
from grinding.diagram import build_diagram
from grinding.paper_graph import (BUS_READERS, GROUPS, INNER_LOOP, LOGGING, MERGED,
                                  OUTER_LOOP, SYMBOLS, WIDTH_PX, edges, paper_graph_dot)
from grinding.scenario import Scenario, load_scenario
from grinding.visualization import find_system, render


@pytest.fixture(scope="module")
def controller():
    return find_system(build_diagram(Scenario()).diagram, "controller")


def _clusters(dot: str) -> dict:
    """{group label: [block names]} of the drawing."""
    found = {}
    for block in re.findall(r"subgraph cluster_\d+ \{(.*?)\n    \}", dot, re.S):
        label = re.search(r'label="([^"]*)"; style', block)[1]
        found[label] = re.findall(r'^      "(\w+)" \[label=', block, re.M)
    return found


def test_every_block_is_in_one_of_the_papers_groups(controller):
    clusters = _clusters(paper_graph_dot(controller))
    assert set(clusters) == set(GROUPS)  # no "other": each block has its place
    drawn = [name for names in clusters.values() for name in names]
    merged = {name for names in MERGED.values() for name in names}
    assert sorted(drawn) == sorted({s.get_name() for s in controller.GetSystems()}
                                   - set(LOGGING) - merged | {"inputs", "outputs"})
    with_logging = _clusters(paper_graph_dot(controller, logging=True))
    assert set(LOGGING) <= set(with_logging["other"])


def test_every_connection_once_the_command_named_after_what_goes_in(controller):
    arrows = edges(controller)
    assert len(arrows) == len(set(arrows))
    # The sensors come in through the gate; every reader reads the gated reading.
    assert {("inputs", "sensor_gate", name) for name in ("ranges", "wrench", "measured_state")} \
        == {arrow for arrow in arrows if arrow[0] == "inputs"}
    assert {("sensor_gate", "radar_orientation", "ranges"), ("sensor_gate", "ft_tare", "wrench"),
            ("sensor_gate", "joint_state_observer", "measured_state"),
            ("joint_state_observer", "arm_model", "state_estimate")} <= set(arrows)
    assert ("joint_limit_guard", "outputs", "actuation") in arrows
    # The supervisor passes the command on through its switch and demultiplexer: the
    # position loop reads r_d, dr_d and ddr_d from it, the hybrid law F_cmd, S_f and S_v.
    from_supervisor = {(b, s) for a, b, s in arrows if a == "supervisor"}
    assert {("position_control_loop", "r_d"), ("position_control_loop", "dr_d"),
            ("position_control_loop", "ddr_d"), ("hybrid_force_position_law", "f_cmd"),
            ("hybrid_force_position_law", "s_f"), ("hybrid_force_position_law", "s_v"),
            ("normal_force_estimator", "wrench_tared")} <= from_supervisor
    assert not {a for a, _, _ in arrows} & set(LOGGING)


def test_a_bus_is_named_in_its_readers_and_feedback_is_dashed(controller):
    dot = paper_graph_dot(controller)
    readers = [b for a, b, s in edges(controller) if (a, s) == ("arm_model", "arm_state")]
    assert len(readers) >= BUS_READERS
    assert not re.search(r'"arm_model" -> "\w+" \[xlabel', dot)  # drawn arrows are labelled
    assert f"arm_state: {len(readers)} readers" in dot
    assert all(re.search(rf'"{r}" \[label="[^"]*reads arm_state', dot) for r in readers)
    assert re.search(r'"joint_limit_guard" -> "joint_state_observer" '
                     rf'\[xlabel="{SYMBOLS["tau"]}", constraint=false, style=dashed\]', dot)


def test_arrows_between_two_boxes_are_one_labelled_with_every_signal(controller):
    dot = paper_graph_dot(controller)
    # the trajectory's r_d, dr_d and ddr_d into the edge stop: one arrow, three symbols
    drawn = re.findall(r'"trajectory_generator" -> "edge_stop" \[xlabel="([^"]*)"', dot)
    assert drawn == [", ".join(SYMBOLS.get(s, s) for s in ("r_d", "dr_d", "ddr_d"))]
    arrows = edges(controller)
    readers = collections.Counter((a, s) for a, _, s in arrows)
    pairs = {(a, b) for a, b, s in arrows if readers[a, s] < BUS_READERS}
    assert len(re.findall(r'^  "\w+" -> "\w+" \[xlabel=', dot, re.M)) == len(pairs)


def test_an_area_tasks_blocks_have_their_groups_too():
    # The scan's map and the planner on it join the controller with an area task.
    controller = find_system(build_diagram(load_scenario("flat_area")).diagram, "controller")
    clusters = _clusters(paper_graph_dot(controller))
    assert "other" not in clusters
    assert "surface_map" in clusters["estimation"]
    assert "surface_planner" in clusters["trajectory (jerk-limited)"]


def test_a_block_no_group_names_is_drawn_under_other():
    builder = DiagramBuilder()
    mine = builder.AddNamedSystem("my_block", PassThrough(1))
    builder.ExportInput(mine.get_input_port(), "u")
    builder.ExportOutput(mine.get_output_port(), "y")
    clusters = _clusters(paper_graph_dot(builder.Build()))
    assert clusters["other"] == ["my_block"]


MIN_TEXT_PX = 11
"""Legible at 1600 px wide: no text smaller than this, px, as drawn."""


@pytest.fixture(scope="module", params=["paper", "flat_area"])
def shipped(request):
    """The controller of the paper's scenario and of an area task (a map, a planner)."""
    return find_system(build_diagram(load_scenario(request.param)).diagram, "controller")


def test_at_most_1600_px_wide_with_no_text_under_11_px(shipped):
    svg = render(paper_graph_dot(shipped), "svg").decode()
    width_pt = float(re.search(r'<svg width="([\d.]+)pt"', svg)[1])
    assert width_pt * 96 / 72 <= WIDTH_PX + 1
    # Graphviz draws a wider layout (in pt) scaled down by its outer group's transform;
    # each text keeps its layout font size (pt): drawn at size * scale * 96/72 px.
    scale = float(re.search(r'<g id="graph0" [^>]*transform="scale\(([\d.]+)', svg)[1])
    sizes = [float(size) for size in re.findall(r'<text [^>]*font-size="([\d.]+)"', svg)]
    assert len(sizes) > 50  # boxes, groups and arrows are labelled
    assert min(sizes) * scale * 96 / 72 >= MIN_TEXT_PX


def test_the_outer_loop_is_drawn_above_the_inner_loop(shipped):
    layout = json.loads(render(paper_graph_dot(shipped), "json"))
    bottom, top = {}, {}  # of each group's box, pt, y up
    for group in layout["objects"]:
        if re.fullmatch(r"cluster_\d+", group.get("name", "")):  # the groups, not the rows
            x0, y0, x1, y1 = map(float, group["bb"].split(","))
            bottom[group["label"]], top[group["label"]] = y0, y1
    assert set(bottom) == set(GROUPS)
    assert min(bottom[g] for g in OUTER_LOOP) > max(top[g] for g in INNER_LOOP)


def test_grinding_graph_draws_the_papers_figure_by_default(tmp_path, capsys):
    out = tmp_path / "controller.svg"
    assert main(["graph", "--out", str(out)]) == 0
    svg = out.read_text()
    assert "hybrid law (eqs. 1&#45;6)" in svg and "wrist admittance (Fig. 3" in svg
    assert "controller ->" in capsys.readouterr().out
    assert main(["graph", "--drake", "--logging", "--out", str(out)]) == 2
    assert "--logging" in capsys.readouterr().err
