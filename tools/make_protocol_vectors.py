#!/usr/bin/env python3
"""Write protocol/vectors/asv_frames.json: golden MAVLink2 frames (fields -> exact bytes).

The frames are packed by the pymavlink module generated from protocol/asv.xml
with fixed sequence numbers and field values; the C++ suite
(firmware/test/test_link.cpp) and the Python suite
(companion/tests/test_protocol.py) both assert them. Regenerate only when the
dialect changes on purpose.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "companion"))

from companion.vectors import build_vectors  # noqa: E402

OUT = ROOT / "protocol" / "vectors" / "asv_frames.json"

if __name__ == "__main__":
    OUT.write_text(json.dumps(build_vectors(), indent=1) + "\n")
    print(f"wrote {OUT}")
