"""The simulated boat and lake on simulated time: the world owns the firmware
SITL's lockstep clock and the link between it and the real companion process.

The companion opens the world's pseudo-terminal (`link_path`); the world
relays bytes to and from the SITL's. Time advances in `step_us` steps as fast
as the machine allows, with one rule that makes the link delay exact: the
ASV_COMMAND answering sample k is handed to the firmware `latency_k` after
sample k was sent (drawn per sample as latency +/- jitter, in simulated
time, on the `step_us` grid; each step tells the SITL how many bytes the
world has written into its port, and it reads them all before it polls at
that time, so a command lands on its step however slowly the pty hands it
over), and if the companion has not written it by then, the world holds the
clock until it does. The companion's own compute time therefore never shows
on the firmware's clock; the injected latency does, exactly as in the training
simulator. Other frames (heartbeats, parameters, arming) pass at once, except
that, as on a serial line, none overtakes a command still waiting for its time.

A companion that stops answering (killed, stuck) is waited for
`command_wait_s` of wall time once (its first answer, which also warms up
its belief and policy, `first_command_wait_s`: a loaded machine can take
seconds); then the clock runs free and the firmware's own failsafes act. Before the companion's first command (start-up,
handshake, arming) the clock follows the wall clock, as on the boat.

How long that start-up takes depends on the machine (a loaded CI runner is
slower), so nothing of it may reach the mission: until the firmware's first
armed sample after the arming's COMMAND_ACK (the first sample the companion's
mission loop sees) the boat is held where it starts (as at a mooring: no
current, no drift), the echosounder answers every ping with the true depth
and the compass reads the heading plus its bias, without noise; at that
sample the world's random streams start afresh from the seed, and the
command answering it is waited for like every later one. A mission is then
the same on a quiet machine and a loaded one.

The boat is the training dynamics (`training.sim.dynamics`) driven by the PWM the
firmware outputs; GNSS (GGA + RMC: the position, plus `Faults.gnss_noise_m`
of error, and the true speed and course over ground) goes out at 5 Hz, a compass reading (heading + noise + bias) every 20 ms, and each ping
request is answered with the map's depth under the boat plus noise -- unless
a fault switch (`Faults`) says otherwise.
"""

from __future__ import annotations

import math
import os
import select
import struct
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from companion import dialect
from companion.geo import LocalFrame
from sitl import RelayPorts, Sitl, bow_heading_deg, gnss_sentences, is_ping_request, ping_distance
from training.sim.dynamics import BoatParams, BoatState, substep, thrust_newtons
from training.sim.mapset import MapSet
from training.sim.mixer import MixerConfig, pwm_to_thrust

@dataclass
class Faults:
    """What a scenario injects; any of it may change while the world runs."""

    latency_s: float = 0.0
    """Link delay from a sample to its command reaching the firmware (simulated time)."""
    jitter_s: float = 0.0
    """Per sample the delay is uniform in latency_s +/- jitter_s (never below 0)."""
    sbes_noise_m: float = 0.02
    sbes_dropout: float = 0.0
    """Probability that a ping request gets no answer."""
    sbes_on: bool = True
    gnss_fix: bool = True
    current_xy: tuple[float, float] = (0.0, 0.0)
    """Water current (m/s, map frame)."""
    thruster_gain: tuple[float, float] = (1.0, 1.0)
    """Each thruster's thrust relative to the model (asymmetric thrusters)."""
    compass_on: bool = True
    """The boat has a compass (a BNO055 block every 20 ms); False: none, or gone silent."""
    compass_noise_deg: float = 2.0
    """Per reading, Gaussian."""
    compass_bias_deg: float = 0.0
    """A constant error (calibration, declination set imprecisely)."""
    gnss_noise_m: float = 0.0
    """Per fix, a Gaussian error of each position coordinate (m), as the
    simulator's randomization.gnss_noise_m; speed and course stay true."""


