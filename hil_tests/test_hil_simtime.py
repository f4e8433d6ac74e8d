"""The whole stack on simulated time: firmware SITL (lockstep), the simulated
boat and lake (the training dynamics and maps), and the real `companion run`
process over a pty -- missions on unseen lakes, failsafes timed on the
firmware's clock, and the injected link latency measured where it lands.
"""

import json
import math
import os
import signal
from pathlib import Path

import numpy as np
import pytest

from lockstep import Faults
from mission import Flight as _Flight
from soak import soak
from training.sim.mapset import MapSet

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = Path(os.environ.get("ASV_HIL_POLICY", ROOT / "models" / "default.onnx"))  # the shipped policy, or yours
FS_HEARTBEAT, FS_COMMAND = 2, 4
TICK_S = 0.2


@pytest.fixture(scope="module")
def lakes(tmp_path_factory):
    """The first 20 unseen (test-split) lakes, generated as `make maps` does."""
    from training.sim.maps import generate_lake, map_seeds

    d = tmp_path_factory.mktemp("lakes")
    for seed in map_seeds("test", 20):
        generate_lake(seed).save(d / f"lake_{seed}.npz")
    return MapSet.from_dir(d)


def Flight(tmp_path, maps, k, faults=None, extra=""):
    """Episode k of `maps` flown by the shipped policy (see mission.Flight)."""
    return _Flight(tmp_path, maps, k, faults, policy=SHIPPED, extra=extra)


def neutral_after(pwm_log, t_s):
    """Firmware time of the first neutral PWM at or after t_s (None: never)."""
    return next((t for t, left, right in pwm_log if t >= t_s and left == right == 1500), None)


def first_bit(failsafe_log, bit, t_s):
    return next((t for t, bits in failsafe_log if t >= t_s and bits & bit), None)


def test_twenty_missions_on_unseen_lakes_agree_with_the_simulator(lakes):
    """The sim-to-HIL gap with the shipped policy, its deployment effects injected
    in the loop. Twenty paired episodes cannot pin the gap to the README's 10
    points (a success rate over 20 episodes moves by ~11; `soak.py --missions
    100` measures it), so this asserts what they can show: the loop does not
    systematically lose episodes the simulator wins (exact McNemar, p >= 0.05)
    and most episodes end the same way."""
    res = soak(SHIPPED, lakes, 20, clock="sim", log=lambda line: print(line, flush=True))
    print(json.dumps({k: v for k, v in res.items() if k != "rows"}, indent=2))
    assert res["missions"] == 20
    assert res["mcnemar_p"] >= 0.05 and res["same_outcome_rate"] >= 0.75, res
    # Every mission really flew: the companion answered samples and the world moved the boat.
    assert all(r["mission_time_s"] and r["mission_time_s"] > 1.0 for r in res["rows"])
    # The injected latency (policy's world config) is what the firmware measured.
    rz = res["randomization"] or {}
    lo, hi = rz.get("latency_mean_s", 0) - rz.get("latency_jitter_s", 0), rz.get("latency_mean_s", 0) + rz.get("latency_jitter_s", 0)
    for r in res["rows"]:
        assert max(0.0, lo) * 1e3 - 3 <= r["latency_ms"]["p50"] <= hi * 1e3 + 3


def test_a_slow_start_up_changes_nothing_in_the_mission(tmp_path, lakes):
    """The same mission with the companion started at once and 2 s late (a
    loaded machine): from the firmware's first armed sample on, the boat's
    track is the same to the last bit, with current, echosounder noise and
    dropouts, latency, jitter and compass noise all on."""
    from mission import run

    faults = Faults(latency_s=0.05, jitter_s=0.03, sbes_noise_m=0.05, sbes_dropout=0.05, current_xy=(-0.07, 0.04), thruster_gain=(1.02, 1.05), compass_bias_deg=4.0)
    one = MapSet([lakes.maps[0]], lakes.task)
    runs = [run("unused", 0, 0, SHIPPED, tmp_path / f"delay{d}", mission_s=15.0, faults=faults, maps=one, start_delay_s=d) for d in (0.0, 2.0)]
    assert runs[1]["armed_at_s"] >= runs[0]["armed_at_s"] + 1.0  # the late start really was later on the firmware's clock
    assert runs[0]["outcome"] == runs[1]["outcome"] and runs[0]["summary"]["samples"] == runs[1]["summary"]["samples"]
    # Up to the companion's last samples: after its stop the world runs on for as long as the wall
    # clock says, and the stop command itself lands when the wall clock lets it (on a loaded
    # machine the last 0.3 s differed by a few micrometres), so the last half second is left out.
    end_s = runs[0]["summary"]["samples"] * 0.2 - 0.5
    a, b = ([p for p in r["track_since_armed"] if p[0] <= end_s] for r in runs)
    assert len(a) > 400  # > 4 s of mission
    assert a[0][1:] == b[0][1:] and math.hypot(a[0][1] - runs[0]["start_xy"][0], a[0][2] - runs[0]["start_xy"][1]) < 0.05  # held at the start until armed
    assert a == b
    path_m = sum(math.hypot(q[1] - p[1], q[2] - p[2]) for p, q in zip(a, a[1:]))
    print(f"track since armed: {path_m:.2f} m, {math.hypot(a[-1][1] - a[0][1], a[-1][2] - a[0][2]):.2f} m from its start")
    assert path_m > 1.0  # and the boat went somewhere (a policy may turn and feel its way first: the track, not the net move)


