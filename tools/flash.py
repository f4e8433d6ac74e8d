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
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "companion"))


def boot_app0_default() -> Path:
    """Where PlatformIO keeps the Arduino framework's boot_app0.bin (PLATFORMIO_CORE_DIR or ~/.platformio)."""
    core = Path(os.environ.get("PLATFORMIO_CORE_DIR", Path.home() / ".platformio"))
    return core / "packages" / "framework-arduinoespressif32" / "tools" / "partitions" / "boot_app0.bin"


def flash_parts(image: Path, boot_app0: Path) -> list[tuple[str, Path]]:
    """The images and offsets `pio run -t upload` writes for esp32dev: the bootloader, the partition
    table, boot_app0 (otadata: without it a chip whose otadata points at ota_1 keeps booting
    its old firmware) and the application. Missing ones are named, not skipped."""
    build = image.parent
    parts = [("0x1000", build / "bootloader.bin"), ("0x8000", build / "partitions.bin"), ("0xe000", boot_app0), ("0x10000", image)]
    missing = [str(path) for _, path in parts if not path.is_file()]
    if missing:
        raise SystemExit(
            "cannot flash, missing: " + ", ".join(missing) + " (build with `pio run -e esp32dev`; boot_app0.bin comes with the "
            "Arduino framework PlatformIO installs, or pass --boot-app0)"
        )
    return parts


def flash(port: str, image: Path, baud: int, boot_app0: Path) -> None:
    if not image.is_file():
        raise SystemExit(f"{image}: no firmware image; build it with `pio run -e esp32dev`")
    args = [sys.executable, "-m", "esptool", "--chip", "esp32", "--port", port, "--baud", str(baud), "write_flash"]
    for offset, path in flash_parts(image, boot_app0):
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
    p.add_argument("--boot-app0", type=Path, default=None, help="otadata image written at 0xe000 (default: PlatformIO's Arduino framework copy)")
    p.add_argument("--flash-baud", type=int_at_least(9600), default=460800, help="esptool's baud rate (921600 fails on some CH340 boards)")
    p.add_argument("--link-baud", type=int_at_least(9600), default=921600, help="the companion link's baud rate (Board.h)")
    p.add_argument("--timeout", type=number(0, 600, lo_open=True), default=10.0, help="seconds to wait for the firmware's heartbeat")
    p.add_argument("--check-only", action="store_true")
    a = p.parse_args(argv)
    if not a.check_only:
        flash(a.port, a.image, a.flash_baud, a.boot_app0 or boot_app0_default())
    if not wait_heartbeat(a.port, a.link_baud, a.timeout):
        print(f"no heartbeat on {a.port} within {a.timeout:.0f} s: check the port, the baud rate and the power", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
