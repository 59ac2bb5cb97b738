"""The buses: LCM's in-process queue and ZeroMQ on the loopback interface only."""

import ipaddress
import re
import time

import pytest

from grinding.bridge import transport
from grinding.bridge.transport import BusError, open_bus
from lcm_rigs import free_port_pair


def test_memq_delivers_in_order_when_handled():
    bus = open_bus("memq://", "robot")
    got = []
    bus.subscribe("A", got.append)
    bus.publish("A", b"1")
    bus.publish("B", b"x")
    bus.publish("A", b"2")
    assert got == []  # nothing until handled
    assert bus.handle(0.0) == 2  # B has no subscriber: nothing handled
    assert got == [b"1", b"2"]
    start = time.monotonic()
    assert bus.handle(0.02) == 0  # waits for the first message, up to the timeout
    assert 0.015 < time.monotonic() - start < 1.0


def test_zmq_robot_and_controller_talk_after_the_handshake():
    url = f"zmq://127.0.0.1:{free_port_pair()}"
    robot, controller = open_bus(url, "robot"), open_bus(url, "controller")
    try:
        status, commands = [], []
        controller.subscribe("STATUS", status.append)
        robot.subscribe("COMMAND", commands.append)
        assert robot.wait_for_peer(5.0) and controller.wait_for_peer(5.0)
        for i in range(100):
            robot.publish("STATUS", b"%d" % i)
        controller.publish("COMMAND", b"c")
        deadline = time.monotonic() + 5
        while (len(status) < 100 or not commands) and time.monotonic() < deadline:
            controller.handle(0.05)
            robot.handle(0.05)
        assert status == [b"%d" % i for i in range(100)]  # none lost, in order
        assert commands == [b"c"]
    finally:
        robot.close()
        controller.close()


def test_zmq_robot_without_a_controller_waits_in_vain():
    robot = open_bus(f"zmq://127.0.0.1:{free_port_pair()}", "robot")
    try:
        assert not robot.wait_for_peer(0.05)
    finally:
        robot.close()


EVERY_INTERFACE = ipaddress.IPv4Address(0)
"""The unspecified address (a bind there listens on every interface): refused like any
address outside 127.0.0.0/8, before a socket is made."""


@pytest.mark.parametrize("url, words", [
    ("zmq://10.1.2.3:7000", "loopback"), (f"zmq://{EVERY_INTERFACE}:7000", "loopback"),
    ("zmq://localhost:7000", "loopback"), ("zmq://127.0.0.1", "port"),
    ("zmq://127.0.0.1:65535", "below 65535"),
    # IPv6's loopback, and 127.0.0.1 written as an IPv6 address, are not 127.0.0.0/8 IPv4
    ("zmq://[::1]:7000", "not ::1"), ("zmq://[::ffff:127.0.0.1]:7000", "IPv4 loopback"),
    ("zmq://127.1:7000", "dotted decimal"), ("zmq://user@127.0.0.1:7000", "loopback"),
    ("zmq://127.0.0.1:7000/x", "loopback"), ("zmq://[::1:7000", "not a URL"),
    # an option the bus does not read is refused, not ignored
    ("zmq://127.0.0.1:7000?bind=0.0.0.0", "reads no options; remove '?bind=0.0.0.0'"),
    ("zmq://127.0.0.1:7000?", "reads no options"), ("memq://?x=1", "reads no options"),
    ("zmq://127.0.0.1:7000#x", "fragment"),
    ("udpm://239.255.76.67:7667?ttl=1&bind=0.0.0.0", "'bind' is not one udpm:// reads"),
    ("udpm://239.255.76.67:7667?ttl=256", "ttl must be a whole number in [0, 255]"),
    ("udpm://239.255.76.67:7667?ttl=0&ttl=1", "given twice"),
    ("udpm://10.0.0.1:7667", "multicast"),
    ("tcpq://127.0.0.1:7700", "Java hub"), ("http://127.0.0.1:80", "memq://"),
    ("memq://null", "direct wiring"),
])
def test_unusable_urls_are_refused_in_one_line(url, words, monkeypatch):
    # Refused before any socket exists: no bus is made, so nothing is sent anywhere (the
    # multicast groups and 0.0.0.0 here are only text to refuse).
    def no_socket(*args, **kwargs):
        raise AssertionError(f"a bus was opened for {url!r}")

    monkeypatch.setattr(transport, "LcmBus", no_socket)
    monkeypatch.setattr(transport, "ZmqBus", no_socket)
    with pytest.raises(BusError, match=re.escape(words)) as error:
        open_bus(url, "robot")
    assert "\n" not in str(error.value)


def test_any_loopback_address_is_usable():
    bus = open_bus(f"zmq://127.0.0.2:{free_port_pair()}", "robot")
    bus.close()


def test_a_port_in_use_is_named():
    port = free_port_pair()
    first = open_bus(f"zmq://127.0.0.1:{port}", "robot")
    try:
        with pytest.raises(BusError, match=f"the robot cannot bind port {port} "):
            open_bus(f"zmq://127.0.0.1:{port}", "robot")
    finally:
        first.close()
