"""MissionRun's reading of the link, over a real pty with frames pymavlink encodes."""

import os
import select
import threading
import time
import tty

from companion import dialect
from companion.mission import load_mission
from companion.runner import FIRMWARE_SYSID, MissionRun
from policy_factory import make_policy


def pty_mission(tmp_path, extra: str = "", geofence: bool = True):
    """A MissionRun on one side of a real pty (the other side, returned first, plays the firmware)."""
    master, slave = os.openpty()
    tty.setraw(slave)
    make_policy(tmp_path / "policy.onnx")
    fence = "geofence: [{x: 0, y: 0}, {x: 50, y: 0}, {x: 50, y: 50}, {x: 0, y: 50}]\n" if geofence else ""
    text = f"link: serial://{os.ttyname(slave)}:921600\norigin: {{lat: 46.0, lon: 11.0}}\ntarget: {{x: 40.0, y: 40.0}}\n"
    text += "depth_limit_m: 3.0\n" + fence + "policy: policy.onnx\nlog_dir: runs\n" + extra
    (tmp_path / "lake.yaml").write_text(text)
    return master, slave, MissionRun(load_mission(tmp_path / "lake.yaml"))


def test_a_sample_read_together_with_the_arming_ack_is_not_lost(tmp_path):
    """The firmware's first armed sample can arrive in the same read as the
    COMMAND_ACK the handshake waits for; the mission loop must still get it
    (the lockstep world waits for its command, and a boat would lose a step)."""
    master, slave, run = pty_mission(tmp_path, 'timeouts: {connect_s: 5, mission_s: 60}\n')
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


def test_a_handshake_longer_than_sample_s_does_not_count_as_silence(tmp_path):
    """The link-loss check (no sample for `sample_s` of wall time) counts from the
    start of the mission loop, not from the program's start: a handshake that took
    longer than sample_s (a loaded machine) must not end the mission before its
    first sample, which may still be on its way."""
    master, slave, run = pty_mission(tmp_path, 'on_link_loss: stop\ntimeouts: {connect_s: 5, mission_s: 60, sample_s: 1.0}\n')
    try:
        m = dialect.load()
        fw = m.MAVLink(None, srcSystem=FIRMWARE_SYSID, srcComponent=1)
        # 10 m east and north of the origin: inside the geofence, far from the target.
        sample = fw.asv_sample_encode(2_200_000, 2_150_000, 2_100_000, 11, 460000898, 110001294, 1.5, 0.0, 0.0, 0.9, 0, 1500, 1500, 0, 0, 100, 1, 3, 9).pack(fw)
        time.sleep(1.3)  # the handshake took longer than sample_s
        writer = threading.Timer(0.3, lambda: os.write(master, sample))
        writer.start()
        t0 = time.monotonic()
        stop = run.loop()
        took = time.monotonic() - t0
        writer.join()
        assert run.last_seq == 11  # the first sample was flown ...
        assert "link lost" in stop.reason and took >= 0.3 + 1.0 - 0.05  # ... and silence counted from it
    finally:
        run.link.close()
        os.close(master)
        os.close(slave)


def test_the_handshake_asks_again_when_a_parameter_answer_is_lost(tmp_path):
    """On a noisy serial line a PARAM_REQUEST_READ or its answer can be lost: the
    handshake asks again (as it re-sends the arming) instead of giving up the mission."""
    master, slave, run = pty_mission(tmp_path, 'timeouts: {connect_s: 5, mission_s: 60}\n', geofence=False)
    m = dialect.load()
    fw = m.MAVLink(None, srcSystem=FIRMWARE_SYSID, srcComponent=1)
    seen = {"PARAM_REQUEST_READ": 0, "PARAM_SET": 0}
    stop = threading.Event()

    def firmware():  # heartbeats; the first LOOP_HZ request goes unanswered
        loop_hz = 5.0
        next_hb = 0.0
        while not stop.is_set():
            if time.monotonic() >= next_hb:
                os.write(master, fw.heartbeat_encode(11, 8, 0, 0, 3).pack(fw))
                next_hb = time.monotonic() + 0.2
            try:
                data = os.read(master, 4096) if select.select([master], [], [], 0.02)[0] else b""
            except OSError:
                return
            for msg in fw.parse_buffer(data) or []:
                kind = msg.get_type()
                if kind in seen:
                    seen[kind] += 1
                if kind == "PARAM_SET":
                    loop_hz = msg.param_value
                if (kind == "PARAM_REQUEST_READ" and seen[kind] >= 2) or kind == "PARAM_SET":
                    os.write(master, fw.param_value_encode(b"LOOP_HZ", loop_hz, 9, 16, 0).pack(fw))
                if kind == "COMMAND_LONG" and msg.command == 400:
                    os.write(master, fw.command_ack_encode(400, 0).pack(fw))

    peer = threading.Thread(target=firmware, daemon=True)
    peer.start()
    try:
        run.handshake()  # raises MissionAbort if it gave up
        assert seen["PARAM_REQUEST_READ"] == 2
    finally:
        stop.set()
        peer.join(2)
        run.link.close()
        os.close(master)
        os.close(slave)


