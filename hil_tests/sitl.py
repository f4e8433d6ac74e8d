"""Drive the firmware SITL binary: lockstep time and sensor bytes over its UDP
world port, the companion link over its real pseudo-terminal.

    with Sitl(tmp_path) as fw:
        link = fw.open_companion()          # a raw serial port (the pty's slave)
        fw.advance(0.5)                     # run 0.5 s of firmware time
        fw.pwm                              # (left_us, right_us) last applied
"""

from __future__ import annotations

import os
import pty
import select
import threading
import time
import socket
import math
import struct
import subprocess
import termios
import tty
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SITL_BINARY = ROOT / "build" / "firmware" / "asv_sitl"


def nmea(body: str) -> bytes:
    """A sentence with its checksum: nmea("GPGGA,...") -> b"$GPGGA,...*hh\\r\\n"."""
    ck = 0
    for ch in body.encode():
        ck ^= ch
    return f"${body}*{ck:02X}\r\n".encode()


def bow_heading_deg(psi_rad: float) -> float:
    """A map-frame yaw (0 = east, counter-clockwise) as a compass reads it (0 = north, clockwise)."""
    return math.degrees(math.pi / 2 - psi_rad) % 360.0


def compass_registers(heading_deg: float, calibration: int = 3) -> bytes:
    """A BNO055's register block as the firmware reads it (firmware/lib/Compass):
    EUL heading, roll, pitch (int16, 1/16 degree), then CALIB_STAT."""
    raw = int(round((heading_deg % 360.0) * 16)) % (360 * 16)
    calib = (calibration & 3) | ((calibration & 3) << 6)  # magnetometer and system alike
    return struct.pack("<hhhB", raw, 0, 0, calib)


def ping_distance(depth_m: float, ping_number: int, confidence: int = 95) -> bytes:
    """A Ping `distance` (1212) reply: distance mm, confidence %, transmit duration, ping number, scan start/length, gain."""
    payload = struct.pack("<IHHIIII", int(round(depth_m * 1000)), confidence, 50, ping_number & 0xFFFFFFFF, 0, 10000, 0)
    frame = b"BR" + struct.pack("<HHBB", len(payload), 1212, 0, 0) + payload
    return frame + struct.pack("<H", sum(frame) & 0xFFFF)


def is_ping_request(data: bytes) -> bool:
    """Whether bytes the firmware sent its echosounder are a general_request (id 6), the only
    message a Ping answers with a reading (set_speed_of_sound, 1002, gets no reply)."""
    return len(data) >= 6 and data[:2] == b"BR" and struct.unpack("<H", data[4:6])[0] == 6


def ping_distance_simple(depth_m: float, confidence: int = 95) -> bytes:
    payload = struct.pack("<IB", int(round(depth_m * 1000)), confidence)
    frame = b"BR" + struct.pack("<HHBB", len(payload), 1211, 0, 0) + payload
    return frame + struct.pack("<H", sum(frame) & 0xFFFF)


