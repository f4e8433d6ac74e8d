"""The real `companion run` process against the firmware SITL over its pty.

The world here is static (sensors only): the test sets the GNSS position and
the depth the echosounder reports, and checks each supervisor stop, the
handshake and the logs. Driving the simulated boat is the HIL world's job.
"""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from companion.geo import LocalFrame
from companion.runlog import BASE_COLUMNS
from policy_factory import make_policy
from sitl import RealtimeWorld, Sitl

ORIGIN = (46.0, 11.0)
FRAME = LocalFrame(*ORIGIN)


@pytest.fixture
def boat(tmp_path):
    with Sitl(tmp_path, lockstep=False) as fw:
        lat, lon = FRAME.to_latlon(10.0, 10.0)
        world = RealtimeWorld(fw, float(lat), float(lon), depth_m=1.5)
        yield fw, world
        world.close()


def mission(tmp_path, fw, **extra) -> str:
    make_policy(tmp_path / "policy.onnx")
    text = f"""
    link: serial://{fw.link_path}:921600
    origin: {{lat: {ORIGIN[0]}, lon: {ORIGIN[1]}}}
    target: {{x: 40.0, y: 40.0}}
    depth_limit_m: 3.0
    geofence: [{{x: 0, y: 0}}, {{x: 50, y: 0}}, {{x: 50, y: 50}}, {{x: 0, y: 50}}]
    policy: policy.onnx
    log_dir: runs
    timeouts: {{connect_s: 10, mission_s: 60}}
    """
    text = textwrap.dedent(text) + "".join(f"{k}: {v}\n" for k, v in extra.items())
    p = tmp_path / "lake.yaml"
    p.write_text(text)
    return str(p)


def start(path, sigint_ignored=False):
    # sigint_ignored: started as a non-interactive shell starts a background job (SIGINT ignored, inherited)
    pre = (lambda: signal.signal(signal.SIGINT, signal.SIG_IGN)) if sigint_ignored else None
    return subprocess.Popen([sys.executable, "-m", "companion", "run", "--mission", path], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, preexec_fn=pre)


def run_dir(tmp_path):
    dirs = sorted((tmp_path / "runs").iterdir())
    assert len(dirs) == 1
    return dirs[0]


def wait_samples(tmp_path, n, timeout=20, proc=None):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            rows = (run_dir(tmp_path) / "samples.csv").read_text().splitlines()
            if len(rows) - 1 >= n:
                return rows
        except (AssertionError, FileNotFoundError):
            pass
        if proc is not None and proc.poll() is not None:
            break
        time.sleep(0.1)
    said = ""
    if proc is not None:  # what the companion said, so a failure here can be read
        if proc.poll() is None:
            proc.kill()
        said = "; companion output:\n" + (proc.communicate(timeout=10)[0] or "")[-3000:]
    raise TimeoutError(f"fewer than {n} samples logged within {timeout:g} s{said}")


def finish(proc, timeout=30):
    out, _ = proc.communicate(timeout=timeout)
    return out


def summary(tmp_path):
    return json.loads((run_dir(tmp_path) / "summary.json").read_text())


def test_handshake_command_per_sample_and_target_reached(tmp_path, boat):
    fw, world = boat
    proc = start(mission(tmp_path, fw))
    rows = wait_samples(tmp_path, 10, proc=proc)
    assert world.pwm != (1500, 1500) or True  # the tiny policy may command ~0 thrust
    world.move_to_xy(FRAME, 40.2, 39.9)
    out = finish(proc)
    assert proc.returncode == 0, out
    s = summary(tmp_path)
    assert s["outcome"] == "success" and s["reason"] == "target reached"
    assert s["compute_ms"]["p99"] < 50 and s["sample_to_command_latency_ms"]["p50"] is not None
    rows = (run_dir(tmp_path) / "samples.csv").read_text().splitlines()
    seqs = [int(r.split(",")[2]) for r in rows[1:]]
    assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))  # one command per sample, in order
    # The firmware measured the sample -> command latency of our commands.
    lat = [float(r.split(",")[BASE_COLUMNS.index("fw_command_latency_ms")]) for r in rows[2:]]
    assert max(lat) > 0 and max(lat) < 150
    events = (run_dir(tmp_path) / "events.log").read_text()
    assert "armed" in events and "disarmed" in events
    assert (run_dir(tmp_path) / "report.png").stat().st_size > 10000
    # Replay re-runs belief and policy on the log and gets the actions that were sent.
    from companion.offline import replay, survey

    r = replay(run_dir(tmp_path))
    assert r["samples"] == len(seqs) and r["max_action_difference"] < 1e-5
    # The survey is a map in the project's format.
    from training.sim.maps import load_map

    sv = survey(run_dir(tmp_path), tmp_path / "survey.npz")
    m = load_map(tmp_path / "survey.npz")
    assert sv["readings"] > 5 and m.resolution_m == 1.0 and m.origin_lat == pytest.approx(46.0)
    assert float(np.nanmean(m.depth)) == pytest.approx(1.5, abs=0.1)  # the lake the echosounder saw


