"""Connections that can be left open: a loop broken at a named signal, for linearizing it."""

from pydrake.systems.framework import DiagramBuilder


def open_wiring(builder: DiagramBuilder, open_signals=()):
    """``connect(source, destination)``, which is ``builder.Connect`` except for an output
    port named in ``open_signals`` as ``"system.port"`` (e.g. ``"force_limiter.f_cmd"``):
    that connection is left open, the source exported as a diagram output and its
    destinations fed from a diagram input, both named ``"system.port"`` (to break a loop
    there, e.g. for ``grinding.analysis.linearize``). Returns (connect, check); ``check()`` raises
    ValueError naming the signals that matched no connection."""
    wanted, exported = set(open_signals), set()

    def connect(source, destination):
        name = f"{source.get_system().get_name()}.{source.get_name()}"
        if name not in wanted:
            builder.Connect(source, destination)
        elif name in exported:
            builder.ConnectInput(name, destination)
        else:
            builder.ExportOutput(source, name)
            builder.ExportInput(destination, name)
            exported.add(name)

    def check():
        if wanted - exported:
            raise ValueError(f"open_signals: no connection from {sorted(wanted - exported)}")
    return connect, check
