"""The companion over a faulty link (latency and jitter, corrupted and dropped bytes) to the firmware SITL."""

import json
import subprocess
import sys
import textwrap
import time

import numpy as np

from companion.geo import LocalFrame
from linkfault import LinkFaults
from policy_factory import make_policy
from sitl import RealtimeWorld, Sitl

FRAME = LocalFrame(46.0, 11.0)


def run_mission(tmp_path, link_path, world, seconds_before_target=4.0):
    make_policy(tmp_path / "policy.onnx")
    m = tmp_path / "lake.yaml"
    m.write_text(textwrap.dedent(f"""
        link: serial://{link_path}:921600
        origin: {{lat: 46.0, lon: 11.0}}
        target: {{x: 40.0, y: 40.0}}
        depth_limit_m: 3.0
        policy: policy.onnx
        log_dir: runs
        timeouts: {{connect_s: 10, mission_s: 60}}
        """))
    proc = subprocess.Popen([sys.executable, "-m", "companion", "run", "--mission", str(m)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    time.sleep(seconds_before_target + 2.0)
    world.move_to_xy(FRAME, 40.0, 40.0)
    out, _ = proc.communicate(timeout=60)
    run = sorted((tmp_path / "runs").iterdir())[-1]
    return json.loads((run / "summary.json").read_text()), run, out


def test_latency_and_jitter_50_30_ms_the_mission_still_runs_and_the_latency_is_measured(tmp_path):
    with Sitl(tmp_path, lockstep=False) as fw:
        lat, lon = FRAME.to_latlon(10.0, 10.0)
        world = RealtimeWorld(fw, float(lat), float(lon), depth_m=1.5)
        relay = LinkFaults(fw.link_path, tmp_path / "faulty.pty", latency_s=0.05, jitter_s=0.03)
        try:
            s, run, out = run_mission(tmp_path, tmp_path / "faulty.pty", world)
        finally:
            relay.close()
            world.close()
    assert s["outcome"] == "success", out
    # Firmware-measured sample -> command latency: both directions delayed 20..80 ms, plus compute.
    from companion.runlog import read_samples

    lat_ms = np.array([float(r["fw_command_latency_ms"]) for r in read_samples(run)[1:]])
    lat_ms = lat_ms[lat_ms > 0]
    # (wall-clock: one late sample on a host whose cores are busy with other work is the
    # scheduler's, not the link's -- the lockstep twin in test_hil_simtime bounds every sample)
    assert 60 <= np.median(lat_ms) <= 140 and np.percentile(lat_ms, 95) < 200
    assert s["sample_to_command_latency_ms"]["p50"] >= 60


def test_corrupted_and_dropped_bytes_are_discarded_and_the_mission_goes_on(tmp_path):
    with Sitl(tmp_path, lockstep=False) as fw:
        lat, lon = FRAME.to_latlon(10.0, 10.0)
        world = RealtimeWorld(fw, float(lat), float(lon), depth_m=1.5)
        relay = LinkFaults(fw.link_path, tmp_path / "faulty.pty", corrupt=0.0005, drop=0.0005, seed=1)
        try:
            s, run, out = run_mission(tmp_path, tmp_path / "faulty.pty", world)
        finally:
            relay.close()
            world.close()
    # With seed 1 the first drop falls on byte 1,936 and the first corruption on byte 1,959 of the stream.
    assert relay.bytes_relayed > 5000
    assert relay.bytes_corrupted > 0 and relay.bytes_dropped > 0
    assert s["outcome"] == "success", out  # the mission went on
    assert s["bad_frames"] > 0  # the companion saw (and discarded) damaged frames from the firmware
