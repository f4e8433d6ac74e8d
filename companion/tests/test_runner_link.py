"""MissionRun's reading of the link, over a real pty with frames pymavlink encodes."""

import os
import textwrap
import tty

from companion import dialect
from companion.mission import load_mission
from companion.runner import FIRMWARE_SYSID, MissionRun
from policy_factory import make_policy


def test_a_sample_read_together_with_the_arming_ack_is_not_lost(tmp_path):
    """The firmware's first armed sample can arrive in the same read as the
    COMMAND_ACK the handshake waits for; the mission loop must still get it
    (the lockstep world waits for its command, and a boat would lose a step)."""
    master, slave = os.openpty()
    tty.setraw(slave)
    make_policy(tmp_path / "policy.onnx")
    (tmp_path / "lake.yaml").write_text(
        textwrap.dedent(
            f"""
            link: serial://{os.ttyname(slave)}:921600
            origin: {{lat: 46.0, lon: 11.0}}
            target: {{x: 40.0, y: 40.0}}
            depth_limit_m: 3.0
            geofence: [{{x: 0, y: 0}}, {{x: 50, y: 0}}, {{x: 50, y: 50}}, {{x: 0, y: 50}}]
            policy: policy.onnx
            log_dir: runs
            timeouts: {{connect_s: 5, mission_s: 60}}
            """
        )
    )
    run = MissionRun(load_mission(tmp_path / "lake.yaml"))
    try:
        m = dialect.load()
        fw = m.MAVLink(None, srcSystem=FIRMWARE_SYSID, srcComponent=1)
        ack = fw.command_ack_encode(400, 0).pack(fw)
        sample = fw.asv_sample_encode(2_200_000, 2_150_000, 2_100_000, 11, 460000000, 110000000, 1.5, 0.0, 0.0, 0.9, 0, 1500, 1500, 0, 0, 100, 1, 3, 9).pack(fw)
        os.write(master, ack + sample)  # one write: one read on the companion's side
        got = run._wait_for("COMMAND_ACK", 2.0, lambda msg: msg.command == 400)
        assert got is not None and got.result == 0
        after = run._pump(0.5)
        assert [msg.get_type() for msg in after] == ["ASV_SAMPLE"] and after[0].seq == 11
        assert run._pump(0.05) == []  # and it is handed over once
    finally:
        run.link.close()
        os.close(master)
        os.close(slave)