def _fill_to_firmware(slave) -> None:
    """Fill the companion-to-firmware direction of the pty: nobody reads the master side."""
    import fcntl

    fcntl.fcntl(slave, fcntl.F_SETFL, fcntl.fcntl(slave, fcntl.F_GETFL) | os.O_NONBLOCK)
    filled = 0
    try:
        while True:
            filled += os.write(slave, b"\0" * 1024)
    except BlockingIOError:
        pass
    assert filled > 0


def _stalled_write_flight(tmp_path, heartbeat_due: bool):
    """One sample into a mission whose port cannot take a byte; the loop's Stop and the run."""
    master, slave, run = pty_mission(tmp_path, 'on_link_loss: stop\ntimeouts: {connect_s: 1, mission_s: 60, sample_s: 5.0}\n')
    try:
        m = dialect.load()
        fw = m.MAVLink(None, srcSystem=FIRMWARE_SYSID, srcComponent=1)
        _fill_to_firmware(slave)
        sample = fw.asv_sample_encode(2_200_000, 2_150_000, 2_100_000, 11, 460000898, 110001294, 1.5, 0.0, 0.0, 0.9, 0, 1500, 1500, 0, 0, 100, 1, 3, 9).pack(fw)
        os.write(master, sample)
        run.last_heartbeat_sent = time.monotonic()  # the pump's own heartbeat is not due: the sample's handling writes first
        if not heartbeat_due:
            run.heartbeat_fw_us = 2_200_000  # ... and not the sample's either: its command is the first write
        return run.loop(), run
    finally:
        run.link.close()
        os.close(master)
        os.close(slave)


def test_a_command_the_port_cannot_take_is_a_link_loss_not_a_crash(tmp_path):
    """A serial write that times out (the firmware's side stopped reading: a stalled
    USB bridge, a peer frozen under load) raises from inside a sample's handling,
    where only reads were guarded: the mission must treat it as a link loss (and,
    with ``on_link_loss: stop``, end with that reason), not die without a summary.
    Here the sample's heartbeat is the write that fails, before the pilot sees the
    sample: nothing of it is logged."""
    from companion.runlog import read_samples

    stop, run = _stalled_write_flight(tmp_path, heartbeat_due=True)
    assert run.last_seq == 11
    assert stop.outcome == "aborted" and "link lost" in stop.reason and "timeout" in stop.reason.lower()
    assert read_samples(run.log.dir) == []


def test_a_sample_whose_command_cannot_be_written_is_logged_so_the_replay_is_exact(tmp_path):
    """The pilot took the sample in (belief, frames) before its command's write timed
    out: the sample is in the log, as neutral (nothing known to have gone out, and the
    firmware goes neutral on a lost link), the pilot's previous action is neutral too,
    and a replay of the log is exact. (A companion paused inside a write, e.g. by
    SIGSTOP under load, made HIL replays differ by 0.39 before.)"""
    from companion.offline import replay
    from companion.runlog import read_samples

    stop, run = _stalled_write_flight(tmp_path, heartbeat_due=False)
    assert stop.outcome == "aborted" and "timeout" in stop.reason.lower()
    rows = read_samples(run.log.dir)
    assert [int(r["seq"]) for r in rows] == [11]
    assert float(rows[0]["action_u"]) == 0.0 and float(rows[0]["action_w"]) == 0.0
    assert run.pilot.prev_action.tolist() == [[0.0, 0.0]]
    assert "command for sample 11 not sent" in (run.log.dir / "events.log").read_text()
    assert replay(run.log.dir)["samples"] == 1


def test_the_serial_port_opens_without_asserting_dtr_or_rts():
    """pyserial asserts DTR and RTS on open by default; on an ESP32 DevKit they drive
    EN and GPIO0 through the auto-program circuit, so a companion reconnecting would
    reset the boat. The link opens the port with both released (pyserial on a real pty)."""
    import serial

    from companion.link import SerialTransport, open_serial

    master, slave = os.openpty()
    try:
        default = serial.Serial(os.ttyname(slave), 921600, timeout=0)
        assert default.dtr and default.rts  # what the link must not do
        default.close()
        port = open_serial(os.ttyname(slave), 921600)
        assert port.is_open and port.dtr is False and port.rts is False and not port.dsrdtr and not port.rtscts
        port.close()
        t = SerialTransport(os.ttyname(slave), 921600)
        assert t.port.dtr is False and t.port.rts is False
        os.write(master, b"\xfd")
        deadline = time.monotonic() + 2.0
        got = b""
        while not got and time.monotonic() < deadline:
            got = t.read()
        assert got == b"\xfd"  # and it is a working link
        t.close()
    finally:
        os.close(master)
        os.close(slave)
