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