def test_latency_and_jitter_50_30_ms_land_on_the_firmware_clock_and_the_mission_goes_on(tmp_path, lakes):
    f = Flight(tmp_path, lakes, 16, Faults(latency_s=0.05, jitter_s=0.03))
    try:
        assert f.world.wait_until(lambda w: w.time_s > 25 or f.proc.poll() is not None, 60)
    finally:
        if f.proc.poll() is None:
            f.proc.send_signal(signal.SIGINT)
        out = f.close()
    s = f.summary()
    lat = s["sample_to_command_latency_ms"]
    # Uniform in [20, 80] ms: median near 50, 95th percentile near 77, nothing past 80 (+ one 2 ms step).
    assert 40 <= lat["p50"] <= 60 and 68 <= lat["p95"] <= 82.5 and lat["p99"] <= 82.5, (lat, out)
    assert s["samples"] >= 60 and s["bad_frames"] == 0
    assert s["outcome"] == "success" or "Ctrl-C" in s["reason"] or s["reason"], out


def test_gnss_position_error_reaches_the_companion_its_log_measures_it_and_without_it_the_fix_is_within_2_cm(tmp_path, lakes):
    """The world's GNSS fault (Faults.gnss_noise_m, the simulator's
    randomization.gnss_noise_m) is what the companion logs as its position; the
    sentences themselves (minutes to five decimals, a u-blox's default) carry the
    position to about a centimetre through the firmware's NMEA parser; `companion
    gnss-noise` reads the error back off the log."""
    from companion.offline import gnss_noise
    from companion.runlog import read_samples

    errors, estimates = {}, {}
    for noise in (0.0, 0.1):
        d = tmp_path / f"noise{noise}"
        d.mkdir()
        f = Flight(d, lakes, 2, Faults(gnss_noise_m=noise))
        try:
            assert f.world.wait_until(lambda w: (w.armed_at is not None and w.time_s > w.armed_at + 30) or f.proc.poll() is not None, 60)
        finally:
            if f.proc.poll() is None:
                f.proc.send_signal(signal.SIGINT)
            out = f.close()
        track = {round(t, 2): (x, y) for t, x, y in f.world.track}
        (run_dir,) = (d / "runs").iterdir()
        rows = [r for r in read_samples(run_dir) if int(r["time_us"]) / 1e6 > f.world.armed_at]
        assert len(rows) >= 30, out
        # A sample at firmware time t carries the fix sent at t (both on the 200 ms grid).
        e = [(float(r["x_m"]) - track[round(int(r["time_us"]) / 1e6, 2)][0], float(r["y_m"]) - track[round(int(r["time_us"]) / 1e6, 2)][1]) for r in rows]
        errors[noise] = e
        estimates[noise] = gnss_noise(run_dir)  # what a user reads off the log, knowing no truth
    assert np.abs(np.array(errors[0.0])).max() < 0.02
    assert np.std(np.array(errors[0.1])) == pytest.approx(0.1, rel=0.2)
    assert estimates[0.0]["fix_period_s"] == 0.2 and estimates[0.0]["gnss_noise_m"] < 0.01  # the sentences' 1.9 cm steps
    assert estimates[0.1]["fixes"] >= 100 and estimates[0.1]["gnss_noise_m"] == pytest.approx(np.std(np.array(errors[0.1])), rel=0.2)


def test_companion_killed_thrusters_neutral_within_the_firmware_timeouts(tmp_path, lakes):
    f = Flight(tmp_path, lakes, 3)
    try:
        assert f.world.wait_until(lambda w: w.command_seq >= 40, 60), f.world.statustexts
        os.kill(f.proc.pid, signal.SIGKILL)
        f.proc.wait(5)
        killed_after = f.world.last_command_at
        assert f.world.pwm != (1500, 1500)  # it was driving
        assert f.world.wait_until(lambda w: w.time_s > killed_after + 3.0, 30)
        world = f.world
        last_cmd = world.last_command_at
        # FS_CMD_MS 500: neutral no later than the first 50 Hz output frame after the timeout.
        t_neutral = neutral_after(world.pwm_log, last_cmd)
        assert t_neutral is not None and last_cmd + 0.5 <= t_neutral <= last_cmd + 0.5 + 0.02 + 0.01, (last_cmd, world.pwm_log[-3:])
        t_cmd = first_bit(world.failsafe_log, FS_COMMAND, last_cmd)
        assert t_cmd is not None and t_cmd <= last_cmd + 0.5 + TICK_S + 0.01
        # FS_HB_MS 1500 (the companion's last heartbeat went out with its last command at the latest).
        t_hb = first_bit(world.failsafe_log, FS_HEARTBEAT, last_cmd)
        assert t_hb is not None and t_hb <= last_cmd + 1.5 + TICK_S + 0.01
        assert any("command" in text.lower() for _, text in world.statustexts)
        assert world.pwm == (1500, 1500)
    finally:
        f.close()


