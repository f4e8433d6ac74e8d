#!/usr/bin/env python3
"""Scenario table for the README, on simulated time: the shipped policy flies
one unseen-lake episode per scenario through the whole stack (firmware SITL,
lockstep world, real companion) with a fault injected; prints Markdown.

    python hil_tests/scenario_table.py --policy models/default.onnx --maps data/maps/test --episode 16

Latency is what the firmware measured from each sample to the command naming
it, on its own clock; failsafe times are on that clock too.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from lockstep import Faults  # noqa: E402
from mission import Flight  # noqa: E402

from companion.cliargs import existing_dir, int_at_least, onnx_policy  # noqa: E402
from training.sim.mapset import MapSet  # noqa: E402

T_FAULT_S = 8.0  # firmware seconds after the first command


def neutral_after(world, t_s):
    return next((t for t, left, right in world.pwm_log if t >= t_s and left == right == 1500), None)


def scenario(name, injected, faults=None, event=None):
    return {"name": name, "injected": injected, "faults": faults or Faults(), "event": event}


SCENARIOS = [
    scenario("clean link", "none"),
    scenario("latency and jitter", "50 ± 30 ms per command", Faults(latency_s=0.05, jitter_s=0.03)),
    scenario("heavy latency", "150 ± 50 ms per command", Faults(latency_s=0.15, jitter_s=0.05)),
    scenario("echosounder dropouts", "20 % of pings unanswered", Faults(sbes_dropout=0.2)),
    scenario("noisy echosounder", "σ = 8 cm", Faults(sbes_noise_m=0.08)),
    scenario("water current", "0.1 m/s from the west", Faults(current_xy=(0.1, 0.0))),
    scenario("compass biased", "+8° error, σ 3°", Faults(compass_bias_deg=8.0, compass_noise_deg=3.0)),
    scenario("no compass", "heading from the GNSS course", Faults(compass_on=False)),
    scenario("GNSS position noise", "σ = 5 cm per fix and coordinate", Faults(gnss_noise_m=0.05)),
    scenario("compass silent", f"no readings from t = {T_FAULT_S:g} s", event="compass"),
    scenario("GNSS lost", f"no fix from t = {T_FAULT_S:g} s", event="gnss"),
    scenario("echosounder silent", f"no answers from t = {T_FAULT_S:g} s", event="sbes"),
    scenario("companion killed", f"kill -9 at t = {T_FAULT_S:g} s", event="kill"),
    scenario("companion frozen", f"SIGSTOP at t = {T_FAULT_S:g} s, SIGCONT 3 s later", event="freeze"),
]


def run(sc, maps, k, policy) -> str:
    with tempfile.TemporaryDirectory() as d:
        f = Flight(Path(d), maps, k, sc["faults"], policy=policy)
        w = f.world
        note = ""
        try:
            if sc["event"]:
                w.wait_until(lambda w: w.first_command_at is not None and w.time_s > w.first_command_at + T_FAULT_S or f.proc.poll() is not None, 120)
                t0 = w.time_s
                if f.proc.poll() is not None:
                    note = "mission ended before the fault"
                elif sc["event"] == "gnss":
                    w.faults.gnss_fix = False
                elif sc["event"] == "sbes":
                    w.faults.sbes_on = False
                elif sc["event"] == "compass":
                    w.faults.compass_on = False  # heading_source auto: the GNSS course from then on
                elif sc["event"] in ("kill", "freeze"):
                    os.kill(f.proc.pid, signal.SIGKILL if sc["event"] == "kill" else signal.SIGSTOP)
                    w.wait_until(lambda w: w.time_s > t0 + 3.0, 60)
                    last = w.last_command_at
                    t_n = neutral_after(w, last)
                    note = f"thrusters neutral {t_n - last:.2f} s after the last command" if t_n is not None else "thrusters NOT neutral"
                    bits = [(t, b) for t, b in w.failsafe_log if t >= last]
                    hb = next((t for t, b in bits if b & 2), None)
                    if hb is not None:
                        note += f"; heartbeat failsafe at +{hb - last:.2f} s"
                    if sc["event"] == "freeze":
                        os.kill(f.proc.pid, signal.SIGCONT)
                if sc["event"] in ("gnss", "sbes"):
                    f.proc.wait(60)
                    t_n = neutral_after(w, t0)
                    note = f"thrusters neutral {t_n - t0:.2f} s after the fault" if t_n is not None else "thrusters NOT neutral"
            f.proc.wait(180)
        finally:
            f.close()
        try:
            s = f.summary()
        except (FileNotFoundError, ValueError):
            return f"| {sc['name']} | {sc['injected']} | no summary (companion killed) | – | {note} |"
        if sc["event"] == "compass" and not note:
            from companion.runlog import read_samples

            (run_dir,) = (f.tmp_path / "runs").iterdir()
            after = [r["heading_source"] for r in read_samples(run_dir) if int(r["time_us"]) / 1e6 > t0 + 0.8]
            note = "then heading from " + ", ".join(f"{src} {after.count(src)}" for src in ("compass", "gnss", "dead-reckoned")) + " samples"
        lat = s["sample_to_command_latency_ms"]
        world = "" if w.outcome == "running" else f"; world: {w.outcome.replace('_', ' ')}"
        return f"| {sc['name']} | {sc['injected']} | {s['outcome']} ({s['reason']}{world}) | {lat['p50']} / {lat['p95']} / {lat['p99']} | {note} |"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policy", type=onnx_policy, default="models/default.onnx")
    p.add_argument("--maps", type=existing_dir, default="data/maps/test")
    p.add_argument("--episode", type=int_at_least(0), default=16, help="episode k: test map k, the simulator's sampler with seed k")
    a = p.parse_args(argv)
    maps = MapSet.from_dir(a.maps)
    print("| scenario | injected | outcome | sample→command latency p50 / p95 / p99 (ms) | failsafe timing |")
    print("|---|---|---|---|---|")
    for sc in SCENARIOS:
        print(run(sc, maps, a.episode, Path(a.policy)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