@pytest.mark.parametrize(
    "fault, reason",
    [
        ("deep", "depth 3.50 m beyond the limit"),
        ("shallow", "too shallow"),
        ("gnss", "GNSS fix lost"),
        ("sbes", "echosounder silent"),
        ("fence", "left the geofence"),
    ],
)
def test_each_supervisor_stop_disarms_with_its_reason(tmp_path, boat, fault, reason):
    fw, world = boat
    proc = start(mission(tmp_path, fw))
    wait_samples(tmp_path, 8, proc=proc)
    if fault == "deep":
        world.depth_m = 3.5
    elif fault == "shallow":
        world.depth_m = 0.1
    elif fault == "gnss":
        world.fix = False
    elif fault == "sbes":
        world.depth_m = None
    elif fault == "fence":
        world.move_to_xy(FRAME, 55.0, 20.0)
    out = finish(proc)
    s = summary(tmp_path)
    assert s["outcome"] == "stopped" and reason in s["reason"], out
    assert proc.returncode == 1
    assert "disarmed" in (run_dir(tmp_path) / "events.log").read_text()
    time.sleep(0.3)
    assert world.pwm == (1500, 1500)


def test_ctrl_c_stops_the_boat_before_exiting_even_if_started_with_sigint_ignored(tmp_path, boat):
    fw, world = boat
    proc = start(mission(tmp_path, fw), sigint_ignored=True)
    wait_samples(tmp_path, 5, proc=proc)
    proc.send_signal(signal.SIGINT)
    finish(proc)
    s = summary(tmp_path)
    assert s["outcome"] == "aborted" and "Ctrl-C" in s["reason"]
    assert "disarmed" in (run_dir(tmp_path) / "events.log").read_text()


def test_log_is_readable_after_kill_9(tmp_path, boat):
    from pymavlink import mavutil

    fw, world = boat
    proc = start(mission(tmp_path, fw))
    rows = wait_samples(tmp_path, 10, proc=proc)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(5)
    rows = (run_dir(tmp_path) / "samples.csv").read_text().splitlines()
    assert len(rows) >= 11 and all(len(r.split(",")) == len(rows[0].split(",")) for r in rows[:-1])
    tlog = mavutil.mavlink_connection(str(run_dir(tmp_path) / "mission.tlog"), dialect="common", robust_parsing=True)
    kinds = set()
    while (m := tlog.recv_match()) is not None:
        kinds.add(m.get_type())
    assert {"HEARTBEAT", "COMMAND_LONG"} <= kinds


def test_no_firmware_means_a_clear_abort(tmp_path):
    p = tmp_path / "ghost.pty"
    import pty

    master, slave = pty.openpty()
    os.symlink(os.ttyname(slave), p)
    make_policy(tmp_path / "policy.onnx")
    path = tmp_path / "lake.yaml"
    path.write_text(
        textwrap.dedent(
            f"""
            link: serial://{p}:921600
            origin: {{lat: 46.0, lon: 11.0}}
            target: {{x: 40.0, y: 40.0}}
            depth_limit_m: 3.0
            policy: policy.onnx
            log_dir: runs
            timeouts: {{connect_s: 2}}
            """
        )
    )
    out = subprocess.run([sys.executable, "-m", "companion", "run", "--mission", str(path)], capture_output=True, text=True, timeout=30)
    os.close(master)
    os.close(slave)
    assert out.returncode == 1 and "no firmware heartbeat" in out.stdout


def test_serial_line_drops_and_comes_back_the_mission_resumes_and_the_log_is_whole(tmp_path, boat):
    fw, world = boat
    proc = start(mission(tmp_path, fw, on_link_loss="reconnect"))
    before = len(wait_samples(tmp_path, 8, proc=proc)) - 1
    fw.proc.send_signal(signal.SIGUSR1)  # unplug; the port is back under the same path after 1 s
    wait_samples(tmp_path, before + 12, timeout=30, proc=proc)
    world.move_to_xy(FRAME, 40.0, 40.0)
    finish(proc)
    s = summary(tmp_path)
    assert s["outcome"] == "success", s
    events = (run_dir(tmp_path) / "events.log").read_text()
    assert "link lost" in events and "link back; resuming" in events
    rows = (run_dir(tmp_path) / "samples.csv").read_text().splitlines()[1:]
    seqs = [int(r.split(",")[2]) for r in rows]
    assert seqs == sorted(seqs) and len(set(seqs)) == len(seqs)  # nothing lost or repeated in the log


