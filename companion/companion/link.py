"""The MAVLink2 link to the firmware: one connection URL, the boat's dialect,
optional signing, and a tlog of every message in both directions.

Transports: ``serial:///dev/ttyUSB0:921600`` (pyserial; a pty path works the
same), ``udpin://HOST:PORT`` (listen), ``udpout://HOST:PORT`` (send),
``tcp://HOST:PORT``. A serial port that disappears raises ``LinkLost``;
``reopen()`` tries again.
"""

from __future__ import annotations

import socket
import struct
import time
from pathlib import Path

from . import dialect
from .mission import LinkSpec

COMPANION_SYSID, COMPANION_COMPID = 255, 191  # MAV_COMP_ID_ONBOARD_COMPUTER


def signing_timestamp() -> int:
    """MAVLink's signing timestamp now: 10 us units since 2015-01-01."""
    return int((time.time() - 1420070400) * 1e5)


class LinkLost(ConnectionError):
    pass


class Transport:
    def read(self) -> bytes: ...
    def write(self, data: bytes) -> None: ...
    def close(self) -> None: ...


def open_serial(device: str, baud: int):
    """The port opened without toggling DTR or RTS. pyserial's defaults assert
    both on open, and on an ESP32 DevKit those lines drive the auto-program
    circuit (EN and GPIO0): a companion (re)connecting would reset the boat.
    Setting them before ``open()`` keeps them released from the first moment."""
    import serial

    port = serial.Serial()
    port.port = device
    port.baudrate = baud
    port.timeout = 0
    port.write_timeout = 1.0
    port.exclusive = False
    port.dsrdtr = False
    port.rtscts = False
    port.dtr = False
    port.rts = False
    try:
        port.open()
    except (serial.SerialException, OSError, ValueError) as e:
        raise LinkLost(f"serial port {device}: {e}") from e
    return port


class SerialTransport(Transport):
    def __init__(self, device: str, baud: int):
        import serial

        self.device = device
        self.port = open_serial(device, baud)

    def read(self) -> bytes:
        import serial

        try:
            return self.port.read(4096)
        except (serial.SerialException, OSError) as e:
            raise LinkLost(f"serial port {self.device}: {e}") from e

    def write(self, data: bytes) -> None:
        import serial

        try:
            self.port.write(data)
        except (serial.SerialException, OSError) as e:
            raise LinkLost(f"serial port {self.device}: {e}") from e

    def fileno(self) -> int:
        return self.port.fileno()

    def close(self) -> None:
        try:
            self.port.close()
        except OSError:
            pass


class UdpTransport(Transport):
    def __init__(self, host: str, port: int, listen: bool):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.peer = None if listen else (host, port)
        if listen:
            self.sock.bind((host, port))
        self.sock.setblocking(False)

    def read(self) -> bytes:
        out = []
        while True:
            try:
                data, addr = self.sock.recvfrom(65536)
            except BlockingIOError:
                break
            self.peer = self.peer or addr
            out.append(data)
        return b"".join(out)

    def write(self, data: bytes) -> None:
        if self.peer is not None:
            try:
                self.sock.sendto(data, self.peer)
            except OSError:
                pass  # a GCS that is not listening is not our problem

    def fileno(self) -> int:
        return self.sock.fileno()

    def close(self) -> None:
        self.sock.close()


class TcpTransport(Transport):
    def __init__(self, host: str, port: int):
        try:
            self.sock = socket.create_connection((host, port), timeout=5)
        except OSError as e:
            raise LinkLost(f"tcp {host}:{port}: {e}") from e
        self.sock.setblocking(False)

    def read(self) -> bytes:
        try:
            data = self.sock.recv(65536)
        except BlockingIOError:
            return b""
        except OSError as e:
            raise LinkLost(str(e)) from e
        if not data:
            raise LinkLost("tcp peer closed the connection")
        return data

    def write(self, data: bytes) -> None:
        try:
            self.sock.sendall(data)
        except OSError as e:
            raise LinkLost(str(e)) from e

    def fileno(self) -> int:
        return self.sock.fileno()

    def close(self) -> None:
        self.sock.close()


