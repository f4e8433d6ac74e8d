"""The firmware SITL binary over a real pty, time in lockstep: sampling, arming and failsafes."""

import pytest

from companion import dialect
from companion.vectors import SIGNING_KEY
from sitl import Sitl, nmea

GGA = nmea("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,")
TICK_US = 200_000  # LOOP_HZ = 5
FRAME_US = 20_000  # the 50 Hz output task: failsafes are checked on every frame


class Companion:
    """The companion's side, speaking the dialect with pymavlink's generated module."""

    def __init__(self, port, sign=False):
        self.mod = dialect.load()
        self.port = port
        self.mav = self.mod.MAVLink(None, srcSystem=255, srcComponent=191)
        self.mav.robust_parsing = True
        if sign:
            self.mav.signing.secret_key = SIGNING_KEY
            self.mav.signing.link_id = 0
            self.mav.signing.timestamp = 1
            self.mav.signing.sign_outgoing = True
        self.messages = []

    def send(self, msg):
        self.port.write(msg.pack(self.mav))

    def heartbeat(self):
        self.send(self.mod.MAVLink_heartbeat_message(18, 8, 0, 0, 4, 3))  # ONBOARD_CONTROLLER, INVALID

    def command(self, seq, surge, yaw=0.0):
        self.send(self.mod.MAVLink_asv_command_message(seq, surge, yaw, 1, 1))

    def arm(self, on=True):
        self.send(self.mod.MAVLink_command_long_message(1, 1, 400, 0, 1.0 if on else 0.0, 0, 0, 0, 0, 0, 0))

    def poll(self):
        got = [m for m in (self.mav.parse_buffer(self.port.read()) or []) if m.get_type() != "BAD_DATA"]
        self.messages += got
        return got

    def of(self, kind):
        return [m for m in self.messages if m.get_type() == kind]

    def last_seq(self):
        s = self.of("ASV_SAMPLE")
        return s[-1].seq if s else 0


@pytest.fixture
def fw(tmp_path):
    with Sitl(tmp_path) as s:
        s.gnss_sentences = [GGA]
        yield s


@pytest.fixture
def gcs(fw):
    port = fw.open_companion()
    yield Companion(port)
    port.close()


def drive(fw, gcs, seconds, heartbeat=True, command=True, surge=1.0):
    """Companion behaviour in 10 ms steps: heartbeat at 2 Hz, a command 40 ms after each sample."""
    answered = set()
    for k in range(int(round(seconds / 0.01))):
        fw.advance(0.01)
        gcs.poll()
        if heartbeat and k % 50 == 0:
            gcs.heartbeat()
        s = gcs.of("ASV_SAMPLE")
        if command and s and s[-1].seq not in answered and fw.time_us - s[-1].time_us >= 40_000:
            gcs.command(s[-1].seq, surge)
            answered.add(s[-1].seq)


def get_going(fw, gcs):
    drive(fw, gcs, 1.0, command=False)
    gcs.arm()
    drive(fw, gcs, 1.0)
    acks = gcs.of("COMMAND_ACK")
    assert acks and acks[-1].result == 0, [m.text for m in gcs.of("STATUSTEXT")]
    assert fw.pwm[0] > 1500


def test_sitl_samples_at_the_loop_rate_with_fresh_depth_from_pinged_sounder(fw, gcs):
    drive(fw, gcs, 2.0, command=False)
    s = gcs.of("ASV_SAMPLE")
    assert 9 <= len(s) <= 11
    assert all(b.seq == a.seq + 1 and b.time_us - a.time_us == TICK_US for a, b in zip(s, s[1:]))
    assert fw.sbes_requests >= 18  # a ping every 100 ms
    assert sum(x.depth_fresh for x in s) >= 8 and s[-1].depth_m == pytest.approx(2.0)
    assert s[-1].lat == 481173000 and s[-1].fix_type == 3
    assert gcs.of("HEARTBEAT") and gcs.of("HEARTBEAT")[-1].type == 11  # MAV_TYPE_SURFACE_BOAT
    assert any(d.orientation == 25 for d in gcs.of("DISTANCE_SENSOR"))  # PITCH_270


def test_heartbeat_loss_neutral_no_later_than_one_output_frame_after_the_timeout(fw, gcs):
    get_going(fw, gcs)
    gcs.heartbeat()
    fw.advance(0.001)
    last_hb = fw.time_us
    drive(fw, gcs, 2.5, heartbeat=False)
    neutral = next(t for t, left, right in fw.pwm_log if t > last_hb and left == 1500 and right == 1500)
    assert 1_500_000 < neutral - last_hb <= 1_500_000 + FRAME_US
    assert "Failsafe: companion heartbeat lost" in [m.text for m in gcs.of("STATUSTEXT")]


