"""The bridge's four LCM channels and their messages, to and from numpy.

Each message is one of ``grinding/bridge/lcmtypes`` (Drake's ``lcmt_*`` payload under a
``drake.lcmt_header``): ``header.utime`` is the sample time in integer microseconds of the
robot's clock, ``header.seq`` the sample's number on its channel. On the wire they are LCM's
own encoding (fingerprint, then big-endian fields), whatever the transport.

========================  =====================  ============================  ==========
channel                   from -> to             values                        rate
========================  =====================  ============================  ==========
``GRINDING_ARM_STATUS``   robot -> controller    q (6, rad), v (6, rad/s),     robot cycle
                                                 drive torques (6, N m)
``GRINDING_WRENCH``       robot -> controller    F/T [torque (N m); force (N)] F/T rate
                                                 on the tool at So, in S
``GRINDING_RANGES``       robot -> controller    4 ranges (m, +inf no return)  radar rate
``GRINDING_ARM_COMMAND``  controller -> robot    joint torques (6, N m)        per status
========================  =====================  ============================  ==========

A command's header repeats the utime and seq of the status it was computed from.
"""

import dataclasses as dc
import io
import struct

import drake
import numpy as np

from grinding.bridge.lcmtypes.grinding_lcm import (lcmt_arm_command, lcmt_arm_status,
                                                   lcmt_ranges, lcmt_wrench)
from grinding.model.robot import FT_JOINT, RADAR_FRAMES, TOOL_BODY

STATUS = "GRINDING_ARM_STATUS"
WRENCH = "GRINDING_WRENCH"
RANGES = "GRINDING_RANGES"
COMMAND = "GRINDING_ARM_COMMAND"
NUM_JOINTS = 6


@dc.dataclass(frozen=True)
class Sample:
    """One decoded message: ``utime`` (us), ``seq``, ``values`` (a float array)."""

    utime: int
    seq: int
    values: np.ndarray


class Samples(tuple):
    """Samples (or tuples of them), never changed once made: a copy of a context shares
    them (``deepcopy`` returns the same object), so abstract state holding them costs no
    copy at each update."""

    def __deepcopy__(self, memo):
        return self


def utime(t: float) -> int:
    """A time in s as integer microseconds (the headers' unit)."""
    return round(t * 1e6)


def _header(t_us: int, seq: int, frame: str = "") -> drake.lcmt_header:
    header = drake.lcmt_header()
    header.utime, header.seq, header.frame_name = t_us, seq, frame
    return header


def _decode(cls, data: bytes, channel: str):
    """``cls.decode(data)``; ValueError for bytes that are not exactly one: another type's
    fingerprint, too short, an array length that is negative or longer than the bytes, or
    bytes left over after the message."""
    buffer = io.BytesIO(data)
    try:
        message = cls.decode(buffer)
    except (ValueError, struct.error, OverflowError, MemoryError) as error:
        raise ValueError(f"{channel}: not an {cls.__name__} ({error})") from None
    if buffer.tell() != len(data):
        raise ValueError(f"{channel}: {len(data) - buffer.tell()} bytes after an "
                         f"{cls.__name__}")
    return message


def _sized(values, size: int, what: str) -> list:
    if len(values) != size:
        raise ValueError(f"{what}: expected {size} values, got {len(values)}")
    return list(values)


def encode_status(t_us: int, seq: int, measured_state, torque) -> bytes:
    """``measured_state`` [q; v] (12) and the drives' ``torque`` (6) as an lcmt_arm_status."""
    message = lcmt_arm_status()
    message.header = _header(t_us, seq)
    status = message.status
    status.utime, status.num_joints = t_us, NUM_JOINTS
    x = np.asarray(measured_state, float)
    status.joint_position_measured = list(x[:NUM_JOINTS])
    status.joint_velocity_estimated = list(x[NUM_JOINTS:])
    status.joint_torque_measured = list(np.asarray(torque, float))
    zeros = [0.0] * NUM_JOINTS
    status.joint_position_commanded = status.joint_position_ipo = zeros
    status.joint_torque_commanded = status.joint_torque_external = zeros
    return message.encode()


def decode_status(data: bytes) -> Sample:
    """values = [q; v] (12). ValueError for a message that is not an lcmt_arm_status of six
    joints."""
    message = _decode(lcmt_arm_status, data, STATUS)
    status = message.status
    return Sample(message.header.utime, message.header.seq, np.array(
        _sized(status.joint_position_measured, NUM_JOINTS, STATUS)
        + _sized(status.joint_velocity_estimated, NUM_JOINTS, STATUS)))


def encode_command(t_us: int, seq: int, torque) -> bytes:
    """Joint torques (6, N m) answering the status (t_us, seq), as an lcmt_arm_command."""
    message = lcmt_arm_command()
    message.header = _header(t_us, seq)
    command = message.command
    command.utime, command.num_joints, command.joint_position = t_us, 0, []
    command.num_torques = NUM_JOINTS
    command.joint_torque = _sized(np.asarray(torque, float), NUM_JOINTS, COMMAND)
    return message.encode()


def decode_command(data: bytes) -> Sample:
    """values = joint torques (6). ValueError for a message that is not an lcmt_arm_command
    of six torques and no positions."""
    message = _decode(lcmt_arm_command, data, COMMAND)
    command = message.command
    if command.num_joints != 0:
        raise ValueError(f"{COMMAND}: a torque command carries no positions")
    return Sample(message.header.utime, message.header.seq,
                  np.array(_sized(command.joint_torque, NUM_JOINTS, COMMAND)))


def encode_wrench(t_us: int, seq: int, wrench) -> bytes:
    """The F/T reading [torque (N m); force (N)] (Drake's order) as an lcmt_wrench."""
    message = lcmt_wrench()
    message.header = _header(t_us, seq, FT_JOINT)
    w = message.wrench
    w.timestamp = t_us // 1000
    w.tx, w.ty, w.tz, w.fx, w.fy, w.fz = (float(x) for x in _sized(wrench, 6, WRENCH))
    return message.encode()


def decode_wrench(data: bytes) -> Sample:
    """values = [torque (N m); force (N)] (6)."""
    message = _decode(lcmt_wrench, data, WRENCH)
    w = message.wrench
    return Sample(message.header.utime, message.header.seq,
                  np.array([w.tx, w.ty, w.tz, w.fx, w.fy, w.fz]))


def encode_ranges(t_us: int, seq: int, ranges) -> bytes:
    """The four radar ranges (m, +inf no return) as an lcmt_ranges."""
    message = lcmt_ranges()
    message.header = _header(t_us, seq, TOOL_BODY)
    signal = message.ranges
    signal.timestamp = t_us // 1000
    signal.val = [float(r) for r in _sized(ranges, len(RADAR_FRAMES), RANGES)]
    signal.coord, signal.dim = list(RADAR_FRAMES), len(RADAR_FRAMES)
    return message.encode()


def decode_ranges(data: bytes) -> Sample:
    """values = the four ranges (m)."""
    message = _decode(lcmt_ranges, data, RANGES)
    return Sample(message.header.utime, message.header.seq,
                  np.array(_sized(message.ranges.val, len(RADAR_FRAMES), RANGES)))


DECODERS = {STATUS: decode_status, WRENCH: decode_wrench, RANGES: decode_ranges,
            COMMAND: decode_command}
"""channel: its decoder (bytes -> Sample, ValueError for a message that is not its type)."""
