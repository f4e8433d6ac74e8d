"""Fault injection on the serial link: a relay between the companion's own
pseudo-terminal and the firmware SITL's, adding latency and jitter to every
chunk of bytes (both directions), and dropping or corrupting bytes.

    relay = LinkFaults(sitl.link_path, tmp_path / "faulty.pty", latency_s=0.05, jitter_s=0.03)
    ... the companion opens tmp_path / "faulty.pty" ...
    relay.close()
"""

from __future__ import annotations

import heapq
import os
import random
import select
import threading
import time
from pathlib import Path

from sitl import RelayPorts


class LinkFaults:
    def __init__(self, firmware_port: Path, link_path: Path, latency_s: float = 0.0, jitter_s: float = 0.0, drop: float = 0.0, corrupt: float = 0.0, seed: int = 0):
        self.latency_s, self.jitter_s, self.drop, self.corrupt = latency_s, jitter_s, drop, corrupt
        # Faults draw from their own stream, one draw per byte, so which bytes are hit depends only on
        # how many bytes have passed, never on how the OS chunked them or on the delay draws.
        self.fault_rng = random.Random(seed)
        self.delay_rng = random.Random(seed + 1)
        self.bytes_relayed = 0
        self.ports = RelayPorts(firmware_port, link_path)
        self.fw, self.master, self.link_path = self.ports.fw, self.ports.master, self.ports.link_path
        self.bytes_dropped = 0
        self.bytes_corrupted = 0
        self._queue: list = []  # (due, order, fd, data)
        self._order = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _faulty(self, data: bytes) -> bytes:
        out = bytearray()
        for b in data:
            self.bytes_relayed += 1
            if self.fault_rng.random() < self.drop:
                self.bytes_dropped += 1
                continue
            if self.fault_rng.random() < self.corrupt:
                b ^= 1 << self.fault_rng.randrange(8)
                self.bytes_corrupted += 1
            out.append(b)
        return bytes(out)

    def _delay(self) -> float:
        return max(0.0, self.latency_s + self.delay_rng.uniform(-self.jitter_s, self.jitter_s))

    def _run(self) -> None:
        last_due = {self.fw: 0.0, self.master: 0.0}
        while not self._stop.is_set():
            timeout = 0.002
            if self._queue:
                timeout = max(0.0, min(timeout, self._queue[0][0] - time.monotonic()))
            r, _, _ = select.select([self.fw, self.master], [], [], timeout)
            for src in r:
                try:
                    data = os.read(src, 4096)
                except (BlockingIOError, OSError):
                    continue
                if not data:
                    continue
                dst = self.master if src == self.fw else self.fw
                # A serial line keeps byte order: a chunk is never delivered before the previous one.
                due = max(time.monotonic() + self._delay(), last_due[dst])
                last_due[dst] = due
                heapq.heappush(self._queue, (due, self._order, dst, self._faulty(data)))
                self._order += 1
            now = time.monotonic()
            while self._queue and self._queue[0][0] <= now:
                _, _, dst, data = heapq.heappop(self._queue)
                try:
                    os.write(dst, data)
                except OSError:
                    pass  # nobody on that end right now: a UART drops it too

    def close(self) -> None:
        self._stop.set()
        self._thread.join(2)
        self.ports.close()