def test_command_loss_neutral_no_later_than_one_output_frame_after_the_timeout(fw, gcs):
    get_going(fw, gcs)
    drive(fw, gcs, 0.3)
    last_cmd = max(m.time_us for m in gcs.of("ASV_SAMPLE")) + 40_000
    drive(fw, gcs, 1.5, command=False)
    neutral = next(t for t, left, right in fw.pwm_log if t > last_cmd and left == 1500)
    assert 500_000 < neutral - last_cmd <= 500_000 + FRAME_US + 10_000  # the command went out 40-50 ms after its sample
    drive(fw, gcs, 1.0)
    assert fw.pwm[0] > 1500  # commands back: driving again
    texts = [m.text for m in gcs.of("STATUSTEXT")]
    assert "Failsafe: commands stale" in texts and "Cleared: commands stale" in texts


def test_sbes_silence_and_gnss_loss_stop_the_boat(fw, gcs):
    get_going(fw, gcs)
    fw.sbes_depth_m = None
    drive(fw, gcs, 1.5)
    assert fw.pwm == (1500, 1500)
    assert gcs.of("ASV_SAMPLE")[-1].failsafe & 16
    fw.sbes_depth_m = 2.0
    fw.gnss_sentences = [nmea("GPGGA,123520,,,,,0,00,99.9,,M,,M,,")]
    drive(fw, gcs, 1.5)
    assert fw.pwm == (1500, 1500) and gcs.of("ASV_SAMPLE")[-1].failsafe & 8


def test_corrupted_bytes_are_dropped_without_a_wrong_command(fw, gcs):
    get_going(fw, gcs)
    drive(fw, gcs, 0.5, surge=0.3)
    steady = fw.pwm
    bad = bytearray(gcs.mod.MAVLink_asv_command_message(gcs.last_seq(), -1.0, 0.0, 1, 1).pack(gcs.mav))
    bad[12] ^= 0xFF
    t_bad = fw.time_us
    gcs.port.write(bytes(bad) + b"\x00\xfd\xff garbage \xfe")
    # The garbage's 0xFD 0xFF opens a MAVLink2 frame of 255 payload bytes that swallows the next
    # commands (1.6 s of them here): the firmware goes "commands stale" (neutral) until the parser
    # finds a good frame again, as any MAVLink parser would.
    # The heartbeats swallowed with them trip the heartbeat failsafe, which latches: the boat stays
    # neutral until the companion arms again (the explicit resume).
    drive(fw, gcs, 3.0, surge=0.3)
    assert all(left >= 1500 and right >= 1500 for t, left, right in fw.pwm_log if t >= t_bad)  # the corrupted "full reverse" never applied
    latched = gcs.of("ASV_SAMPLE")[-1].failsafe >> 8
    assert latched in (0, 2), latched  # at most the heartbeat's latch
    if latched:
        assert fw.pwm == (1500, 1500)
        gcs.arm()
        drive(fw, gcs, 1.0, surge=0.3)
    assert fw.pwm == steady  # and driving again as before
    assert fw.proc.poll() is None


def test_the_link_survives_the_companion_closing_and_reopening_the_port(fw, gcs):
    drive(fw, gcs, 0.5, command=False)
    gcs.port.close()
    fw.advance(0.5)
    gcs.port = fw.open_companion()
    gcs.port.read()
    gcs.messages.clear()
    drive(fw, gcs, 0.6, command=False)
    assert len(gcs.of("ASV_SAMPLE")) >= 2


def test_signing_on_the_sitl_rejects_unsigned_and_accepts_signed(tmp_path):
    with Sitl(tmp_path, signing_key_hex=SIGNING_KEY.hex()) as fw:
        fw.gnss_sentences = [GGA]
        port = fw.open_companion()
        plain = Companion(port)
        drive(fw, plain, 1.0, command=False)
        plain.arm()
        drive(fw, plain, 0.5, command=False)
        assert not plain.of("COMMAND_ACK")  # unsigned: ignored
        signed = Companion(port, sign=True)
        drive(fw, signed, 1.0, command=False)
        signed.arm()
        drive(fw, signed, 0.5, command=False)
        assert signed.of("COMMAND_ACK") and signed.of("COMMAND_ACK")[-1].result == 0
        port.close()


def test_parameters_stored_before_boot_are_in_force_and_the_soak_knows_every_name_and_default(tmp_path):
    """What `soak.py --fw-param SLEW=0` does (mission.run writes params.txt before the SITL
    boots), and the names soak.py checks --fw-param against are the firmware's own."""
    from soak import firmware_params

    (tmp_path / "params.txt").write_text("SLEW 0.0\nFS_CMD_MS 800.0\n")
    with Sitl(tmp_path) as s:
        port = s.open_companion()
        gcs = Companion(port)
        try:
            gcs.send(gcs.mod.MAVLink_param_request_list_message(1, 1))
            for _ in range(50):
                s.advance(0.01)
                gcs.poll()
            values = {m.param_id: m.param_value for m in gcs.of("PARAM_VALUE")}
        finally:
            port.close()
    assert values["SLEW"] == 0.0 and values["FS_CMD_MS"] == 800.0
    defaults = firmware_params()  # what soak.py reads from the firmware source: the names and the defaults in force
    assert {k: v for k, v in values.items() if k not in ("SLEW", "FS_CMD_MS")} == {k: v for k, v in defaults.items() if k not in ("SLEW", "FS_CMD_MS")}
    assert sorted(values) == sorted(defaults)
