"""Seeing the system: the block diagram through Graphviz, the 3-D scene through Meshcat.

The graph helpers draw any System (the closed loop of ``grinding.diagram.build_diagram``
reads like the paper's Figs. 2 and 3: its blocks carry the paper's names). The Meshcat
helpers add the scene and the contact forces to a diagram, and record a run into a
self-contained ``replay.html`` that opens offline.
"""

from __future__ import annotations

import contextlib
import logging
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pydot
from pydrake.geometry import Meshcat, MeshcatParams, MeshcatVisualizer, MeshcatVisualizerParams
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams
from pydrake.systems.framework import Diagram, DiagramBuilder, System

PUBLISH_PERIOD = 1 / 32
"""s: how often the scene and the contact forces are sent (and recorded)."""
NEWTONS_PER_METER = 200.0
"""N/m: the length scale of the contact force arrows (the paper's 50 N push: 0.25 m)."""
ARROW_RADIUS = 0.008
"""m: the contact force arrows' radius."""
SCENE_ALPHA = 0.6
"""Opacity of the scene (arm and wall): the force on the disc points back along the tool and
the forearm (the wrist roll axis), so it shows only through a translucent arm."""
CAMERA_W = np.array([0.55, -1.75, 1.75])
CAMERA_TARGET_W = np.array([1.25, -0.1, 0.95])
"""m in W: the initial view, from the side and above: the arm at the origin, the disc on the
wall 1.5 m ahead along +x."""
GRAPH_FORMATS = (".svg", ".png")


class GraphvizMissing(RuntimeError):
    """Graphviz's ``dot`` is not on PATH."""


# ---------------------------------------------------------------- block diagrams


def _systems(root: System):
    """``root`` and every system nested in it, depth first."""
    yield root
    if isinstance(root, Diagram):
        for system in root.GetSystems():
            yield from _systems(system)


def system_names(root: System) -> list[str]:
    """The names of ``root`` and of every system nested in it, depth first."""
    return [system.get_name() for system in _systems(root)]


def find_system(root: System, name: str) -> System:
    """The first system called ``name`` in ``root`` (itself or nested at any depth).

    Raises LookupError, naming the available systems, when there is none."""
    for system in _systems(root):
        if system.get_name() == name:
            return system
    raise LookupError(f"no system named {name!r} in {root.get_name()!r}; available: "
                      + ", ".join(system_names(root)))


def graph_dot(system: System, max_depth: int | None = None) -> str:
    """Graphviz source of ``system``, nested diagrams expanded ``max_depth`` levels (all by
    default)."""
    if max_depth is None:
        return system.GetGraphvizString()
    return system.GetGraphvizString(max_depth=max_depth)


def render(dot_source: str, fmt: str) -> bytes:
    """Runs ``dot -T<fmt>`` on ``dot_source`` through pydot's Graphviz call.

    The source goes to ``dot`` as is: parsing it into a ``pydot.Dot`` first
    (``graph_from_dot_data``) takes ~4 s for the closed loop and renders the same figure."""
    if shutil.which("dot") is None:
        raise GraphvizMissing("Graphviz's `dot` is not on PATH: run `bash setup.sh`")
    with tempfile.TemporaryDirectory() as tmp:
        source = Path(tmp, "graph.dot")
        source.write_text(dot_source, encoding="utf-8")
        out, err, process = pydot.call_graphviz("dot", [f"-T{fmt}", str(source)], tmp)
    if process.returncode != 0:
        message = err.decode(errors="replace").strip().splitlines() or ["no message"]
        raise RuntimeError(f"dot -T{fmt} failed: {message[0]}")
    return out


def graph_svg(system: System, max_depth: int | None = None) -> str:
    """``system``'s block diagram as SVG text (e.g. to show inline in a notebook)."""
    return render(graph_dot(system, max_depth), "svg").decode("utf-8")


def write_graph(system: System, path, max_depth: int | None = None) -> Path:
    """Writes ``system``'s block diagram to ``path``; its suffix (.svg, .png) is the format."""
    path = Path(path)
    fmt = path.suffix.lower()
    if fmt not in GRAPH_FORMATS:
        raise ValueError(f"{str(path)!r}: the suffix must be one of "
                         + ", ".join(GRAPH_FORMATS))
    path.write_bytes(render(graph_dot(system, max_depth), fmt[1:]))
    return path


# ---------------------------------------------------------------- Meshcat


def make_meshcat(*, hidden: bool = False) -> Meshcat:
    """A Meshcat server (port 7000 or the next free one), its camera on the arm and the wall.
    A ``hidden`` one, for recording a replay nobody watches live, listens on localhost
    alone and does not log its URL."""
    if hidden:
        drake_log = logging.getLogger("drake")
        level = drake_log.level
        drake_log.setLevel(logging.WARNING)
        try:
            meshcat = Meshcat(MeshcatParams(host="localhost"))
        finally:
            drake_log.setLevel(level)
    else:
        meshcat = Meshcat()
    meshcat.SetCameraPose(CAMERA_W, CAMERA_TARGET_W)
    return meshcat


def add_visualizers(builder: DiagramBuilder, world: System, meshcat: Meshcat) -> None:
    """Adds the scene (illustration geometry, with an opacity slider) and the contact force
    arrows (red: force, blue: moment) to ``builder``, fed by ``world``'s ``query_object``
    and ``contact_results`` outputs."""
    query = world.GetOutputPort("query_object")
    params = MeshcatVisualizerParams(publish_period=PUBLISH_PERIOD, enable_alpha_slider=True,
                                     initial_alpha_slider_value=SCENE_ALPHA)
    # A MeshcatVisualizer adds its slider to the Meshcat and leaves it there: remove the
    # one of a previous diagram drawn in the same Meshcat (compare's second run, notebooks).
    slider = f"{params.prefix} α"
    if slider in meshcat.GetSliderNames():
        meshcat.DeleteSlider(slider)
    MeshcatVisualizer.AddToBuilder(builder, query, meshcat, params)
    ContactVisualizer.AddToBuilder(
        builder, world.GetOutputPort("contact_results"), query, meshcat,
        ContactVisualizerParams(publish_period=PUBLISH_PERIOD,
                                newtons_per_meter=NEWTONS_PER_METER, radius=ARROW_RADIUS))


@contextlib.contextmanager
def recording(meshcat: Meshcat, replay=None, *, live: bool = True):
    """Records what the visualizers publish inside the ``with`` block; on leaving it, even
    through an exception, publishes the recording and writes it to ``replay`` (a
    self-contained HTML file) when given. ``live`` also updates the browsers watching."""
    meshcat.DeleteRecording()
    meshcat.StartRecording(frames_per_second=1 / PUBLISH_PERIOD,
                           set_visualizations_while_recording=live)
    try:
        yield meshcat
    finally:
        meshcat.StopRecording()
        meshcat.PublishRecording()
        if replay is not None:
            write_replay(meshcat, replay)


def write_replay(meshcat: Meshcat, path) -> Path:
    """Writes ``meshcat``'s scene and published recording as one offline HTML file."""
    path = Path(path)
    path.write_text(meshcat.StaticHtml(), encoding="utf-8")
    return path
