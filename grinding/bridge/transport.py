"""The buses that carry the bridge's LCM-encoded messages, chosen by URL.

- ``memq://``: LCM's in-process queue. Both sides in one process and one Simulator
  (``build_diagram(scenario, lcm="memq://")``): deterministic, nothing leaves the process.
- ``zmq://127.0.0.1:PORT``: two processes on this machine, over ZeroMQ's TCP on the loopback
  interface only (an IPv4 address in 127.0.0.0/8: not ``::1``, not a name). The robot publishes its status on PORT, the
  controller its commands on PORT + 1; each binds its own port and connects to the
  other's. A ZeroMQ message is two frames, the channel name and the LCM-encoded message.
- ``udpm://GROUP:PORT?ttl=N``: LCM's UDP multicast, what a robot network uses (GROUP an IPv4
  multicast address; the options LCM reads, ``ttl`` and ``recv_buf_size``). Not used on
  this machine (tests and benchmarks send to 127.0.0.0/8 only).

Why ZeroMQ and not LCM's ``tcpq://``: the lcm wheel ships the tcpq client, but its hub is
Java (``lcm.jar``'s ``lcm.lcm.TCPService``), which needs a JVM that pip does not install
and listens on every interface (``new ServerSocket(port)``), not only on 127.0.0.1. pyzmq is
a pip wheel, binds to the address given, and over TCP keeps the order of the messages on
each connection, which the lockstep relies on (the robot sends its status last in a cycle).
Like UDP multicast, ZeroMQ's publish/subscribe drops what is sent before the peer's
subscription has arrived; the publishers are XPUB sockets, which see it arrive (a bound XPUB
does; one that connects sees nothing until it sends, hence each side binds its own), so each
side waits for its peer (``Bus.wait_for_peer``) before it sends anything, and then loses
nothing.

``open_bus(url, side)`` returns a ``Bus``; ``side`` ("robot" or "controller") decides who
binds on zmq. A URL that cannot be used raises ``BusError`` (the CLI exits 2), and so does
any option a bus would not read (``zmq://127.0.0.1:7000?bind=0.0.0.0``): an option ignored
in silence would be a setting the user believes in and does not have.
"""

import ipaddress
import math
import select
import urllib.parse

NULL_URL = "memq://null"
"""Drake's driver convention: no LCM at all, the controller wired to the world directly."""
SIDES = ("robot", "controller")


class BusError(ValueError):
    """A URL that names no usable bus; the message says what is allowed."""


class Bus:
    """Publish/subscribe of encoded messages by channel name."""

    def publish(self, channel: str, data: bytes) -> None:
        raise NotImplementedError

    def subscribe(self, channel: str, handler) -> None:
        """``handler(data: bytes)`` is called for each message on ``channel`` by ``handle``."""
        raise NotImplementedError

    def handle(self, timeout_s: float = 0.0) -> int:
        """Calls the handlers of every message waiting, after waiting up to ``timeout_s``
        for the first; returns how many were handled."""
        raise NotImplementedError

    def wait_for_peer(self, timeout_s: float) -> bool:
        """Whether the other side listens (waits up to ``timeout_s``); LCM cannot tell, and
        says yes."""
        return True

    def close(self) -> None:
        pass


class Inbox:
    """What ``bus`` has delivered on ``channels`` and no one has taken yet, in arrival order:
    (channel, bytes) pairs. The transport's queue, like a socket's, outside any simulation:
    a bus hands each message over once, to the handler of whoever handles the bus (on one
    memq:// bus both receivers' channels), and the Inbox keeps it for its reader. A
    receiver takes its Inbox's messages in its context's update, and from then on they are
    that context's (two simulators of one diagram on one bus are two robots on one network:
    each message goes to the first that takes it)."""

    def __init__(self, bus: Bus, channels):
        self._bus = bus
        # The handlers hold the queue, not the Inbox: the bus (LCM's object) holds its
        # handlers, and a cycle through it would never be freed, nor its file descriptors.
        queue = self._queue = []
        for channel in channels:
            bus.subscribe(channel, lambda data, channel=channel: queue.append((channel, data)))

    def take(self) -> list:
        """Handles the bus and returns, and forgets, every message waiting."""
        self._bus.handle(0.0)
        taken = self._queue[:]
        self._queue.clear()
        return taken

    def waiting(self) -> list:
        """The messages waiting, left in place (the bus is not handled)."""
        return list(self._queue)


