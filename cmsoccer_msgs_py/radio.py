"""The radio packet carried on /radio/tx as std_msgs/UInt8MultiArray.data.

One packet carries the wheel speeds for up to five robots of one team. All
fields little-endian:

    offset size  field
    0      2     magic  b"CM"
    2      1     version (1)
    3      1     team    (0 yellow, 1 blue)
    4      2     seq     u16, wraps
    6      8     stamp   u64, nanoseconds of sim time of the camera frame
                         this packet answers (the cmd_vel stamps)
    14     1     flags   bit 0 ACK_ONLY: no commands; the frame was seen and
                         deliberately not answered (radio rate limit). Lockstep
                         uses it; it is not a radio transmission.
    15     1     n       number of robot entries (0..5)
    16     5*n   entries id u8, v_l i16, v_r i16 (wheel speeds in mm/s)
    16+5n  2     crc     CRC-16/CCITT-FALSE of every byte before it

Decoding never raises for bad bytes: `decode` returns (packet, None) or
(None, reason) so that a receiver can log one line and keep running; the
reason is a `Rejection`, a str whose `kind` names the check that failed (one
of REJECTION_KINDS), so that a receiver can log each kind once.
"""
from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field

MAGIC = b"CM"
VERSION = 1
FLAG_ACK_ONLY = 0x01
MAX_ROBOTS = 5
TEAM_CODES = {"yellow": 0, "blue": 1}
TEAM_NAMES = {v: k for k, v in TEAM_CODES.items()}

_HEADER = struct.Struct("<2sBBHQBB")
_ENTRY = struct.Struct("<Bhh")
_CRC = struct.Struct("<H")
MM_PER_M = 1000.0
INT16_MAX = 32767


REJECTION_KINDS = ("truncated", "magic", "version", "team", "entries", "length", "checksum", "flags",
                   "ack_with_commands")


class Rejection(str):
    """Why `decode` refused a packet: the text, with details; `kind` is the check (REJECTION_KINDS)."""

    kind: str

    def __new__(cls, kind: str, text: str) -> "Rejection":
        if kind not in REJECTION_KINDS:
            raise ValueError(f"unknown rejection kind {kind!r}")
        obj = super().__new__(cls, text)
        obj.kind = kind
        return obj


@dataclass(frozen=True)
class WheelCommand:
    """Wheel speeds for one robot, m/s (REP 103)."""

    robot_id: int
    v_left: float
    v_right: float


@dataclass(frozen=True)
class RadioPacket:
    team: str
    seq: int
    stamp_ns: int
    commands: tuple[WheelCommand, ...] = field(default_factory=tuple)
    ack_only: bool = False


def crc16_ccitt(data: bytes, crc: int = 0xFFFF) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF); check("123456789") == 0x29B1."""
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc


def _to_mm(v: float) -> int:
    if not math.isfinite(v):
        raise ValueError(f"wheel speed {v!r} is not finite")
    mm = int(round(v * MM_PER_M))
    if abs(mm) > INT16_MAX:
        raise ValueError(f"wheel speed {v!r} m/s does not fit the packet (|v| <= 32.767)")
    return mm


def encode(packet: RadioPacket) -> bytes:
    """Serialize a packet. Raises ValueError for values the format cannot carry."""
    if packet.team not in TEAM_CODES:
        raise ValueError(f"unknown team {packet.team!r}")
    if len(packet.commands) > MAX_ROBOTS:
        raise ValueError(f"at most {MAX_ROBOTS} commands per packet")
    if packet.ack_only and packet.commands:
        raise ValueError("an ACK_ONLY packet carries no commands")
    if not 0 <= packet.stamp_ns < 2**64:
        raise ValueError("stamp_ns out of range")
    flags = FLAG_ACK_ONLY if packet.ack_only else 0
    body = bytearray(_HEADER.pack(MAGIC, VERSION, TEAM_CODES[packet.team], packet.seq & 0xFFFF,
                                  packet.stamp_ns, flags, len(packet.commands)))
    for c in packet.commands:
        if not 0 <= c.robot_id <= 255:
            raise ValueError(f"robot id {c.robot_id} out of range")
        body += _ENTRY.pack(c.robot_id, _to_mm(c.v_left), _to_mm(c.v_right))
    body += _CRC.pack(crc16_ccitt(bytes(body)))
    return bytes(body)


def decode(data: bytes) -> tuple[RadioPacket | None, Rejection | None]:
    """Parse bytes into a packet: (packet, None), or (None, why it was rejected).

    Robot ids are not range-checked here (the receiver knows its team size);
    everything about the byte layout is, reserved flag bits included, so that
    every packet accepted is exactly what `encode` makes of it.
    """
    try:
        data = bytes(data)
    except (TypeError, ValueError) as e:  # not a byte sequence at all
        return None, Rejection("truncated", f"not bytes: {e}")
    if len(data) < _HEADER.size + _CRC.size:
        return None, Rejection("truncated", f"truncated packet ({len(data)} bytes, need >= "
                                            f"{_HEADER.size + _CRC.size})")
    magic, version, team, seq, stamp_ns, flags, n = _HEADER.unpack_from(data)
    if magic != MAGIC:
        return None, Rejection("magic", f"bad magic {magic!r}")
    if version != VERSION:
        return None, Rejection("version", f"unsupported version {version}")
    if team not in TEAM_NAMES:
        return None, Rejection("team", f"unknown team code {team}")
    if n > MAX_ROBOTS:
        return None, Rejection("entries", f"too many entries ({n} > {MAX_ROBOTS})")
    want = _HEADER.size + n * _ENTRY.size + _CRC.size
    if len(data) != want:
        return None, Rejection("length", f"length {len(data)} does not match {n} entries ({want} bytes)")
    (crc,) = _CRC.unpack_from(data, want - _CRC.size)
    if crc != crc16_ccitt(data[: want - _CRC.size]):
        return None, Rejection("checksum", "checksum mismatch")
    if flags & ~FLAG_ACK_ONLY:
        return None, Rejection("flags", f"reserved flag bits set (flags 0x{flags:02x})")
    ack_only = bool(flags & FLAG_ACK_ONLY)
    if ack_only and n:
        return None, Rejection("ack_with_commands", "ACK_ONLY packet with commands")
    commands = []
    for i in range(n):
        rid, vl, vr = _ENTRY.unpack_from(data, _HEADER.size + i * _ENTRY.size)
        commands.append(WheelCommand(rid, vl / MM_PER_M, vr / MM_PER_M))
    return RadioPacket(TEAM_NAMES[team], seq, stamp_ns, tuple(commands), ack_only), None
