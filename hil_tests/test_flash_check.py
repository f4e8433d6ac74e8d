"""tools/flash.py's post-flash check (heartbeat of our dialect) against the SITL over its pty."""

import os
import pty
import subprocess
import sys

from sitl import ROOT, Sitl

FLASH = ROOT / "tools" / "flash.py"


def test_check_only_finds_the_boat_heartbeat(tmp_path):
    with Sitl(tmp_path, lockstep=False) as fw:
        r = subprocess.run([sys.executable, str(FLASH), "--check-only", "--port", str(fw.link_path), "--timeout", "5"], capture_output=True, text=True, timeout=30)
    assert r.returncode == 0, r.stderr
    assert "heartbeat from system 1 (surface boat" in r.stdout


def test_check_only_fails_clearly_when_nothing_answers():
    master, slave = pty.openpty()
    try:
        r = subprocess.run([sys.executable, str(FLASH), "--check-only", "--port", os.ttyname(slave), "--timeout", "1.5"], capture_output=True, text=True, timeout=30)
    finally:
        os.close(master)
        os.close(slave)
    assert r.returncode == 1
    assert "no heartbeat" in r.stderr and "baud rate" in r.stderr


def test_flashing_writes_boot_app0_with_the_other_images_and_names_what_is_missing(tmp_path):
    sys.path.insert(0, str(ROOT / "tools"))
    import flash

    build = tmp_path / "esp32dev"
    build.mkdir()
    for name in ("bootloader.bin", "partitions.bin", "firmware.bin"):
        (build / name).write_bytes(b"\xe9")
    boot = tmp_path / "boot_app0.bin"
    try:
        flash.flash_parts(build / "firmware.bin", boot)
        raise AssertionError("flashed without boot_app0.bin")
    except SystemExit as e:
        assert "boot_app0.bin" in str(e)
    boot.write_bytes(b"\xff")
    parts = dict(flash.flash_parts(build / "firmware.bin", boot))
    assert parts == {"0x1000": build / "bootloader.bin", "0x8000": build / "partitions.bin", "0xe000": boot, "0x10000": build / "firmware.bin"}
