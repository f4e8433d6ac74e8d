"""Look at the boat without running a mission.

    companion status --link serial:///dev/ttyUSB0:921600          one screen: link, GNSS, compass, echosounder, failsafes, parameters
    companion calibrate sbes --link ... [--seconds 60]            echosounder rate, jitter and confidence over a minute

Both listen to the firmware's ASV_SAMPLE stream (and ask for its parameters);
neither arms the boat or sends commands.
"""

from __future__ import annotations

import select
import time

import numpy as np

from .link import Link, LinkLost
from .mission import parse_link
from .supervisor import FAILSAFE_LATCH_SHIFT, FAILSAFE_NAMES

FIX_NAMES = {0: "no GPS", 1: "no fix", 2: "2D fix", 3: "3D fix", 4: "DGPS", 5: "RTK float", 6: "RTK fixed"}


class InspectError(RuntimeError):
    pass


def open_link(url: str, signing_key: bytes | None = None) -> Link:
    problems: list[str] = []
    spec = parse_link(url, "--link", problems)
    if problems:
        raise InspectError(problems[0])
    try:
        return Link(spec, signing_key=signing_key)
    except LinkLost as e:
        raise InspectError(str(e)) from e


def listen(link: Link, seconds: float, want_params: bool = False) -> dict:
    """Samples, heartbeats, parameters and status texts heard in `seconds`."""
    out = {"samples": [], "heartbeats": 0, "params": {}, "texts": [], "named": {}}
    deadline = time.monotonic() + seconds
    last_hb = 0.0
    asked = False
    while time.monotonic() < deadline:
        now = time.monotonic()
        if now - last_hb > 0.5:
            link.heartbeat()  # so the firmware counts us as its companion while we watch
            last_hb = now
        if want_params and not asked and out["heartbeats"]:
            link.send(link.mod.MAVLink_param_request_list_message(1, 1))
            asked = True
        r, _, _ = select.select([link.fileno()], [], [], 0.05)
        if not r:
            continue
        for m in link.receive():
            t = m.get_type()
            if t == "ASV_SAMPLE":
                out["samples"].append(m)
            elif t == "HEARTBEAT" and m.get_srcSystem() == 1:
                out["heartbeats"] += 1
            elif t == "PARAM_VALUE":
                out["params"][m.param_id] = m.param_value
            elif t == "STATUSTEXT":
                out["texts"].append(m.text)
            elif t == "NAMED_VALUE_INT" and m.get_srcSystem() == 1:
                out["named"][m.name] = m.value
    return out


def sbes_figures(samples: list) -> dict:
    """Rate, interval jitter and confidence of the echosounder, from the
    firmware's interval between its last two readings (the samples only carry
    the newest reading, so they cannot show a sounder faster than the loop)."""
    fresh = [s for s in samples if s.depth_fresh]
    conf = np.array([s.depth_confidence for s in fresh], dtype=np.float64)
    dt = np.array([s.depth_interval_us for s in fresh if s.depth_interval_us], dtype=np.float64) * 1e-6
    if len(dt) < 3:
        return {"fresh_readings": len(fresh), "rate_hz": None}
    return {
        "fresh_readings": len(fresh),
        "rate_hz": round(float(1.0 / dt.mean()), 2),
        "interval_ms": {"mean": round(float(dt.mean() * 1e3), 1), "std": round(float(dt.std() * 1e3), 1), "min": round(float(dt.min() * 1e3), 1), "max": round(float(dt.max() * 1e3), 1)},
        "samples_without_fresh_reading": int(sum(1 for s in samples if not s.depth_fresh)),
        "confidence_pct": {"mean": round(float(conf.mean()), 1), "min": int(conf.min())},
        "depth_m": {"last": round(float([s.depth_m for s in samples if s.depth_fresh][-1]), 3)},
    }


def compass_figures(samples: list) -> dict | None:
    """The compass as the samples show it: None without one (no reading, or a
    firmware without the compass fields)."""
    from .pilot import MIN_COMPASS_CALIBRATION, usable_compass

    read = [s for s in samples if getattr(s, "heading_time_us", 0)]
    if not read:
        return None
    last = read[-1]
    usable = [h for h in (usable_compass(s) for s in samples) if h is not None]
    out = {
        "heading_deg": None if not np.isfinite(last.heading_deg) else round(float(last.heading_deg), 1),
        "calibration": int(last.heading_calibration),
        "usable_samples": f"{len(usable)}/{len(samples)}",
    }
    if last.heading_calibration < MIN_COMPASS_CALIBRATION:
        out["advice"] = "magnetometer not calibrated: turn the boat slowly through a figure of eight, away from metal, until calibration reads 3"
    return out


def hear(url: str, seconds: float) -> dict:
    """Open the link, listen (parameters included), close."""
    link = open_link(url)
    try:
        return listen(link, seconds, want_params=True)
    finally:
        link.close()


