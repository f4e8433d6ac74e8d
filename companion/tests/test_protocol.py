"""The dialect's golden frames, from the Python side (the C++ side: firmware/test/test_link.cpp)."""

import json
from pathlib import Path

import pytest

from companion import dialect
from companion.vectors import SIGNING_KEY, build_vectors

VECTORS = Path(__file__).resolve().parents[2] / "protocol" / "vectors" / "asv_frames.json"


@pytest.fixture(scope="module")
def mod(tmp_path_factory):
    return dialect.load()


def parse(mod, data: bytes, key: bytes | None = None):
    mav = mod.MAVLink(None)
    mav.robust_parsing = True  # bad frames come back as BAD_DATA, not exceptions
    if key is not None:
        mav.signing.secret_key = key
        mav.signing.link_id = 0
        mav.signing.allow_unsigned_callback = lambda _mav, _msgid: False
    return mav, mav.parse_buffer(data) or []


def test_committed_vectors_are_what_the_dialect_packs(mod):
    assert json.loads(VECTORS.read_text()) == build_vectors(), "protocol changed: run tools/make_protocol_vectors.py and update the C++ side"


def test_each_golden_frame_parses_back_to_its_fields(mod):
    for v in json.loads(VECTORS.read_text())["frames"]:
        _, msgs = parse(mod, bytes.fromhex(v["hex"]), SIGNING_KEY if v["signed"] else None)
        assert len(msgs) == 1, v["name"]
        m = msgs[0]
        assert m.get_type() == v["name"] and m.get_srcSystem() == v["system_id"] and m.get_seq() == v["seq"]
        for k, want in v["fields"].items():
            assert getattr(m, k) == pytest.approx(want, rel=1e-6), (v["name"], k)


def test_signed_frame_is_refused_with_the_wrong_key_and_unsigned_with_signing_on(mod):
    frames = {(v["name"], v["signed"]): bytes.fromhex(v["hex"]) for v in json.loads(VECTORS.read_text())["frames"]}
    _, ok = parse(mod, frames[("ASV_COMMAND", True)], SIGNING_KEY)
    assert len(ok) == 1
    mav, bad = parse(mod, frames[("ASV_COMMAND", True)], bytes(32))
    assert bad == [] or all(m.get_type() == "BAD_DATA" for m in bad)
    _, unsigned = parse(mod, frames[("ASV_COMMAND", False)], SIGNING_KEY)
    assert unsigned == [] or all(m.get_type() == "BAD_DATA" for m in unsigned)


def test_dialect_is_generated_once_and_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    dialect.load.cache_clear()
    try:
        m = dialect.load()
        generated = list(tmp_path.glob("asv-companion/*/asv.py"))
        assert len(generated) == 1 and hasattr(m, "MAVLINK_MSG_ID_ASV_SAMPLE") and m.MAVLINK_MSG_ID_ASV_SAMPLE == 43000
        mtime = generated[0].stat().st_mtime_ns
        dialect.load.cache_clear()
        dialect.load()
        assert generated[0].stat().st_mtime_ns == mtime
    finally:
        dialect.load.cache_clear()
