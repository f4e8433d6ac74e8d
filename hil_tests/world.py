"""The simulated boat and lake for hardware-in-the-loop runs (real time).

The firmware SITL's PWM drives the same 3-DOF dynamics and thrusters as
training (``training.sim.dynamics``); the world plays the sensors into the SITL:
NMEA GGA + RMC at 5 Hz from the boat's position and velocity over ground,
and a Ping ``distance_simple`` answer to each ping request, read on the same
``.npz`` map with the echosounder's noise. Faults are switches the scenario
flips (``gnss_fix``, ``sbes_on``).
"""

from __future__ import annotations

import math
import select
import struct
import threading
import time

import numpy as np

from companion.geo import LocalFrame
from sitl import Sitl, bow_heading_deg, gnss_sentences, is_ping_request, ping_distance
from training.sim.dynamics import BoatParams, BoatState, substep, thrust_newtons
from training.sim.mapset import MapSet
from training.sim.mixer import MixerConfig, pwm_to_thrust


class HilWorld:
    def __init__(self, sitl: Sitl, maps: MapSet, map_index: int, frame: LocalFrame, start_xy, heading_rad: float, sbes_noise_m: float = 0.02, seed: int = 0):
        self.sitl = sitl
        self.maps = maps
        self.map_index = np.array([map_index])
        self.frame = frame
        self.params = BoatParams()
        self.mixer = MixerConfig()
        self.state = BoatState(1)
        self.state.x[0], self.state.y[0] = start_xy
        self.state.psi[0] = heading_rad
        self.rng = np.random.default_rng(seed)
        self.pings = 0  # the simulated sounder's ping_number
        self.sbes_noise_m = sbes_noise_m
        self.gnss_fix = True
        self.compass_on = True
        self.compass_noise_deg = 2.0
        self.sbes_on = True
        self.pwm = (1500, 1500)
        self.track: list[tuple[float, float, float]] = []  # (t, x, y)
        self.min_depth = math.inf
        self.max_depth = -math.inf
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def depth_here(self) -> float:
        return float(self.maps.depth_at(self.map_index, self.state.xy())[0])

    def _run(self) -> None:
        s = self.sitl
        dt = 0.01
        t0 = time.monotonic()
        next_step = t0
        next_gnss = next_compass = t0
        prev_xy = self.state.xy()[0].copy()
        while not self._stop.is_set():
            r, _, _ = select.select([s.sock], [], [], max(0.0, next_step - time.monotonic()))
            if r:
                data = s.sock.recv(4096)
                if data[:1] == b"P":
                    _, left, right = struct.unpack("<QHH", data[1:13])
                    self.pwm = (left, right)
                elif data[:1] == b"Q" and self.sbes_on and is_ping_request(data[1:]):
                    z = self.depth_here() + self.rng.normal(0.0, self.sbes_noise_m)
                    self.pings += 1
                    s.send_sbes(ping_distance(max(z, 0.0), self.pings))
                continue
            now = time.monotonic()
            if now < next_step:
                continue
            next_step += dt
            with self._lock:
                fl, fr = pwm_to_thrust(np.array(self.pwm), self.mixer)
                substep(self.state, thrust_newtons(np.array([fl]), self.params), thrust_newtons(np.array([fr]), self.params), dt, self.params)
                xy = self.state.xy()[0]
                d = self.depth_here()
                self.min_depth, self.max_depth = min(self.min_depth, d), max(self.max_depth, d)
                self.track.append((now - t0, float(xy[0]), float(xy[1])))
            if self.compass_on and now >= next_compass:
                next_compass = now + 0.02  # the sensor's fusion output, faster than the firmware reads it
                s.send_compass(bow_heading_deg(float(self.state.psi[0])) + self.rng.normal(0.0, self.compass_noise_deg))
            if now >= next_gnss:
                v = (xy - prev_xy) / max(now - next_gnss + 0.2, 1e-3)
                prev_xy = xy.copy()
                next_gnss = now + 0.2
                lat, lon = self.frame.to_latlon(xy[0], xy[1])
                speed = float(np.hypot(*v))
                course = (90.0 - math.degrees(math.atan2(v[1], v[0]))) % 360.0
                for sentence in gnss_sentences(float(lat), float(lon), speed, course, self.gnss_fix):
                    s.send_gnss(sentence)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(2)