class LcmBus(Bus):
    """LCM itself (``lcm.LCM(url)``): memq:// or udpm://.

    Each LCM object holds two file descriptors until it is freed, and a Python system
    holding its bus is never freed (pydrake keeps a system with callbacks bound to it
    alive), so a process that builds many diagrams holds many: the bus waits with
    ``poll``, which any descriptor number works with, never with ``select`` (LCM's own
    ``handle_timeout`` selects, and crashes on a descriptor above 1023). ``close`` lets the
    LCM object go."""

    def __init__(self, url: str):
        import lcm

        self.url = url
        self._lcm = lcm.LCM(url)
        self._poller = select.poll()
        self._poller.register(self._lcm.fileno(), select.POLLIN)

    def publish(self, channel, data):
        self._lcm.publish(channel, data)

    def subscribe(self, channel, handler):
        self._lcm.subscribe(channel, lambda _channel, data: handler(data))

    def handle(self, timeout_s=0.0):
        count = 0
        wait_ms = math.ceil(timeout_s * 1e3) if timeout_s > 0 else 0
        while self._poller.poll(0 if count else wait_ms):
            self._lcm.handle()
            count += 1
        return count

    def close(self):
        self._poller = self._lcm = None


class ZmqBus(Bus):
    """ZeroMQ PUB/SUB over TCP on a loopback address (see the module docstring)."""

    def __init__(self, host: str, port: int, side: str):
        import zmq

        self.url = f"zmq://{host}:{port}"
        self._context = zmq.Context.instance()
        self._pub = self._context.socket(zmq.XPUB)
        self._sub = self._context.socket(zmq.SUB)
        for socket in (self._pub, self._sub):
            socket.setsockopt(zmq.LINGER, 0)
        self._sub.setsockopt(zmq.SUBSCRIBE, b"")
        mine, theirs = (port, port + 1) if side == "robot" else (port + 1, port)
        try:
            self._pub.bind(f"tcp://{host}:{mine}")
        except zmq.ZMQError as error:
            self.close()
            raise BusError(f"--lcm {self.url!r}: the {side} cannot bind port {mine} "
                           f"({error})") from None
        self._sub.connect(f"tcp://{host}:{theirs}")
        self._handlers = {}
        self._zmq = zmq

    def publish(self, channel, data):
        self._pub.send_multipart([channel.encode(), data])

    def subscribe(self, channel, handler):
        self._handlers.setdefault(channel.encode(), []).append(handler)

    def handle(self, timeout_s=0.0):
        count = 0
        if not self._sub.poll(math.ceil(timeout_s * 1e3) if timeout_s > 0 else 0):
            return 0
        while True:
            try:
                channel, data = self._sub.recv_multipart(self._zmq.NOBLOCK)
            except self._zmq.Again:
                return count
            handlers = self._handlers.get(channel, ())
            for handler in handlers:
                handler(data)
            count += bool(handlers)

    def wait_for_peer(self, timeout_s):
        """Waits for the peer's subscription to arrive at this side's publisher."""
        return bool(self._pub.poll(max(0, round(timeout_s * 1e3))))

    def close(self):
        self._pub.close()
        self._sub.close()