def test_companion_frozen_then_resumed_the_firmware_holds_neutral_meanwhile(tmp_path, lakes):
    """SIGSTOP: the companion is stuck (no heartbeats, no commands); SIGCONT: it answers again."""
    f = Flight(tmp_path, lakes, 5)
    try:
        assert f.world.wait_until(lambda w: w.command_seq >= 30, 60)
        os.kill(f.proc.pid, signal.SIGSTOP)
        frozen_after = f.world.last_command_at
        assert f.world.wait_until(lambda w: w.time_s > frozen_after + 2.5, 30)
        world = f.world
        assert neutral_after(world.pwm_log, frozen_after) is not None
        assert first_bit(world.failsafe_log, FS_HEARTBEAT, frozen_after) <= frozen_after + 1.5 + TICK_S + 0.01
        os.kill(f.proc.pid, signal.SIGCONT)
        # It catches up on the backlog, or its supervisor stops the mission for the gap: either way it ends cleanly.
        f.proc.wait(60)
        s = f.summary()
        assert s["outcome"] in ("success", "stopped", "aborted") and s["reason"]
        assert world.pwm == (1500, 1500) or s["outcome"] == "success"
    finally:
        f.close()


@pytest.mark.parametrize("fault, reason, bit", [("gnss", "GNSS fix lost", 8), ("sbes", "echosounder silent", 16)])
def test_sensor_loss_mid_mission_the_firmware_and_the_companion_both_stop_the_boat(tmp_path, lakes, fault, reason, bit):
    f = Flight(tmp_path, lakes, 7)
    try:
        assert f.world.wait_until(lambda w: w.command_seq >= 25, 60)
        t_fault = f.world.time_s
        if fault == "gnss":
            f.world.faults.gnss_fix = False
        else:
            f.world.faults.sbes_on = False
        f.proc.wait(60)
        s = f.summary()
        assert s["outcome"] == "stopped" and reason in s["reason"], s
        world = f.world
        t_bit = first_bit(world.failsafe_log, bit, t_fault)
        assert t_bit is not None and t_bit <= t_fault + 1.0 + 0.2 + TICK_S + 0.05  # FS_*_MS 1000 after the last good reading
        assert world.wait_until(lambda w: w.pwm == (1500, 1500), 10)
    finally:
        f.close()


def samples_csv(run_dir):
    import csv

    with open(run_dir / "samples.csv") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.parametrize("source", ["auto", "compass"])
def test_compass_silent_mid_mission_auto_falls_back_to_the_gnss_course_compass_stops(tmp_path, lakes, source):
    f = Flight(tmp_path, lakes, 7, extra=f"heading_source: {source}\n")
    try:
        assert f.world.wait_until(lambda w: w.first_command_at is not None and w.time_s > w.first_command_at + 5.0, 60)
        t_fault = f.world.time_s
        f.world.faults.compass_on = False
        if source == "auto":
            assert f.world.wait_until(lambda w: w.time_s > t_fault + 4.0 or f.proc.poll() is not None, 60)
            f.proc.send_signal(signal.SIGINT)  # the operator ends it: enough seen
        f.proc.wait(60)
        s = f.summary()
        (run_dir,) = (tmp_path / "runs").iterdir()
        rows = samples_csv(run_dir)
        before = [r for r in rows if int(r["time_us"]) / 1e6 < t_fault - 0.2]
        after = [r for r in rows if int(r["time_us"]) / 1e6 > t_fault + 0.5 + 0.2 + 0.1]  # COMPASS_MS, a read, a tick
        assert before and all(r["heading_source"] == "compass" for r in before)
        if source == "compass":
            assert s["outcome"] == "stopped" and "compass lost" in s["reason"], s
            t_stop = max(int(r["time_us"]) for r in rows) / 1e6
            assert t_stop <= t_fault + 0.5 + 1.0 + 0.1 + 2 * TICK_S  # stale after COMPASS_MS, lost after compass_s
            assert f.world.wait_until(lambda w: w.pwm == (1500, 1500), 10)
        else:
            assert "compass" not in s["reason"], s
            assert after and all(r["heading_source"] in ("gnss", "dead-reckoned") for r in after)
            assert any(r["heading_source"] == "gnss" for r in after)  # the course while moving
    finally:
        f.close()
