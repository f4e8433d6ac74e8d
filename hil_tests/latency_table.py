#!/usr/bin/env python3
"""Scenario table for the README: outcome and the firmware-measured
sample -> command latency of the real companion over a clean or faulty link.

    python hil_tests/latency_table.py
"""

import argparse
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE), str(HERE.parent / "companion" / "tests")]

from companion.geo import LocalFrame  # noqa: E402
from linkfault import LinkFaults  # noqa: E402
from sitl import RealtimeWorld, Sitl  # noqa: E402
from test_link_faults import run_mission  # noqa: E402

SCENARIOS = [
    ("clean link", {}),
    ("latency 50 ± 30 ms each way", {"latency_s": 0.05, "jitter_s": 0.03}),
    ("0.05 % bytes corrupted + 0.05 % dropped", {"corrupt": 0.0005, "drop": 0.0005, "seed": 1}),
]


def main(argv=None) -> int:
    argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter).parse_args(argv)
    frame = LocalFrame(46.0, 11.0)
    print("| scenario | injected | outcome | sample→command latency p50 / p95 / p99 (ms) | damaged frames seen |")
    print("|---|---|---|---|---|")
    for name, faults in SCENARIOS:
        with tempfile.TemporaryDirectory() as d:
            tmp = Path(d)
            with Sitl(tmp, lockstep=False) as fw:
                lat, lon = frame.to_latlon(10.0, 10.0)
                world = RealtimeWorld(fw, float(lat), float(lon), depth_m=1.5)
                relay = LinkFaults(fw.link_path, tmp / "faulty.pty", **faults)
                try:
                    s, _, _ = run_mission(tmp, tmp / "faulty.pty", world, seconds_before_target=8.0)
                finally:
                    relay.close()
                    world.close()
            lat_ms = s["sample_to_command_latency_ms"]
            print(f"| {name} | {faults or 'none'} | {s['outcome']} ({s['reason']}) | {lat_ms['p50']} / {lat_ms['p95']} / {lat_ms['p99']} | {s['bad_frames']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