def status(url: str, seconds: float = 3.0) -> dict:
    heard = hear(url, seconds)
    if not heard["heartbeats"] and not heard["samples"]:
        raise InspectError(f"the firmware does not answer on {url} (no heartbeat in {seconds:g} s): check the port, the baud rate and the power")
    s = heard["samples"]
    last = s[-1] if s else None
    rate = None
    if len(s) >= 2:
        rate = round((len(s) - 1) / ((s[-1].time_us - s[0].time_us) * 1e-6), 2)
    return {
        "link": url,
        "heartbeats": heard["heartbeats"],
        "sample_rate_hz": rate,
        "gnss": None if last is None else {"fix": FIX_NAMES.get(last.fix_type, str(last.fix_type)), "satellites": last.satellites, "hdop": round(last.hdop, 2), "lat": last.lat * 1e-7, "lon": last.lon * 1e-7},
        "compass": compass_figures(s),
        "echosounder": sbes_figures(s),
        "failsafes": []
        if last is None
        else [name for bit, name in {1: "not armed", **FAILSAFE_NAMES}.items() if last.failsafe & bit]
        + [f"latched: {name}" for bit, name in FAILSAFE_NAMES.items() if last.failsafe & (bit << FAILSAFE_LATCH_SHIFT)],
        "loop_overruns": None if last is None else last.loop_overruns,
        # Measured on the board and sent every 5 s (listen at least that long to see them).
        "task_max_us": {k[2:]: v for k, v in sorted(heard["named"].items()) if k.startswith("t_")} or None,
        "control_tick_latest_start_us": heard["named"].get("late_ctl"),
        "parameters": dict(sorted(heard["params"].items())),
        "recent_messages": heard["texts"][-5:],
    }


def calibrate_sbes(url: str, seconds: float = 60.0) -> dict:
    heard = hear(url, seconds)
    if not heard["samples"]:
        raise InspectError(f"no samples from the firmware on {url} in {seconds:g} s")
    fig = sbes_figures(heard["samples"])
    ping_ms = heard["params"].get("PING_MS")
    fig["ping_interval_param_ms"] = ping_ms
    verdict = []
    if fig["rate_hz"] is None:
        verdict.append("no fresh readings: is the transducer under water and the protocol (SBES_PROTO) right?")
    else:
        if ping_ms and abs(fig["interval_ms"]["mean"] - ping_ms) > 0.2 * ping_ms:
            verdict.append(f"mean interval {fig['interval_ms']['mean']} ms is far from PING_MS = {ping_ms:g} ms")
        if fig["interval_ms"]["std"] > 0.1 * fig["interval_ms"]["mean"]:
            verdict.append(f"interval jitter {fig['interval_ms']['std']} ms is over 10 % of the interval")
        if fig["confidence_pct"]["mean"] < 70:
            verdict.append(f"mean confidence {fig['confidence_pct']['mean']} % is low")
    fig["verdict"] = verdict or ["ok"]
    fig["seconds"] = seconds
    return fig


def bench_test(url: str, power: float = 0.1, seconds: float = 2.0, confirmed: bool = False, ask=input) -> dict:
    """Spin each thruster at `power` (fraction) for `seconds`, props out of the water, and
    read back the PWM the firmware applied. Needs an explicit confirmation."""
    if not 0.0 < power <= 0.3:
        raise InspectError(f"--power must be in (0, 0.3] for a bench test, got {power}")
    if not 0.0 < seconds <= 10.0:
        raise InspectError(f"--seconds must be in (0, 10], got {seconds}")
    if not confirmed:
        try:
            answer = ask(f"Props out of the water and clear? Type YES to spin each thruster at {power:.0%} for {seconds:g} s: ")
        except EOFError:
            answer = ""
        if answer.strip() != "YES":
            raise InspectError("bench test not confirmed: nothing was spun (type YES at the prompt, or pass --yes)")
    link = open_link(url)
    try:
        if not listen(link, 2.0)["heartbeats"]:
            raise InspectError(f"the firmware does not answer on {url}")
        results = {}
        m = link.mod
        for motor, name in ((1, "left"), (2, "right")):
            link.send(m.MAVLink_command_long_message(1, 1, m.MAV_CMD_DO_MOTOR_TEST, 0, motor, 0, power * 100.0, seconds, 0, 0, 0))
            heard = listen(link, seconds + 0.6)
            acks = heard["samples"]
            during = [s for s in acks if (s.pwm_left_us if motor == 1 else s.pwm_right_us) != 1500]
            after = acks[-1] if acks else None
            if not during:
                raise InspectError(f"{name} thruster: the firmware applied no test pulse (is it armed? {heard['texts'][-1:] or ''})")
            pulses = [s.pwm_left_us if motor == 1 else s.pwm_right_us for s in during]
            other = [s.pwm_right_us if motor == 1 else s.pwm_left_us for s in during]
            results[name] = {
                "pwm_applied_us": int(np.median(pulses)),
                "other_thruster_us": int(np.median(other)),
                "seconds_seen": round((during[-1].time_us - during[0].time_us) * 1e-6, 2),
                "neutral_after": bool(after and after.pwm_left_us == 1500 and after.pwm_right_us == 1500),
            }
        return {"power": power, "seconds": seconds, "thrusters": results}
    finally:
        link.close()


