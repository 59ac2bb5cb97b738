"""The user's own block in place of one of the controller's, by its name
(``build_controller(..., replace={"force_control_loop": MyForceLaw(...)})``): checked to have
the block's ports, by name, kind and size (``check_replacement``), and added in its place
(``adder``)."""

from pydrake.systems.framework import DiagramBuilder, PortDataType


def check_replacement(name: str, block, replacement) -> None:
    """ValueError (one line, naming the port) unless ``replacement`` is a System with the
    input ports and the output ports of ``block``, by name, kind (vector or abstract) and
    size, and no other input port (it would be left unconnected)."""
    if not hasattr(replacement, "num_input_ports"):
        raise ValueError(f"replace[{name!r}]: expected a pydrake System, got "
                         f"{type(replacement).__name__}")

    def ports(system, kind):
        count = getattr(system, f"num_{kind}_ports")()
        get = getattr(system, f"get_{kind}_port")
        return {get(i).get_name(): get(i) for i in range(count)}

    for kind in ("input", "output"):
        theirs = ports(replacement, kind)
        for port_name, port in ports(block, kind).items():
            other = theirs.get(port_name)
            if other is None:
                raise ValueError(f"replace[{name!r}]: has no {kind} port {port_name!r} "
                                 f"({_port_text(port)}), which {name} has")
            if (other.get_data_type() != port.get_data_type()
                    or (port.get_data_type() == PortDataType.kVectorValued
                        and other.size() != port.size())):
                raise ValueError(f"replace[{name!r}]: {kind} port {port_name!r} is "
                                 f"{_port_text(other)}, {name}'s is {_port_text(port)}")
        extra = sorted(set(theirs) - set(ports(block, kind))) if kind == "input" else []
        if extra:
            raise ValueError(f"replace[{name!r}]: input port {extra[0]!r} is not one of "
                             f"{name}'s ({', '.join(ports(block, kind))}): it would be "
                             "left unconnected")


def _port_text(port) -> str:
    return (f"a vector of {port.size()}" if port.get_data_type() == PortDataType.kVectorValued
            else "abstract")


def adder(builder: DiagramBuilder, replace: dict | None):
    """``add(name, system)``: ``builder.AddNamedSystem(name, system)``, or of the user's
    replacement for ``name`` once its ports are checked (``check_replacement``);
    ``add.check_used()`` raises ValueError for a replacement whose name is no block's."""
    replace = dict(replace or {})
    added = []

    def add(name, system):
        added.append(name)
        if name in replace:
            check_replacement(name, system, replace[name])
            system = replace[name]
        return builder.AddNamedSystem(name, system)

    def check_used():
        unknown = sorted(set(replace) - set(added))
        if unknown:
            raise ValueError(f"replace: no block named {unknown[0]!r} (the blocks: "
                             f"{', '.join(added)})")
    add.check_used = check_used
    return add
