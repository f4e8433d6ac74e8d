"""``companion run``: the mission loop, driven by the firmware's samples.

Wait for the firmware's heartbeat, check its loop rate against the policy's,
arm, then for every ASV_SAMPLE: to the local frame, fold a fresh depth reading
into the belief at the position the reading was taken (interpolated between
GNSS fixes by firmware time), build the observation with the training code,
run the ONNX policy, and send ASV_COMMAND naming the sample. The supervisor
stops the boat (neutral, disarm) with a reason; Ctrl-C stops the boat first.
"""

from __future__ import annotations

import math
import select
import sys
import time
from collections import deque

import numpy as np

from .link import Link, LinkLost, open_transport
from .mission import Mission
from .pilot import Pilot, PilotInputs
from .priormap import load_prior_map
from .policy import OnnxPolicy
from .runlog import RunLog, plot_report
from .supervisor import Stop, Supervisor

FIRMWARE_SYSID = 1


class MissionAbort(RuntimeError):
    pass


class MissionRun:
    def __init__(self, mission: Mission):
        self.m = mission
        prior = None
        if mission.prior_map is not None:
            p = load_prior_map(mission.prior_map)  # checked by load_mission already
            prior, prior_conf = (p.depth, p.resolution_m), p.confidence
        else:
            prior_conf = None
        self.pilot = Pilot(OnnxPolicy(mission.policy), mission.belief, mission.area_m, mission.depth_limit_m, mission.target_xy, prior, mission.escape, mission.route, prior_conf)
        self.routing = False
        self.dt_s = self.pilot.dt_s
        self.obs_cfg = self.pilot.obs_cfg
        self.log = RunLog(mission.log_dir, self.obs_cfg.feature_names, self.obs_cfg.n_frames)
        save_settings(self.log.dir, mission)
        forward = open_transport(mission.gcs_forward) if mission.gcs_forward else None
        self.supervisor = Supervisor(mission)
        self.link = self._connect(forward)
        self.fixes: deque = deque(maxlen=8)  # (fix_time_us, x, y)
        self.samples = 0
        self.compute_ms: list[float] = []
        self.fw_latency_ms: list[float] = []
        self.path_m = 0.0
        self.last_xy: tuple[float, float] | None = None
        self.started = time.monotonic()
        self.last_heartbeat_sent = 0.0
        self.heartbeat_fw_us: int | None = None  # firmware time of the last heartbeat sent from a sample
        self.first_sample_us: int | None = None
        self.mission_time_s = 0.0  # on the firmware's clock
        self.last_sample_wall = time.monotonic()
        self.last_seq = 0
        self.statustexts: list[str] = []
        self._backlog: list = []  # messages that came in the same read as the one _wait_for was after

    # ---------------------------------------------------------------- link
    def _connect(self, forward) -> Link:
        deadline = time.monotonic() + self.m.timeouts.connect_s
        while True:
            try:
                return Link(self.m.link, self.log.tlog, self.m.signing_key, forward)
            except LinkLost as e:
                if time.monotonic() > deadline:
                    raise MissionAbort(f"cannot open the link: {e}") from e
                time.sleep(0.5)

    def _pump(self, timeout_s: float) -> list:
        """Messages that arrive within `timeout_s` (heartbeats go out meanwhile)."""
        if self._backlog:
            msgs, self._backlog = self._backlog, []
            return msgs
        now = time.monotonic()
        if now - self.last_heartbeat_sent >= 0.5:
            self.link.heartbeat()
            self.last_heartbeat_sent = now
        try:
            r, _, _ = select.select([self.link.fileno()], [], [], timeout_s)
        except (OSError, ValueError) as e:
            raise LinkLost(str(e)) from e
        msgs = self.link.receive() if r else []
        for msg in msgs:
            if msg.get_type() == "STATUSTEXT":
                self.statustexts.append(msg.text)
                self.log.event(f"firmware: {msg.text}")
        return msgs

    def _wait_for(self, kind: str, timeout_s: float, accept=lambda m: True):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            msgs = self._pump(0.05)
            for i, msg in enumerate(msgs):
                if msg.get_type() == kind and msg.get_srcSystem() == FIRMWARE_SYSID and accept(msg):
                    self._backlog = msgs[i + 1 :]  # e.g. the first armed sample, read with the arming's ACK: the loop's first
                    return msg
        return None

    def _ask(self, send, kind: str, accept, tries: int = 3, wait_s: float = 1.0):
        """Send, wait for the answer; again, up to `tries` times."""
        for _ in range(tries):
            send()
            got = self._wait_for(kind, wait_s, accept)
            if got is not None:
                return got
        return None

    # -------------------------------------------------------------- phases
    def handshake(self) -> None:
        if self._wait_for("HEARTBEAT", self.m.timeouts.connect_s) is None:
            raise MissionAbort(f"no firmware heartbeat on {self.m.link.url} within {self.m.timeouts.connect_s:g} s")
        self.log.event("firmware heartbeat")
        want_hz = round(1.0 / self.dt_s, 3)
        is_loop_hz = lambda m: m.param_id == "LOOP_HZ"  # noqa: E731
        # Asked again (once a second, 3 tries) as the arming is: on a noisy line a request or its answer can be lost.
        p = self._ask(lambda: self.link.param_request("LOOP_HZ"), "PARAM_VALUE", is_loop_hz)
        if p is None:
            raise MissionAbort("the firmware does not answer PARAM_REQUEST_READ LOOP_HZ")
        if abs(p.param_value - want_hz) > 1e-3:
            self.log.event(f"LOOP_HZ {p.param_value:g} -> {want_hz:g} (the policy's control rate)")
            p = self._ask(lambda: self.link.param_set("LOOP_HZ", want_hz), "PARAM_VALUE", lambda m: is_loop_hz(m) and abs(m.param_value - want_hz) <= 1e-3)
            if p is None:
                raise MissionAbort(f"the firmware refused LOOP_HZ = {want_hz:g} (the policy was trained at {want_hz:g} Hz)")
        deadline = time.monotonic() + self.m.timeouts.connect_s
        while time.monotonic() < deadline:
            self.link.arm(True)
            ack = self._wait_for("COMMAND_ACK", 1.0, lambda m: m.command == 400)
            if ack is not None and ack.result == 0:
                self.log.event("armed")
                return
        why = "; ".join(t for t in self.statustexts[-4:] if t.startswith("Arming denied")) or "no answer"
        raise MissionAbort(f"arming refused: {why}")

    def loop(self) -> Stop:
        m = self.m
        # Silence counts from here: the handshake may take longer than sample_s (a slow start-up),
        # and the first sample can still be on its way.
        self.last_sample_wall = time.monotonic()
        while True:
            if time.monotonic() - self.started > 2.0 * m.timeouts.mission_s:  # the firmware's clock counts (on_sample); this is a backstop
                return Stop("stopped", f"mission timeout ({m.timeouts.mission_s:g} s; twice that on the wall clock)")
            try:
                msgs = self._pump(0.05)
            except LinkLost as e:
                stop = self._link_lost(str(e))
                if stop:
                    return stop
                continue
            for msg in msgs:
                if msg.get_type() == "ASV_SAMPLE" and msg.get_srcSystem() == FIRMWARE_SYSID:
                    if msg.seq <= self.last_seq and self.last_seq - msg.seq < 1000:
                        continue  # a stale sample (e.g. buffered across a reconnect)
                    try:
                        stop = self.on_sample(msg)
                    except LinkLost as e:  # a command or heartbeat that could not be written (e.g. a write timeout)
                        stop = self._link_lost(str(e))
                    if stop:
                        return stop
            if time.monotonic() - self.last_sample_wall > m.timeouts.sample_s:
                stop = self._link_lost(f"no sample for {m.timeouts.sample_s:g} s")
                if stop:
                    return stop

    def _link_lost(self, why: str) -> Stop | None:
        self.log.event(f"link lost: {why}")
        if self.m.on_link_loss == "stop":
            return Stop("aborted", f"link lost ({why})")
        deadline = time.monotonic() + self.m.timeouts.connect_s
        while time.monotonic() < deadline:
            try:
                self.link.reopen()
                if self._wait_for("ASV_SAMPLE", 2.0) is not None:
                    self.log.event("link back; resuming")
                    self.last_sample_wall = time.monotonic()
                    # The firmware latched the heartbeat failsafe (and disarms after FS_DISARM_MS): a
                    # heartbeat first, then the arming, which while armed is the explicit resume.
                    self.link.heartbeat()
                    self.link.arm(True)
                    self.log.event("resume asked (arming again): the firmware latches a lost heartbeat")
                    return None
            except LinkLost:
                time.sleep(0.5)
        return Stop("aborted", f"link lost ({why}) and not back within {self.m.timeouts.connect_s:g} s")

    def on_sample(self, s) -> Stop | None:
        t0 = time.perf_counter()
        self.last_sample_wall = time.monotonic()
        self.last_seq = s.seq
        m = self.m
        # Heartbeats follow the firmware's clock too: at least one per 0.5 s of its
        # time (its failsafe counts 1.5 s on that clock), which in a lockstep
        # simulation runs faster than the wall clock the pump's heartbeats keep.
        if self.heartbeat_fw_us is None or abs(s.time_us - self.heartbeat_fw_us) >= 500_000:
            self.link.heartbeat()
            self.heartbeat_fw_us = int(s.time_us)
            self.last_heartbeat_sent = time.monotonic()
        if self.first_sample_us is None or s.time_us < self.first_sample_us:
            self.first_sample_us = int(s.time_us)  # first sample (or the firmware rebooted)
        self.mission_time_s = (s.time_us - self.first_sample_us) / 1e6
        x, y = (float(v) for v in m.frame.to_xy(s.lat * 1e-7, s.lon * 1e-7))
        if s.fix_type >= 2 and (not self.fixes or self.fixes[-1][0] != s.fix_time_us):
            self.fixes.append((int(s.fix_time_us), x, y))
        reading = None
        reading_xy = (float("nan"), float("nan"))
        if s.depth_fresh and math.isfinite(s.depth_m):
            reading_xy = self._position_at(int(s.depth_time_us))
            reading = (reading_xy[0], reading_xy[1], float(s.depth_m))
        if self.last_xy is not None and s.fix_type >= 2:
            self.path_m += math.hypot(x - self.last_xy[0], y - self.last_xy[1])
        if s.fix_type >= 2:
            self.last_xy = (x, y)
        inputs = PilotInputs.from_sample(s, (x, y), reading, m.heading_source)
        compass = inputs.compass_deg
        step = self.pilot.step_on(inputs)
        obs = step.obs
        if step.routing != self.routing:
            self.routing = step.routing
            wp = step.waypoint_xy
            self.log.event(
                f"route: the way to the target bends around what the prior map shows: the policy is shown waypoints along it (first at {wp[0]:.1f}, {wp[1]:.1f} m)"
                if step.routing
                else "route: the way ahead is straight: the policy is shown the target"
            )
        if step.escape_started:
            e = m.escape
            self.log.event(f"no {e.move_m:g} m of progress in {e.stuck_s:g} s: the policy is shown the target turned {e.angle_deg:g} deg for {e.escape_s:g} s")
        stop = self.supervisor.check_sample(s, (x, y), obs, compass)
        if stop is None and self.mission_time_s > m.timeouts.mission_s:
            stop = Stop("stopped", f"mission timeout ({m.timeouts.mission_s:g} s)")
        action = np.zeros(2)
        unsent: LinkLost | None = None
        if stop is None:
            action = step.action
            try:
                self.link.command(s.seq, action[0], action[1])
            except LinkLost as e:
                # The pilot has taken this sample in (its belief and frames moved on), so the
                # sample is logged all the same, or a replay of the log would fly another
                # boat. Whether the bytes went out is unknown (a write that outlives its
                # timeout, e.g. the process paused inside it, may still have delivered
                # them); the firmware goes neutral on the lost link, so the sample counts as
                # neutral: logged with no command, and neutral as the next previous action.
                unsent, action = e, np.zeros(2)
                self.log.event(f"command for sample {s.seq} not sent ({e}): logged as neutral")
            self.pilot.commit(action)
        compute_ms = (time.perf_counter() - t0) * 1e3
        self.compute_ms.append(compute_ms)
        if s.command_latency_us:
            self.fw_latency_ms.append(s.command_latency_us / 1e3)
        self.samples += 1
        self.log.sample(
            {
                "wall_time": f"{time.time():.3f}",
                "time_us": s.time_us,
                "seq": s.seq,
                "lat": s.lat,
                "lon": s.lon,
                "x_m": f"{x:.6f}",
                "y_m": f"{y:.6f}",
                "heading_rad": repr(step.heading_rad),
                "heading_source": step.heading_source,
                "speed_mps": repr(float(s.speed_mps)),
                **inputs.row(),
                "fix_type": s.fix_type,
                "fix_time_us": s.fix_time_us,
                "depth_m": repr(float(s.depth_m)),
                "depth_fresh": s.depth_fresh,
                "reading_x_m": repr(float(reading_xy[0])),
                "reading_y_m": repr(float(reading_xy[1])),
                "failsafe": s.failsafe,
                "action_u": repr(float(action[0])),
                "action_w": repr(float(action[1])),
                "escaping": int(step.escaping),
                "routing": int(step.routing),
                "waypoint_x_m": repr(step.waypoint_xy[0]) if step.waypoint_xy else "nan",
                "waypoint_y_m": repr(step.waypoint_xy[1]) if step.waypoint_xy else "nan",
                "compute_ms": f"{compute_ms:.3f}",
                "fw_command_latency_ms": f"{s.command_latency_us / 1e3:.2f}",
            },
            obs,
        )
        if unsent is not None:
            raise unsent
        return stop

    def _position_at(self, t_us: int) -> tuple[float, float]:
        """Where the boat was at firmware time t_us (between the two fixes around it)."""
        if not self.fixes:
            return (float("nan"), float("nan"))
        before = [f for f in self.fixes if f[0] <= t_us]
        after = [f for f in self.fixes if f[0] > t_us]
        if before and after:
            (t0, x0, y0), (t1, x1, y1) = before[-1], after[0]
            a = (t_us - t0) / (t1 - t0)
            return (x0 + a * (x1 - x0), y0 + a * (y1 - y0))
        f = before[-1] if before else after[0]
        return (f[1], f[2])

    def stop_boat(self) -> None:
        """Neutral, then disarm; best effort over a link that may be gone."""
        try:
            for _ in range(3):
                self.link.command(self.last_seq, 0.0, 0.0)
                self.link.arm(False)
                if self._wait_for("COMMAND_ACK", 0.5, lambda m: m.command == 400) is not None:
                    self.log.event("disarmed")
                    return
        except (LinkLost, OSError):
            pass
        self.log.event("could not confirm the disarm (link down): the firmware's command timeout stops the thrusters")

    def summary(self, stop: Stop) -> dict:
        def pct(v, q):
            return round(float(np.percentile(v, q)), 3) if v else None

        return {
            "outcome": stop.outcome,
            "reason": stop.reason,
            "duration_s": round(time.monotonic() - self.started, 2),
            "mission_time_s": round(self.mission_time_s, 2),
            "samples": self.samples,
            "path_length_m": round(self.path_m, 2),
            "depth_breaks": int(stop.reason.startswith("depth")),
            "compute_ms": {"p50": pct(self.compute_ms, 50), "p95": pct(self.compute_ms, 95), "p99": pct(self.compute_ms, 99)},
            "sample_to_command_latency_ms": {"p50": pct(self.fw_latency_ms, 50), "p95": pct(self.fw_latency_ms, 95), "p99": pct(self.fw_latency_ms, 99)},
            "bad_frames": self.link.bad_frames,
            "run_dir": str(self.log.dir),
            "mission": str(self.m.path),
            "policy": str(self.m.policy),
        }


