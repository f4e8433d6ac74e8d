"""Golden frames of the dialect: deterministic fields -> exact MAVLink2 bytes.

``build_vectors()`` packs them with the generated pymavlink module; the
committed ``protocol/vectors/asv_frames.json`` must equal its output, and the
firmware's C++ tests pack and parse the same frames.
"""

from __future__ import annotations

from . import dialect

SIGNING_KEY = bytes(range(32))
SIGNING_TIMESTAMP = 1_000_000_000  # 10 us units since 2015-01-01
FIRMWARE = (1, 1)  # system, component (MAV_COMP_ID_AUTOPILOT1)
COMPANION = (255, 191)  # MAV_COMP_ID_ONBOARD_COMPUTER

SAMPLE_FIELDS = {
    "time_us": 123456789,
    "depth_time_us": 123400000,
    "fix_time_us": 123300000,
    "seq": 4242,
    "lat": 461234567,
    "lon": 111234567,
    "depth_m": 2.47,
    "speed_mps": 0.85,
    "course_deg": 271.5,
    "hdop": 0.9,
    "command_latency_us": 41000,
    "pwm_left_us": 1650,
    "pwm_right_us": 1580,
    "failsafe": 0,
    "loop_overruns": 3,
    "depth_confidence": 93,
    "depth_fresh": 1,
    "fix_type": 3,
    "satellites": 11,
    "depth_interval_us": 100250,
    "heading_deg": 87.25,
    "heading_time_us": 123_440_000,
    "heading_calibration": 3,
}
COMMAND_FIELDS = {"sample_seq": 4242, "surge": 0.75, "yaw_rate": -0.25, "target_system": 1, "target_component": 1}
HEARTBEAT_FIELDS = {"type": 11, "autopilot": 0, "base_mode": 128, "custom_mode": 0, "system_status": 4}  # SURFACE_BOAT, GENERIC, ARMED, ACTIVE


def _frame(mod, src, seq, name, fields, sign=False):
    mav = mod.MAVLink(None, srcSystem=src[0], srcComponent=src[1])
    mav.seq = seq
    if sign:
        mav.signing.secret_key = SIGNING_KEY
        mav.signing.link_id = 0
        mav.signing.timestamp = SIGNING_TIMESTAMP
        mav.signing.sign_outgoing = True
    msg = getattr(mav, f"{name.lower()}_encode")(**fields)
    return {"name": name, "system_id": src[0], "component_id": src[1], "seq": seq, "signed": sign, "fields": fields, "hex": msg.pack(mav).hex()}


def build_vectors() -> dict:
    mod = dialect.load()
    return {
        "description": "Golden MAVLink2 frames of protocol/asv.xml. Regenerate with tools/make_protocol_vectors.py; "
        "checked by firmware/test/test_link.cpp and companion/tests/test_protocol.py.",
        "signing": {"key_hex": SIGNING_KEY.hex(), "timestamp": SIGNING_TIMESTAMP, "link_id": 0},
        "frames": [
            _frame(mod, FIRMWARE, 7, "ASV_SAMPLE", SAMPLE_FIELDS),
            _frame(mod, COMPANION, 9, "ASV_COMMAND", COMMAND_FIELDS),
            _frame(mod, FIRMWARE, 10, "HEARTBEAT", HEARTBEAT_FIELDS),
            _frame(mod, COMPANION, 11, "ASV_COMMAND", COMMAND_FIELDS, sign=True),
        ],
    }
