"""companion status and companion calibrate sbes against the firmware SITL over its pty."""

import json
import subprocess
import sys

from companion.geo import LocalFrame
from sitl import RealtimeWorld, Sitl


def companion(*args, timeout=60):
    return subprocess.run([sys.executable, "-m", "companion", *args], capture_output=True, text=True, timeout=timeout)


def test_status_reports_link_fix_echosounder_and_parameters(tmp_path):
    with Sitl(tmp_path, lockstep=False) as fw:
        lat, lon = LocalFrame(46.0, 11.0).to_latlon(10.0, 10.0)
        world = RealtimeWorld(fw, float(lat), float(lon), depth_m=1.75)
        try:
            r = companion("status", "--link", f"serial://{fw.link_path}:921600", "--seconds", "2.5")
            no_compass = json.loads(r.stdout)["compass"] if r.returncode == 0 else "failed"
            world.compass_deg, world.compass_calibration = 123.5, 0
            r = companion("status", "--link", f"serial://{fw.link_path}:921600", "--seconds", "2.5")
        finally:
            world.close()
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert no_compass is None
    assert s["compass"]["heading_deg"] == 123.5 and s["compass"]["calibration"] == 0
    assert "figure of eight" in s["compass"]["advice"] and s["compass"]["usable_samples"].startswith("0/")
    assert s["heartbeats"] >= 1 and 4.0 <= s["sample_rate_hz"] <= 6.0
    assert s["gnss"]["fix"] == "3D fix" and abs(s["gnss"]["lat"] - lat) < 1e-5
    assert s["echosounder"]["depth_m"]["last"] == 1.75 and 8 <= s["echosounder"]["rate_hz"] <= 12
    assert s["parameters"]["LOOP_HZ"] == 5.0 and "FS_CMD_MS" in s["parameters"]
    assert "not armed" in s["failsafes"]


def test_calibrate_sbes_reports_rate_jitter_and_confidence(tmp_path):
    with Sitl(tmp_path, lockstep=False) as fw:
        lat, lon = LocalFrame(46.0, 11.0).to_latlon(10.0, 10.0)
        world = RealtimeWorld(fw, float(lat), float(lon), depth_m=2.0)
        try:
            r = companion("calibrate", "sbes", "--link", f"serial://{fw.link_path}:921600", "--seconds", "3")
        finally:
            world.close()
    res = json.loads(r.stdout)
    assert res["ping_interval_param_ms"] == 100.0 and res["fresh_readings"] >= 10
    assert 80 <= res["interval_ms"]["mean"] <= 130 and res["confidence_pct"]["mean"] == 95
    assert r.returncode == (0 if res["verdict"] == ["ok"] else 1)


def test_a_silent_port_is_a_clear_error(tmp_path):
    import os
    import pty

    master, slave = pty.openpty()
    try:
        r = companion("status", "--link", f"serial://{os.ttyname(slave)}:921600", "--seconds", "1")
    finally:
        os.close(master)
        os.close(slave)
    assert r.returncode == 1 and "does not answer" in r.stderr


def test_bench_test_refuses_without_confirmation_and_spins_each_thruster_with_it(tmp_path):
    with Sitl(tmp_path, lockstep=False) as fw:
        link = f"serial://{fw.link_path}:921600"
        r = subprocess.run([sys.executable, "-m", "companion", "bench-test", "--link", link], input="no\n", capture_output=True, text=True, timeout=60)
        assert r.returncode == 2 and "not confirmed" in r.stderr
        r = companion("bench-test", "--link", link, "--yes", "--power", "0.1", "--seconds", "1")
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)["thrusters"]
    for side in ("left", "right"):
        assert 1526 <= res[side]["pwm_applied_us"] <= 1570  # 10 % past the dead band
        assert res[side]["other_thruster_us"] == 1500 and res[side]["neutral_after"]
        assert 0.6 <= res[side]["seconds_seen"] <= 1.2


def test_bench_test_reports_a_silent_firmware(tmp_path):
    import os
    import pty

    master, slave = pty.openpty()
    try:
        r = companion("bench-test", "--link", f"serial://{os.ttyname(slave)}:921600", "--yes")
    finally:
        os.close(master)
        os.close(slave)
    assert r.returncode == 1 and "does not answer" in r.stderr


def test_calibrate_thrusters_finds_the_dead_band_and_writes_the_parameters(tmp_path):
    # The user says "turns" at the 4th step forward (20 us) and the 3rd in reverse (15 us), on both
    # thrusters, and confirms both endpoints: the dead band written is the widest non-turning offset.
    answers = "y\n" + ("n\nn\nn\ny\n" + "n\nn\ny\n") * 2 + "y\n" * 4
    with Sitl(tmp_path, lockstep=False) as fw:
        link = f"serial://{fw.link_path}:921600"
        r = subprocess.run([sys.executable, "-m", "companion", "calibrate", "thrusters", "--link", link, "--max", "1850"], input=answers, capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr + r.stdout
        res = json.loads(r.stdout[r.stdout.index("{"):])
        assert res["deadband_us"] == 15.0 and res["parameters_written"] == {"PWM_DEADBAND": 15.0, "PWM_MIN": 1100.0, "PWM_MAX": 1850.0}
        s = json.loads(companion("status", "--link", link, "--seconds", "2").stdout)
        assert s["parameters"]["PWM_DEADBAND"] == 15.0 and s["parameters"]["PWM_MAX"] == 1850.0
    assert "PWM_MAX 1850" in (tmp_path / "params.txt").read_text()  # persisted


def test_calibrate_thrusters_refuses_without_confirmation(tmp_path):
    with Sitl(tmp_path, lockstep=False) as fw:
        r = subprocess.run([sys.executable, "-m", "companion", "calibrate", "thrusters", "--link", f"serial://{fw.link_path}:921600"], input="n\n", capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "not confirmed" in r.stderr


def test_signing_is_switched_on_stored_across_a_reboot_and_off_again(tmp_path):
    from companion.vectors import SIGNING_KEY

    key_file = tmp_path / "boat.key"
    key_file.write_text(SIGNING_KEY.hex() + "\n")
    link = None
    with Sitl(tmp_path, lockstep=False) as fw:
        link = f"serial://{fw.link_path}:921600"
        r = companion("signing", "--link", link, "--key", str(key_file))
    assert r.returncode == 0, r.stdout + r.stderr
    res = json.loads(r.stdout)
    assert res["signing"] == "on" and res["stored"] and res["firmware_says"] == "Signing on (key stored)"
    assert res["unsigned_request_answered"] is False
    # The SITL keeps the key beside its parameters as the board keeps /signing.key: a reboot is still signed.
    with Sitl(tmp_path, lockstep=False) as fw:
        link = f"serial://{fw.link_path}:921600"
        unsigned = companion("status", "--link", link, "--seconds", "1.5")
        off_without_key = companion("signing", "--link", link, "--off")
        off = companion("signing", "--link", link, "--off", "--old-key", str(key_file))
        after = companion("status", "--link", link, "--seconds", "1.5")
    # An unsigned companion still hears the board (nothing stops it reading), but the board ignores its requests.
    assert unsigned.returncode == 0 and json.loads(unsigned.stdout)["parameters"] == {}
    assert off_without_key.returncode == 1 and "--old-key" in off_without_key.stderr
    assert off.returncode == 0, off.stdout + off.stderr
    assert json.loads(off.stdout)["signing"] == "off"
    assert after.returncode == 0 and json.loads(after.stdout)["parameters"]["LOOP_HZ"] == 5.0  # answered again, unsigned