def save_settings(run_dir, m: Mission) -> None:
    """What replay and survey need, resolved: the run directory stands alone."""
    import dataclasses
    import json
    import shutil

    shutil.copy(m.path, run_dir / "mission.yaml")
    shutil.copy(m.policy, run_dir / "policy.onnx")
    settings = {
        "origin": {"lat": m.frame.origin_lat, "lon": m.frame.origin_lon},
        "target_xy": list(m.target_xy),
        "area_m": list(m.area_m),
        "depth_limit_m": m.depth_limit_m,
        "shallow_limit_m": m.shallow_limit_m,
        "belief": dataclasses.asdict(m.belief),
        "escape": dataclasses.asdict(m.escape),
        "route": dataclasses.asdict(m.route),
        "prior_map": None,
    }
    if m.prior_map is not None:
        shutil.copy(m.prior_map, run_dir / "prior_map.npz")
        settings["prior_map"] = "prior_map.npz"
    (run_dir / "settings.json").write_text(json.dumps(settings, indent=2) + "\n")


def run_mission(mission: Mission) -> dict:
    run = None
    stop = Stop("aborted", "not started")
    try:
        run = MissionRun(mission)
        run.handshake()
        stop = run.loop()
    except KeyboardInterrupt:
        stop = Stop("aborted", "interrupted (Ctrl-C)")
    except MissionAbort as e:
        stop = Stop("aborted", str(e))
    except Exception as e:  # a fault of this program: the boat is stopped and the run directory still gets its summary
        import traceback

        stop = Stop("aborted", f"internal error: {type(e).__name__}: {e}")
        crash = traceback.format_exc()
        print(crash, file=sys.stderr)
        if run is not None:
            run.log.event("internal error:\n" + crash)
    finally:
        if run is not None:
            try:
                run.stop_boat()
            except KeyboardInterrupt:
                pass
    if run is None:
        return {"outcome": stop.outcome, "reason": stop.reason, "run_dir": None}
    summary = run.summary(stop)
    run.log.event(f"end: {stop.outcome}: {stop.reason}")
    run.log.close(summary)
    belief = run.pilot.belief
    report = plot_report(run.log.dir, belief.mean[0] if belief is not None else None, mission.belief.cell_size_m, mission.target_xy, mission.depth_limit_m, mission.shallow_limit_m)
    if report:
        summary["report"] = str(report)
    run.link.close()
    return summary