def _param(link, name: str, timeout_s: float = 2.0) -> float | None:
    link.param_request(name)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for m in listen(link, 0.1)["params"].items():
            if m[0] == name:
                return m[1]
    return None


def calibrate_thrusters(url: str, pwm_min: float = 1100.0, pwm_max: float = 1900.0, step_us: float = 5.0, max_deadband_us: float = 100.0, ask=input, say=print) -> dict:
    """Find the ESCs' dead band by stepping the pulse out of neutral (you say when
    a thruster turns), confirm both endpoints with a short spin, and write
    PWM_DEADBAND, PWM_MIN and PWM_MAX to the firmware. Props out of the water."""
    def yes(q: str) -> bool:
        try:
            return ask(q).strip().lower() in ("y", "yes")
        except EOFError:
            return False

    if not yes("Props out of the water and clear? [y/N] "):
        raise InspectError("calibration not confirmed: nothing was spun")
    link = open_link(url)
    m = link.mod
    try:
        if not listen(link, 2.0)["heartbeats"]:
            raise InspectError(f"the firmware does not answer on {url}")
        neutral = _param(link, "PWM_NEUTRAL") or 1500.0

        def spin(motor: int, pwm: float, seconds: float) -> None:
            link.send(m.MAVLink_command_long_message(1, 1, m.MAV_CMD_DO_MOTOR_TEST, 0, motor, 1, pwm, seconds, 0, 0, 0))
            listen(link, seconds + 0.2)

        bands = []
        for motor, name in ((1, "left"), (2, "right")):
            for sign, direction in ((1, "forward"), (-1, "reverse")):
                found = None
                offset = step_us
                while offset <= max_deadband_us:
                    spin(motor, neutral + sign * offset, 0.8)
                    if yes(f"{name} thruster, {direction}, {neutral + sign * offset:.0f} us: does it turn? [y/N] "):
                        found = offset
                        break
                    offset += step_us
                if found is None:
                    raise InspectError(f"{name} thruster never turned {direction} within {max_deadband_us:g} us of neutral: check the ESC and its wiring")
                bands.append(found - step_us)  # the last pulse that did not turn it
                say(f"{name} {direction}: turns from {found:g} us off neutral")
        deadband = max(bands)
        for motor, name in ((1, "left"), (2, "right")):
            for pwm in (pwm_max, pwm_min):
                spin(motor, pwm, 0.5)
                if not yes(f"{name} thruster at {pwm:.0f} us: full power, smooth? [y/N] "):
                    raise InspectError(f"{name} thruster not smooth at {pwm:.0f} us: use an endpoint closer to neutral (--min/--max)")
        written = {}
        for name, value in (("PWM_DEADBAND", deadband), ("PWM_MIN", pwm_min), ("PWM_MAX", pwm_max)):
            link.param_set(name, value)
            back = _param(link, name)
            if back is None or abs(back - value) > 1e-3:
                raise InspectError(f"the firmware did not take {name} = {value:g} (reads {back})")
            written[name] = back
        return {"neutral_us": neutral, "deadband_us": deadband, "parameters_written": written}
    finally:
        link.close()


def setup_signing(url: str, key: bytes | None, old_key: bytes | None = None) -> dict:
    """Send the firmware its MAVLink signing key (SETUP_SIGNING; an all-zero key, `key` None,
    switches signing off) and confirm it: the board answers signed with the new key, says
    whether it stored the key, and refuses an unsigned request. `old_key`: the key the board
    has now, if it has one (it ignores unsigned messages then)."""
    from .link import signing_timestamp

    link = open_link(url, signing_key=old_key)
    try:
        if not listen(link, 2.0)["heartbeats"]:
            raise InspectError(f"the firmware does not answer on {url}" + ("" if old_key else " (if signing is on already, pass --old-key)"))
        m = link.mod
        link.send(m.MAVLink_setup_signing_message(1, 1, list(key or bytes(32)), signing_timestamp()))
        link.set_signing_key(key)  # its answer comes signed with the new key (or unsigned, when off)
        heard = listen(link, 1.5)
    finally:
        link.close()
    texts = heard["texts"]
    refused = [t for t in texts if t.startswith("Signing setup refused")]
    if refused:
        raise InspectError(refused[0])
    said = [t for t in texts if t.startswith("Signing o")]
    if not heard["heartbeats"] or not said:
        raise InspectError("no answer to SETUP_SIGNING with the new key: is the board armed, or does it have another key (--old-key)?")
    out = {"signing": "on" if key else "off", "firmware_says": said[-1], "stored": "not stored" not in said[-1]}
    if key:
        plain = open_link(url)  # unsigned: the board must not answer it any more
        try:
            plain.param_request("LOOP_HZ")
            out["unsigned_request_answered"] = "LOOP_HZ" in listen(plain, 1.0)["params"]
        finally:
            plain.close()
    return out