def open_bus(url: str, side: str) -> Bus:
    """The bus named by ``url`` for ``side`` ("robot" or "controller")."""
    if side not in SIDES:
        raise ValueError(f"side must be one of {SIDES}, got {side!r}")
    if url == NULL_URL:
        raise BusError(f"--lcm {url!r} is direct wiring, not a bus")
    try:
        parts = urllib.parse.urlsplit(url)
    except ValueError as error:  # an unclosed '[' of an IPv6 host, say
        raise BusError(f"--lcm {url!r}: not a URL ({error})") from None
    if parts.scheme == "memq":
        _refuse_options(url, parts, ())
        return LcmBus(url)
    if parts.scheme == "udpm":
        _refuse_options(url, parts, UDPM_OPTIONS)
        _multicast_group(url, parts)
        return LcmBus(url)
    if parts.scheme == "zmq":
        _refuse_options(url, parts, ())
        return ZmqBus(*_loopback_host_and_port(url, parts), side)
    if parts.scheme == "tcpq":
        raise BusError(f"--lcm {url!r}: tcpq:// needs LCM's Java hub, which listens on every "
                       "interface; use zmq://127.0.0.1:PORT between two processes here")
    raise BusError(f"--lcm {url!r}: must be memq:// (one process), zmq://127.0.0.1:PORT "
                   "(two processes on this machine) or udpm://GROUP:PORT (a robot network)")


UDPM_OPTIONS = {"ttl": (0, 255), "recv_buf_size": (1, 2**31 - 1)}
"""The query options LCM's udpm:// reads, each an integer in [low, high]: the multicast
time-to-live (0: the packets stay on this host, 1: on the local network) and the kernel's
receive buffer in bytes."""
LOOPBACK = ipaddress.IPv4Network("127.0.0.0/8")


def _refuse_options(url: str, parts, allowed: dict) -> None:
    """BusError unless every query option of ``url`` is one of ``allowed`` (name: integer
    range), once, with a whole number in its range; and no fragment."""
    if "#" in url:
        raise BusError(f"--lcm {url!r}: a '#' fragment means nothing to a bus")
    query = url.partition("?")[2] if "?" in url else None
    if query is None:
        return
    if not allowed:
        raise BusError(f"--lcm {url!r}: {parts.scheme}:// reads no options; remove "
                       f"'?{query}'")
    names = [item.partition("=")[0] for item in query.split("&")]
    for item in query.split("&"):
        name, _, value = item.partition("=")
        if name not in allowed or names.count(name) > 1:
            raise BusError(f"--lcm {url!r}: option {name!r} " + (
                "given twice" if name in allowed else
                f"is not one {parts.scheme}:// reads ({', '.join(sorted(allowed))})"))
        low, high = allowed[name]
        if not (value.isdigit() and low <= int(value) <= high):
            raise BusError(f"--lcm {url!r}: option {name} must be a whole number in "
                           f"[{low}, {high}], got {value!r}")


def _address(parts):
    """(IPv4 address, port) of a URL's HOST:PORT, or None unless the host is an IPv4 address
    in dotted decimal, the port a number, and there is no user and no path."""
    try:
        host, port = ipaddress.IPv4Address(parts.hostname or ""), parts.port
    except ValueError:
        return None
    if not port or parts.netloc != f"{host}:{port}" or parts.path not in ("", "/"):
        return None
    return host, port


def _loopback_host_and_port(url: str, parts) -> tuple:
    """(host, port) of a zmq:// URL: an IPv4 loopback address (127.0.0.0/8) and a port p
    with p + 1 a port too, or BusError."""
    address = _address(parts)
    if address is None or address[0] not in LOOPBACK or not 0 < address[1] < 65535:
        raise BusError(f"--lcm {url!r}: must be zmq://127.0.0.1:PORT, an IPv4 loopback "
                       "address (127.0.0.0/8 in dotted decimal: not ::1, not a name) and a "
                       "port below 65535 (the robot binds PORT, the controller PORT + 1)")
    return str(address[0]), address[1]


def _multicast_group(url: str, parts) -> None:
    """BusError unless a udpm:// URL names an IPv4 multicast group (224.0.0.0/4)."""
    address = _address(parts)
    if address is None or not address[0].is_multicast:
        raise BusError(f"--lcm {url!r}: must be udpm://GROUP:PORT, GROUP an IPv4 multicast "
                       "address (224.0.0.0/4 in dotted decimal) and PORT a number")