class LockstepWorld:
    def __init__(
        self,
        sitl: Sitl,
        maps: MapSet,
        map_index: int,
        frame: LocalFrame,
        start_xy,
        heading_rad: float,
        link_path: Path,
        target_xy=None,
        goal_radius_m: float = 1.0,
        goal_slack_m: float = 0.3,
        faults: Faults | None = None,
        seed: int = 0,
        step_us: int = 2000,
        command_wait_s: float = 2.0,
        first_command_wait_s: float = 30.0,
    ):
        if not sitl.lockstep:
            raise ValueError("LockstepWorld needs Sitl(..., lockstep=True)")
        self.sitl = sitl
        self.maps = maps
        self.map_index = np.array([map_index])
        self.frame = frame
        self.faults = faults or Faults()
        self.params = BoatParams()
        self.mixer = MixerConfig()
        self.state = BoatState(1)
        self.state.x[0], self.state.y[0] = start_xy
        self.state.psi[0] = heading_rad
        self.target_xy = None if target_xy is None else np.asarray(target_xy, dtype=float)
        # The companion judges arrival by the GNSS fix, up to one 0.2 s epoch old.
        self.goal_radius_m = goal_radius_m + goal_slack_m
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.pings = 0  # the simulated sounder's ping_number
        self.latency_rng = np.random.default_rng([seed, 4])  # start-up; each stream starts afresh with the mission
        self.compass_rng = np.random.default_rng([seed, 1])  # its own stream: a compass changes no other draw
        self.gnss_rng = np.random.default_rng([seed, 5])  # the same for the GNSS position error
        self.armed_at: float | None = None  # firmware time (s) of the first armed sample after the arming's ACK
        self._armed_seq: int | None = None
        self._arm_acked = False
        self._down_seq = 0  # the last ASV_SAMPLE.seq read off the firmware's pty
        self.step_us = step_us
        self.command_wait_s = command_wait_s
        self.first_command_wait_s = first_command_wait_s
        self.pwm = (1500, 1500)
        self.pwm_log: list[tuple[float, int, int]] = []  # (firmware time s, left, right) on each change
        self.time_us = 1
        self.track: list[tuple[float, float, float]] = []  # (firmware time s, x, y) every 10 ms
        self.min_depth = math.inf
        self.max_depth = -math.inf
        # Ground truth, first event on the firmware's clock (s): None until it happens.
        self.reached_at: float | None = None
        self.unsafe_at: float | None = None
        self.first_command_at: float | None = None
        self.last_command_at: float | None = None  # when the firmware last accepted a command
        self.sample_seq = 0  # the last sample the firmware sent
        self.command_seq = 0  # the sample the firmware's last accepted command answered
        self.held_wall_s = 0.0  # wall time spent waiting for the companion
        self._fw_written = 0  # bytes written into the firmware's port (announced with each step)
        self.error: BaseException | None = None
        self._sample_due: dict[int, int] = {}  # sample seq -> time_us its command is due at the firmware
        self._last_due = 0
        self._uplink: list[tuple[int, bytes]] = []  # (deliver at time_us, frame) in order
        self._commands_seen = 0  # highest sample seq a command from the companion answered
        self._gave_up_at: int | None = None  # _commands_seen when the companion was last given up on
        mav = dialect.load()
        self._command_id = mav.MAVLINK_MSG_ID_ASV_COMMAND
        self._parser = mav.MAVLink(None)
        self._parser.robust_parsing = True
        self._down_parser = mav.MAVLink(None)
        self._down_parser.robust_parsing = True
        self.failsafe_log: list[tuple[float, int]] = []  # (firmware time s, ASV_SAMPLE failsafe bits) on each change
        self.statustexts: list[tuple[float, str]] = []
        # The link: the companion's pty (ours) <-> the SITL's.
        self._ports = RelayPorts(sitl.link_path, link_path)
        self._fw, self._master, self.link_path = self._ports.fw, self._ports.master, self._ports.link_path
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._guarded_run, daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ truth
    def depth_here(self) -> float:
        return float(self.maps.depth_at(self.map_index, self.state.xy())[0])

    def _judge(self, t_s: float, xy: np.ndarray) -> None:
        d = self.depth_here()
        self.min_depth, self.max_depth = min(self.min_depth, d), max(self.max_depth, d)
        if self.unsafe_at is not None or self.reached_at is not None:
            return
        w, h = self.maps.extent_m
        task = self.maps.task
        off = not (0 <= xy[0] < w and 0 <= xy[1] < h)
        if off or d > task.depth_limit_m or d < task.shore_depth_m:
            self.unsafe_at = t_s
        elif self.target_xy is not None and math.hypot(*(xy - self.target_xy)) <= self.goal_radius_m:
            self.reached_at = t_s

    @property
    def outcome(self) -> str:
        """The world's verdict: success, depth_break (or off the map), or running."""
        if self.reached_at is not None:
            return "success"
        if self.unsafe_at is not None:
            return "depth_break"
        return "running"

    @property
    def time_s(self) -> float:
        return self.time_us / 1e6

    # ------------------------------------------------------------------- link
    def _relay(self) -> None:
        """Downlink at once; uplink frames queued, commands until their due time."""
        try:
            down = os.read(self._fw, 65536)
        except (BlockingIOError, OSError):
            down = b""
        if down:
            for msg in self._down_parser.parse_buffer(down) or []:
                kind = msg.get_type()
                if kind == "ASV_SAMPLE":
                    seq = int(msg.seq)
                    self._down_seq = max(self._down_seq, seq)
                    if self.armed_at is None and self._arm_acked and not msg.failsafe & 1:  # NOT_ARMED clear
                        self._start_mission(seq, msg.time_us / 1e6)
                    if seq not in self._sample_due:
                        self._draw_due(seq, int(msg.time_us))  # before the companion can see the sample, let alone answer it
                    if not self.failsafe_log or self.failsafe_log[-1][1] != msg.failsafe:
                        self.failsafe_log.append((msg.time_us / 1e6, int(msg.failsafe)))
                elif kind == "COMMAND_ACK" and msg.command == 400 and msg.result == 0:
                    self._arm_acked = True  # (the firmware may send an armed sample before this ACK: the companion skips it)
                elif kind == "STATUSTEXT":
                    self.statustexts.append((self.time_s, msg.text))
            try:
                os.write(self._master, down)
            except OSError:
                pass  # nobody reading (companion gone) or the pty is full: a UART drops it too
        try:
            up = os.read(self._master, 65536)
        except (BlockingIOError, OSError):
            up = b""
        if up:
            for msg in self._parser.parse_buffer(up) or []:
                due = self.time_us
                if msg.get_msgId() == self._command_id:
                    seq = int(msg.sample_seq)
                    self._commands_seen = max(self._commands_seen, seq)
                    due = max(due, self._sample_due.get(seq, due))
                self._uplink.append((due, bytes(msg.get_msgbuf())))
        while self._uplink and self._uplink[0][0] <= self.time_us:
            try:
                self._fw_written += os.write(self._fw, self._uplink.pop(0)[1])
            except OSError:
                pass

    def _start_mission(self, seq: int, t_s: float) -> None:
        """The firmware's first armed sample: the start-up (however long it took
        on this machine) is over; every draw from here on is the mission's own."""
        self.armed_at, self._armed_seq = t_s, seq
        self.rng = np.random.default_rng([self.seed, 2])
        self.compass_rng = np.random.default_rng([self.seed, 3])
        self.latency_rng = np.random.default_rng([self.seed, 4])
        self.gnss_rng = np.random.default_rng([self.seed, 6])

    def _draw_due(self, seq: int, sample_us: int) -> None:
        """When sample `seq`'s command reaches the firmware: latency +/- jitter after
        the sample, never before the previous one's (a serial link keeps order).
        A stream of its own, so the k-th sample's delay is the same however the
        frames and the echosounder's pings interleave on this machine."""
        f = self.faults
        delay = max(0.0, f.latency_s + self.latency_rng.uniform(-1.0, 1.0) * f.jitter_s)
        self._last_due = max(sample_us + int(round(delay * 1e6)), self._last_due)
        self._sample_due[seq] = self._last_due
        for old in [q for q in self._sample_due if q < seq - 64]:
            del self._sample_due[old]

    # ------------------------------------------------------------------ clock
    def _tick(self, t_us: int) -> None:
        """Relay the link, then one lockstep poll of the firmware at t_us."""
        self._relay()
        s = self.sitl
        s._send(b"T", struct.pack("<QQ", t_us, self._fw_written))  # the firmware reads all of it before this step
        deadline = time.monotonic() + 5.0
        while True:
            r, _, _ = select.select([s.sock], [], [], max(0.0, deadline - time.monotonic()))
            if not r:
                raise TimeoutError(f"asv_sitl did not answer at t={t_us} us (exit code {s.proc.poll()})")
            data = s.sock.recv(4096)
            kind = data[:1]
            if kind == b"P":
                _, left, right = struct.unpack("<QHH", data[1:13])
                if (left, right) != self.pwm:
                    self.pwm_log.append((t_us / 1e6, left, right))
                self.pwm = (left, right)
            elif kind == b"Q" and is_ping_request(data[1:]):
                f = self.faults
                if f.sbes_on and self.armed_at is None:
                    self.pings += 1
                    s.send_sbes(ping_distance(max(self.depth_here(), 0.0), self.pings))  # start-up: the true depth, no draw
                elif f.sbes_on and self.rng.random() >= f.sbes_dropout:
                    z = self.depth_here() + self.rng.normal(0.0, f.sbes_noise_m)
                    self.pings += 1
                    s.send_sbes(ping_distance(max(z, 0.0), self.pings))
            elif kind == b"A":
                acked, sample_seq, command_seq = struct.unpack("<QII", data[1:17])
                if acked >= t_us:
                    break
        if sample_seq > self.sample_seq:
            # Its frame read now, at its own step (a pty hands bytes over a little later, later still
            # on a loaded machine): if it starts the mission, the mission's streams draw its delay.
            wait_until = time.monotonic() + 1.0
            self._relay()
            while self._down_seq < sample_seq and time.monotonic() < wait_until:
                select.select([self._fw], [], [], 0.01)
                self._relay()
            if sample_seq not in self._sample_due:  # its frame never came (a second of wall time): due from its step
                self._draw_due(sample_seq, t_us)
            self.sample_seq = sample_seq
        if command_seq > self.command_seq:
            if self.first_command_at is None:
                self.first_command_at = t_us / 1e6
            self.last_command_at = t_us / 1e6
            self.command_seq = command_seq

    def _hold_for_command(self) -> None:
        """Once a sample's command is due, wait for the companion to write it."""
        if self._armed_seq is None or self._commands_seen >= self.sample_seq:
            return
        seq = max((q for q, due in self._sample_due.items() if due <= self.time_us), default=0)
        if self.first_command_at is None and seq < self._armed_seq:
            return  # samples before arming go unanswered; the first armed one is waited for
        if self._commands_seen >= seq:
            return
        if self._gave_up_at is not None and self._commands_seen <= self._gave_up_at:
            return  # given up on: the clock runs free until the companion answers again
        t0 = time.monotonic()
        limit = self.command_wait_s if self.first_command_at is not None else max(self.command_wait_s, self.first_command_wait_s)
        while self._commands_seen < seq and not self._stop.is_set():
            if time.monotonic() - t0 > limit:
                self._gave_up_at = self._commands_seen
                break
            r, _, _ = select.select([self._fw, self._master], [], [], 0.005)
            if r:
                self._relay()  # the sample down to the companion, its command up into the queue
        self.held_wall_s += time.monotonic() - t0

    def _guarded_run(self) -> None:
        try:
            self._run()
        except BaseException as e:  # surfaced by wait_until()/close() in the caller's thread
            self.error = e

    def _run(self) -> None:
        s = self.sitl
        dyn_us, gnss_us, compass_us = 10_000, 200_000, 20_000
        next_dyn, next_gnss, next_compass = self.time_us, self.time_us, self.time_us
        wall0, sim0 = time.monotonic(), self.time_us
        prev_xy = self.state.xy()[0].copy()
        while not self._stop.is_set():
            if self.first_command_at is None:  # start-up follows the wall clock
                ahead = (self.time_us - sim0) / 1e6 - (time.monotonic() - wall0)
                if ahead > 0:
                    time.sleep(min(ahead, 0.01))
            else:
                wall0, sim0 = time.monotonic(), self.time_us
            self.time_us += self.step_us
            t = self.time_us
            if t >= next_dyn:
                next_dyn += dyn_us
                fl, fr = pwm_to_thrust(np.array(self.pwm), self.mixer)
                f = self.faults
                cur = np.array([f.current_xy], dtype=float)
                left = thrust_newtons(np.array([fl]), self.params, np.array([f.thruster_gain[0]]))
                right = thrust_newtons(np.array([fr]), self.params, np.array([f.thruster_gain[1]]))
                if self.armed_at is not None:  # held at the start until armed
                    substep(self.state, left, right, dyn_us / 1e6, self.params, cur)
                xy = self.state.xy()[0]
                self.track.append((t / 1e6, float(xy[0]), float(xy[1])))
                self._judge(t / 1e6, xy)
            if t >= next_compass:
                next_compass += compass_us
                f = self.faults
                if f.compass_on:
                    noise = 0.0 if self.armed_at is None else self.compass_rng.normal(0.0, f.compass_noise_deg)
                    s.send_compass(bow_heading_deg(float(self.state.psi[0])) + f.compass_bias_deg + noise)
            if t >= next_gnss:
                next_gnss += gnss_us
                xy = self.state.xy()[0]
                v = (xy - prev_xy) / (gnss_us / 1e6)  # velocity over ground over the last epoch
                prev_xy = xy.copy()
                f = self.faults
                err = self.gnss_rng.normal(0.0, f.gnss_noise_m, 2) if f.gnss_noise_m > 0 and self.armed_at is not None else np.zeros(2)
                lat, lon = self.frame.to_latlon(xy[0] + err[0], xy[1] + err[1])
                course = (90.0 - math.degrees(math.atan2(v[1], v[0]))) % 360.0
                for sentence in gnss_sentences(float(lat), float(lon), float(np.hypot(*v)), course, f.gnss_fix):
                    s.send_gnss(sentence)
            self._hold_for_command()  # a command due by now goes in before this step's poll, however late the companion wrote it
            self._tick(t)

    # ---------------------------------------------------------------- control
    def wait_until(self, predicate, timeout_s: float) -> bool:
        """Wait (wall time) until predicate(self) holds; False on timeout."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if self.error is not None:
                raise RuntimeError("the lockstep world stopped") from self.error
            if predicate(self):
                return True
            time.sleep(0.005)
        return False

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5)
        self._ports.close()
        if self.error is not None:
            raise RuntimeError("the lockstep world failed") from self.error