def open_transport(spec: LinkSpec) -> Transport:
    if spec.kind == "serial":
        return SerialTransport(spec.device, spec.baud)
    if spec.kind in ("udpin", "udpout"):
        return UdpTransport(spec.host, spec.port, listen=spec.kind == "udpin")
    return TcpTransport(spec.host, spec.port)


class TLog:
    """pymavlink's telemetry log: per message an 8-byte big-endian timestamp (us since the epoch) and its bytes."""

    def __init__(self, path: Path):
        self.f = open(path, "ab", buffering=0)  # unbuffered: a kill -9 loses nothing already written

    def write(self, raw: bytes) -> None:
        self.f.write(struct.pack(">Q", int(time.time() * 1e6)) + raw)

    def close(self) -> None:
        self.f.close()


class Link:
    def __init__(self, spec: LinkSpec, tlog: TLog | None = None, signing_key: bytes | None = None, forward: Transport | None = None):
        self.spec = spec
        self.mod = dialect.load()
        self.mav = self.mod.MAVLink(None, srcSystem=COMPANION_SYSID, srcComponent=COMPANION_COMPID)
        self.mav.robust_parsing = True
        if signing_key is not None:
            self.set_signing_key(signing_key)
        self.tlog = tlog
        self.forward = forward
        self.transport = open_transport(spec)
        self.bad_frames = 0

    def set_signing_key(self, key: bytes | None) -> None:
        """Sign what goes out and accept only signed messages with `key` (None: signing off)."""
        if key is None:
            self.mav.signing.secret_key = None
            self.mav.signing.sign_outgoing = False
            self.mav.signing.allow_unsigned_callback = None
            return
        self.mav.signing.secret_key = key
        self.mav.signing.link_id = 0
        self.mav.signing.timestamp = signing_timestamp()
        self.mav.signing.sign_outgoing = True
        self.mav.signing.allow_unsigned_callback = lambda _mav, _msgid: False

    def reopen(self) -> None:
        try:
            self.transport.close()
        except OSError:
            pass
        self.transport = open_transport(self.spec)

    def fileno(self) -> int:
        return self.transport.fileno()

    def receive(self) -> list:
        data = self.transport.read()
        if not data:
            return []
        if self.forward is not None:
            self.forward.write(data)  # the GCS sees the boat's own messages
        msgs = []
        for m in self.mav.parse_buffer(data) or []:
            if m.get_type() == "BAD_DATA":
                self.bad_frames += 1
                continue
            if self.tlog is not None:
                self.tlog.write(m.get_msgbuf())
            msgs.append(m)
        return msgs

    def send(self, msg) -> None:
        raw = msg.pack(self.mav)
        self.transport.write(raw)
        if self.tlog is not None:
            self.tlog.write(raw)

    # Messages the companion sends.
    def heartbeat(self) -> None:
        m = self.mod
        self.send(m.MAVLink_heartbeat_message(m.MAV_TYPE_ONBOARD_CONTROLLER, m.MAV_AUTOPILOT_INVALID, 0, 0, m.MAV_STATE_ACTIVE, 3))

    def command(self, sample_seq: int, surge: float, yaw_rate: float) -> None:
        self.send(self.mod.MAVLink_asv_command_message(int(sample_seq), float(surge), float(yaw_rate), 1, 1))

    def arm(self, on: bool) -> None:
        m = self.mod
        self.send(m.MAVLink_command_long_message(1, 1, m.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1.0 if on else 0.0, 0, 0, 0, 0, 0, 0))

    def param_set(self, name: str, value: float) -> None:
        m = self.mod
        self.send(m.MAVLink_param_set_message(1, 1, name.encode(), float(value), m.MAV_PARAM_TYPE_REAL32))

    def param_request(self, name: str) -> None:
        self.send(self.mod.MAVLink_param_request_read_message(1, 1, name.encode(), -1))

    def close(self) -> None:
        self.transport.close()
        if self.forward is not None:
            self.forward.close()