class SerialPort:
    """The companion's end of the link: a raw, non-blocking tty file descriptor."""

    def __init__(self, path: str | Path):
        self.fd = os.open(str(path), os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        tty.setraw(self.fd)
        attrs = termios.tcgetattr(self.fd)
        attrs[3] &= ~termios.ECHO
        termios.tcsetattr(self.fd, termios.TCSANOW, attrs)

    def write(self, data: bytes) -> None:
        os.write(self.fd, data)

    def read(self) -> bytes:
        chunks = []
        while True:
            try:
                b = os.read(self.fd, 4096)
            except BlockingIOError:
                break
            if not b:
                break
            chunks.append(b)
        return b"".join(chunks)

    def close(self) -> None:
        os.close(self.fd)


class RelayPorts:
    """The two ends of a relay on the companion link: the firmware SITL's pty
    (opened as a serial port) and a new pty for the companion, its slave
    symlinked at `link_path` and held open so the companion can close and
    reopen its end, as with a USB serial adapter."""

    def __init__(self, firmware_port: str | Path, link_path: str | Path):
        self.fw = os.open(str(firmware_port), os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        tty.setraw(self.fw)
        self.master, self._slave = pty.openpty()
        tty.setraw(self._slave)
        os.set_blocking(self.master, False)
        self.link_path = Path(link_path)
        if self.link_path.exists() or self.link_path.is_symlink():
            self.link_path.unlink()
        self.link_path.symlink_to(os.ttyname(self._slave))

    def close(self) -> None:
        for fd in (self.fw, self.master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass
        if self.link_path.is_symlink():
            self.link_path.unlink()


class Sitl:
    def __init__(self, workdir: Path, signing_key_hex: str | None = None, extra_args: list[str] | None = None, lockstep: bool = True):
        if not SITL_BINARY.exists():
            raise FileNotFoundError(f"{SITL_BINARY} not built: run `make firmware`")
        self.workdir = Path(workdir)
        self.link_path = self.workdir / "companion.pty"
        self.lockstep = lockstep
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        probe.bind(("127.0.0.1", 0))
        self.world_port = probe.getsockname()[1]
        probe.close()
        args = [str(SITL_BINARY), "--pty-link", str(self.link_path), "--world-port", str(self.world_port), "--params", str(self.workdir / "params.txt")]
        if lockstep:
            args.append("--lockstep")
        if signing_key_hex:
            key = self.workdir / "signing.key"
            key.write_text(signing_key_hex + "\n")
            args += ["--signing-key", str(key)]
        self.proc = subprocess.Popen(args + (extra_args or []), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.banner = []
        for _ in range(4):
            line = self.proc.stdout.readline()
            self.banner.append(line.strip())
            if line.startswith("world port") and not signing_key_hex:
                break
            if line.startswith("signing"):
                break
        if self.proc.poll() is not None:
            raise RuntimeError(f"asv_sitl exited: {self.banner}")
        self.time_us = 1
        self.pwm = (1500, 1500)
        self.pwm_log: list[tuple[int, int, int]] = []  # (time_us, left, right)
        self.sbes_requests = 0
        self.sbes_depth_m: float | None = 2.0  # answer ping requests with this depth (None: silent)
        self.pings = 0  # the simulated sounder's ping_number
        self.gnss_sentences: list[bytes] = []  # sent every 200 ms of firmware time (None-free list)
        self._next_gnss_us = 0

    # -- world ---------------------------------------------------------------------
    def _send(self, kind: bytes, payload: bytes) -> None:
        self.sock.sendto(kind + payload, ("127.0.0.1", self.world_port))

    def send_gnss(self, data: bytes) -> None:
        self._send(b"G", data)

    def send_sbes(self, data: bytes) -> None:
        self._send(b"S", data)

    def send_compass(self, heading_deg: float, calibration: int = 3) -> None:
        self._send(b"C", compass_registers(heading_deg, calibration))

    def _handle(self, data: bytes) -> int | None:
        kind = data[:1]
        if kind == b"P":
            t, left, right = struct.unpack("<QHH", data[1:13])
            self.pwm = (left, right)
            self.pwm_log.append((t, left, right))
        elif kind == b"Q" and is_ping_request(data[1:]):
            self.sbes_requests += 1
            if self.sbes_depth_m is not None:
                self.pings += 1
                self.send_sbes(ping_distance(self.sbes_depth_m, self.pings))
        elif kind == b"A":
            return struct.unpack("<Q", data[1:9])[0]
        return None

    def advance(self, seconds: float, step_us: int = 1000) -> None:
        """Run the firmware for `seconds` of its time, in lockstep steps."""
        end = self.time_us + int(round(seconds * 1e6))
        while self.time_us < end:
            self.time_us += step_us
            if self.gnss_sentences and self.time_us >= self._next_gnss_us:
                for s in self.gnss_sentences:
                    self.send_gnss(s)
                self._next_gnss_us = self.time_us + 200_000
            self._send(b"T", struct.pack("<Q", self.time_us))
            while True:
                r, _, _ = select.select([self.sock], [], [], 2.0)
                if not r:
                    raise TimeoutError(f"asv_sitl did not answer at t={self.time_us} us (exit code {self.proc.poll()})")
                acked = self._handle(self.sock.recv(4096))
                if acked is not None and acked >= self.time_us:
                    break

    def open_companion(self) -> SerialPort:
        return SerialPort(self.link_path)

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
        self.sock.close()

    def __enter__(self) -> "Sitl":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def gnss_sentences(lat: float, lon: float, speed_mps: float = 0.0, course_deg: float = 0.0, fix: bool = True) -> list[bytes]:
    """GGA + RMC for a position (degrees), as a receiver sends them each epoch:
    minutes with five decimals (about 2 cm), as a u-blox M8/M9 does by default.
    (Four, as some receivers send, is a 19 cm grid: enough to move the belief's
    gradient extrapolation, whose slope spans one step's ~0.2 m of travel.)"""
    def dm(v: float, deg_digits: int) -> str:
        a = abs(v)
        d = int(a)
        m = round((a - d) * 60, 5)
        if m >= 60:  # rounded up to the next degree
            d, m = d + 1, 0.0
        return f"{d:0{deg_digits}d}{m:08.5f}"

    ns, ew = ("N" if lat >= 0 else "S"), ("E" if lon >= 0 else "W")
    if not fix:
        return [nmea("GPGGA,120000,,,,,0,00,99.9,,M,,M,,"), nmea("GPRMC,120000,V,,,,,,,010125,,")]
    knots = speed_mps / 0.514444
    return [
        nmea(f"GPGGA,120000,{dm(lat, 2)},{ns},{dm(lon, 3)},{ew},1,10,0.8,100.0,M,47.0,M,,"),
        nmea(f"GPRMC,120000,A,{dm(lat, 2)},{ns},{dm(lon, 3)},{ew},{knots:.3f},{course_deg % 360:.2f},010125,,"),
    ]


class RealtimeWorld:
    """A world for a real-time SITL: answers ping requests with `depth_m` and
    sends GNSS at 5 Hz for the position the test sets (`lat`, `lon`, ...), and
    compass readings at 50 Hz when `compass_deg` is set."""

    def __init__(self, sitl: Sitl, lat: float, lon: float, depth_m: float = 1.5):
        self.sitl = sitl
        self.lat, self.lon = lat, lon
        self.speed_mps, self.course_deg = 0.0, 0.0
        self.fix = True
        self.depth_m: float | None = depth_m
        self.pings = 0  # the simulated sounder's ping_number
        self.compass_deg: float | None = None  # None: no compass
        self.compass_calibration = 3
        self.pwm = (1500, 1500)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        s = self.sitl
        next_gnss = next_compass = 0.0
        while not self._stop.is_set():
            r, _, _ = select.select([s.sock], [], [], 0.01)
            if r:
                data = s.sock.recv(4096)
                if data[:1] == b"Q" and self.depth_m is not None and is_ping_request(data[1:]):
                    self.pings += 1
                    s.send_sbes(ping_distance(self.depth_m, self.pings))
                elif data[:1] == b"P":
                    _, left, right = struct.unpack("<QHH", data[1:13])
                    self.pwm = (left, right)
            now = time.monotonic()
            if self.compass_deg is not None and now >= next_compass:
                next_compass = now + 0.02
                s.send_compass(self.compass_deg, self.compass_calibration)
            if now >= next_gnss:
                next_gnss = now + 0.2
                for sentence in gnss_sentences(self.lat, self.lon, self.speed_mps, self.course_deg, self.fix):
                    s.send_gnss(sentence)

    def move_to_xy(self, frame, x: float, y: float) -> None:
        lat, lon = frame.to_latlon(x, y)
        self.lat, self.lon = float(lat), float(lon)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(2)
