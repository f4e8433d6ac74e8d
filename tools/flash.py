#!/usr/bin/env python3
"""Flash a built firmware image to the ESP32 with esptool, then check that the
board answers with a MAVLink heartbeat of our dialect.

    tools/flash.py --port /dev/ttyUSB0 [--image .pio/build/esp32dev/firmware.bin]
    tools/flash.py --port /dev/ttyUSB0 --check-only      # no flashing, just the heartbeat

Build the image first with `pio run -e esp32dev`. esptool comes from PyPI
(`pip install esptool`).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "companion"))


def flash(port: str, image: Path, baud: int) -> None:
    if not image.is_file():
        raise SystemExit(f"{image}: no firmware image; build it with `pio run -e esp32dev`")
    build = image.parent
    parts = [("0x1000", build / "bootloader.bin"), ("0x8000", build / "partitions.bin"), ("0x10000", image)]
    args = [sys.executable, "-m", "esptool", "--chip", "esp32", "--port", port, "--baud", str(baud), "write_flash"]
    for offset, path in parts:
        if path.is_file():
            args += [offset, str(path)]
    print(" ".join(args))
    subprocess.check_call(args)


def wait_heartbeat(port: str, baud: int, timeout_s: float) -> bool:
    import serial

    from companion import dialect

    mod = dialect.load()
    mav = mod.MAVLink(None)
    mav.robust_parsing = True
    deadline = time.monotonic() + timeout_s
    with serial.Serial(port, baud, timeout=0.2) as s:
        while time.monotonic() < deadline:
            for m in mav.parse_buffer(s.read(512)) or []:
                if m.get_type() == "HEARTBEAT" and m.type == mod.MAV_TYPE_SURFACE_BOAT:
                    print(f"heartbeat from system {m.get_srcSystem()} (surface boat, custom_mode/failsafe flags {m.custom_mode:#x})")
                    return True
    return False


def main(argv=None) -> int:
    from companion.cliargs import int_at_least, number

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--port", required=True)
    p.add_argument("--image", type=Path, default=ROOT / ".pio" / "build" / "esp32dev" / "firmware.bin")
    p.add_argument("--flash-baud", type=int_at_least(9600), default=921600)
    p.add_argument("--link-baud", type=int_at_least(9600), default=921600, help="the companion link's baud rate (Board.h)")
    p.add_argument("--timeout", type=number(0, 600, lo_open=True), default=10.0, help="seconds to wait for the firmware's heartbeat")
    p.add_argument("--check-only", action="store_true")
    a = p.parse_args(argv)
    if not a.check_only:
        flash(a.port, a.image, a.flash_baud)
    if not wait_heartbeat(a.port, a.link_baud, a.timeout):
        print(f"no heartbeat on {a.port} within {a.timeout:.0f} s: check the port, the baud rate and the power", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