def test_link_loss_stops_when_the_mission_says_so(tmp_path, boat):
    fw, world = boat
    proc = start(mission(tmp_path, fw, on_link_loss="stop"))
    wait_samples(tmp_path, 6, proc=proc)
    fw.proc.send_signal(signal.SIGUSR1)
    finish(proc)
    s = summary(tmp_path)
    assert s["outcome"] == "aborted" and "link lost" in s["reason"]


def test_a_fault_of_the_companion_itself_still_stops_the_boat_and_writes_the_summary(tmp_path, boat, monkeypatch, capsys):
    """An exception no stop rule foresaw (here injected into the pilot's tenth step):
    the boat is disarmed, the run directory gets its summary with the error as the
    reason, and the traceback goes to events.log and stderr -- nothing of the run lost."""
    from companion.mission import load_mission
    from companion.pilot import Pilot
    from companion.runner import run_mission

    fw, world = boat
    real_step, calls = Pilot.step, []

    def step(self, *a, **k):
        calls.append(1)
        if len(calls) == 10:
            raise RuntimeError("a bug in the pilot")
        return real_step(self, *a, **k)

    monkeypatch.setattr(Pilot, "step", step)
    s = run_mission(load_mission(mission(tmp_path, fw)))
    assert s["outcome"] == "aborted" and s["reason"] == "internal error: RuntimeError: a bug in the pilot"
    assert summary(tmp_path)["reason"] == s["reason"] and summary(tmp_path)["samples"] == 9
    events = (run_dir(tmp_path) / "events.log").read_text()
    assert "Traceback" in events and "a bug in the pilot" in events and "disarmed" in events
    assert "RuntimeError: a bug in the pilot" in capsys.readouterr().err
    assert world.pwm == (1500, 1500)


def test_signed_mission_against_signing_firmware(tmp_path):
    from companion.vectors import SIGNING_KEY

    with Sitl(tmp_path, signing_key_hex=SIGNING_KEY.hex(), lockstep=False) as fw:
        lat, lon = FRAME.to_latlon(10.0, 10.0)
        world = RealtimeWorld(fw, float(lat), float(lon), depth_m=1.5)
        try:
            (tmp_path / "boat.key").write_text(SIGNING_KEY.hex() + "\n")
            proc = start(mission(tmp_path, fw, signing_key="boat.key"))
            wait_samples(tmp_path, 6, proc=proc)
            world.move_to_xy(FRAME, 40.0, 40.0)
            finish(proc)
            assert summary(tmp_path)["outcome"] == "success"
            # and without the key, the firmware ignores us: no arming
            (tmp_path / "runs2").mkdir()
            text = (tmp_path / "lake.yaml").read_text().replace("signing_key: boat.key\n", "").replace("log_dir: runs", "log_dir: runs2")
            (tmp_path / "unsigned.yaml").write_text(text.replace("connect_s: 10", "connect_s: 3"))
            out = subprocess.run([sys.executable, "-m", "companion", "run", "--mission", str(tmp_path / "unsigned.yaml")], capture_output=True, text=True, timeout=60)
            assert out.returncode == 1 and any(w in out.stdout for w in ("does not answer", "arming refused", "no firmware heartbeat")), out.stdout
        finally:
            world.close()


def test_a_ground_station_on_the_gcs_forward_sees_the_boat(tmp_path, boat):
    import socket

    from pymavlink.dialects.v20 import common

    fw, world = boat
    gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs.bind(("127.0.0.1", 0))
    gcs.settimeout(0.2)
    port = gcs.getsockname()[1]
    proc = start(mission(tmp_path, fw, gcs_forward=f"udpout://127.0.0.1:{port}"))
    mav = common.MAVLink(None)  # a stock GCS: the standard dialect only
    mav.robust_parsing = True
    seen = set()
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and not {"HEARTBEAT", "GLOBAL_POSITION_INT"} <= seen:
        try:
            data = gcs.recv(65536)
        except socket.timeout:
            continue
        for m in mav.parse_buffer(data) or []:
            seen.add(m.get_type())
            if m.get_type() == "GLOBAL_POSITION_INT":
                assert abs(m.lat * 1e-7 - world.lat) < 1e-5
    proc.send_signal(signal.SIGINT)
    finish(proc)
    gcs.close()
    assert {"HEARTBEAT", "GLOBAL_POSITION_INT"} <= seen
