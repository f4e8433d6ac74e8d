#!/usr/bin/env python3
"""The sim-to-HIL gap: the same start/target pairs flown in the training
simulator and in the loop (firmware SITL + simulated lake + the real
companion process over the pty).

    python hil_tests/soak.py --policy models/default.onnx --maps data/maps/test --missions 20 --json OUT

Mission k flies test map k (mod the maps) with the simulator's own episode
sampler and seed k, so both sides fly identical start/target pairs. The loop
injects the deployment effects the policy's world config names, as the
simulator drew them for that episode (current, thruster gains, echosounder
noise; link latency and jitter and echosounder dropouts from the same
distributions). On simulated time (default) a mission takes a few seconds; with
--clock real about a minute.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import json
import re
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from lockstep import Faults  # noqa: E402
from mission import pick_episode, run  # noqa: E402

from companion.cliargs import existing_dir, existing_file, int_at_least, number, onnx_policy, writable_output  # noqa: E402
from companion.escape import MISSION_DEFAULT  # noqa: E402
from companion.policy import OnnxPolicy  # noqa: E402
from training.analysis.compare import mcnemar_p as exact_mcnemar_p  # noqa: E402
from training.sim.config import WorldConfig  # noqa: E402
from training.analysis.evaluate import merge_config  # noqa: E402
from training.sim.mapset import MapSet  # noqa: E402
from training.sim.world import SUCCESS, BoatWorld  # noqa: E402

MISSION_S = 80.0  # the simulator's timeout: 400 steps of 0.2 s


def simulate(
    policy: OnnxPolicy,
    one: MapSet,
    seed: int,
    randomization: str | None = None,
    slew_per_s: float | None = None,
    supervisor: bool = False,
    gnss_noise_m: float | None = None,
    mission_s: float | None = None,
) -> tuple[bool, Faults]:
    """The simulator's outcome for the episode `pick_episode(one, 0, seed)` draws,
    and that episode's deployment effects as faults for the loop to inject (the
    same current, thruster gains and echosounder noise; latency and dropouts
    with the same distribution). `slew_per_s`: the simulator's thruster slew
    limit (the firmware's SLEW), None: as in the policy's world config.
    `supervisor`: an echosounder reading beyond the depth limits ends the
    episode as a failure, as the companion's supervisor stops the boat on one
    (the simulator otherwise judges only the true depth under the boat).
    `gnss_noise_m`: the GNSS position error on both sides, None: as the
    randomization says. `mission_s`: the episode's time limit (default
    MISSION_S, the simulator's 400 steps)."""
    cfg = dict(policy.world_config or {})
    cfg.update({"maps_dir": "unused", "max_maps": None})
    cfg["escape"] = dataclasses.asdict(MISSION_DEFAULT)  # as the loop's companion flies (its missions name no escape)
    cfg["max_steps"] = int(round((mission_s or MISSION_S) / float(cfg.get("dt_s", 0.2))))
    if randomization:
        cfg["randomization"] = randomization  # "deployment": what the boat sees, whatever the policy trained in
    if gnss_noise_m is not None:
        cfg = merge_config(cfg, {"randomization": {"gnss_noise_m": float(gnss_noise_m)}})
    if slew_per_s is not None:
        cfg["mixer"] = dict(cfg.get("mixer") or {}, slew_per_s=float(slew_per_s))
    _, start, target, heading, _ = pick_episode(one, 0, seed)
    w = BoatWorld(1, cfg, seed=seed, maps=one)
    w.reset()
    # Same sampler and seed as pick_episode, so this is the same episode.
    assert abs(w.start_xy[0] - start).max() < 1e-9 and abs(w.target_xy[0] - target).max() < 1e-9
    rz = w.cfg.randomization
    faults = Faults(
        latency_s=rz.latency_mean_s,
        jitter_s=rz.latency_jitter_s,
        sbes_noise_m=float(w.sbes_sigma[0]),
        sbes_dropout=rz.sbes_dropout,
        current_xy=(float(w.current_xy[0, 0]), float(w.current_xy[0, 1])) if rz.current_max_mps > 0 else (0.0, 0.0),
        thruster_gain=(float(w.thruster_gain[0, 0]), float(w.thruster_gain[0, 1])),
        # The world's compass error is on the map yaw (counter-clockwise); the compass's on the bearing (clockwise).
        compass_on=not rz.gnss_heading,
        compass_noise_deg=rz.compass_noise_deg,
        compass_bias_deg=-math.degrees(float(w.compass_bias[0])),
        gnss_noise_m=rz.gnss_noise_m,
    )
    task = one.task

    def reading_out_of_limits() -> bool:  # the last valid reading; a dropout keeps the old, already checked, one
        return supervisor and not (task.shore_depth_m <= w.depth_reading[0] <= task.depth_limit_m)

    if reading_out_of_limits():
        return False, faults
    for _ in range(w.cfg.max_steps):
        r = w.step(policy(w.obs), auto_reset=False)
        if reading_out_of_limits():
            return False, faults  # the companion checks the reading before the target
        if r.terminated[0] or r.truncated[0]:
            return bool(r.outcome[0] == SUCCESS), faults
    return False, faults


def _randomization(policy: OnnxPolicy, randomization: str | None, gnss_noise_m: float | None = None) -> dict:
    """The deployment effects the simulator side ran with, field by field."""
    cfg = dict(policy.world_config or {}, maps_dir="unused")
    if randomization:
        cfg["randomization"] = randomization
    if gnss_noise_m is not None:
        cfg = merge_config(cfg, {"randomization": {"gnss_noise_m": float(gnss_noise_m)}})
    return dataclasses.asdict(WorldConfig.from_any(cfg).randomization)


def loop_end(row: dict) -> str:
    """How a loop mission ended, in the few kinds that explain a gap."""
    reason, world = row["hil_reason"], row.get("world_outcome")
    if row["hil_success"]:
        return "success"
    if "beyond the limit" in reason or "too shallow" in reason:
        # The companion's supervisor stops on an echosounder reading; the world judges the true depth.
        return "depth break" if world == "depth_break" else "supervisor stop on a reading (true depth still safe)"
    if "mission timeout" in reason:
        return "mission timeout"
    return reason


def loop_ends(rows: list[dict]) -> dict[str, int]:
    out: dict[str, int] = {}
    for r in rows:
        out[loop_end(r)] = out.get(loop_end(r), 0) + 1
    return dict(sorted(out.items(), key=lambda kv: -kv[1]))


def mcnemar_p(sim: list[bool], hil: list[bool]) -> float:
    """Exact two-sided McNemar test on paired outcomes: how likely discordant
    pairs at least this one-sided are if the loop and the simulator succeed
    equally often. (20 missions cannot pin a gap to 10 points -- a success rate
    over 20 episodes moves by about 11 -- but a loop that systematically loses
    episodes the simulator wins shows here.)"""
    return exact_mcnemar_p(sum(1 for s, h in zip(sim, hil) if s and not h), sum(1 for s, h in zip(sim, hil) if h and not s))


def soak(
    policy_path: Path,
    maps: MapSet,
    missions: int,
    clock: str = "sim",
    log=print,
    randomization: str | None = "deployment",
    fw_params: dict[str, float] | None = None,
    sim_slew: str = "firmware",
    sim_supervisor: bool = False,
    reuse_loop: dict | None = None,
    gnss_noise_m: float | None = None,
    first: int = 0,
    mission_s: float = MISSION_S,
) -> dict:
    """Both sides with the deployment effects on (randomization "deployment", the
    default: the loop always has the boat's view of heading), or with the
    policy's own training world (None). `sim_slew` "firmware" (default): the
    simulator limits the thrusters' slew as the firmware does (its SLEW, from
    `fw_params` or the firmware's default); "policy": as the policy's world config says.
    `sim_supervisor`: the simulator also stops on a reading beyond the limits.
    `reuse_loop`: an earlier result of the same policy, missions and firmware
    parameters: its loop outcomes are taken (the loop does not depend on the
    simulator's options; each mission's effects come from the same episode
    draws) and only the simulator side runs -- seconds instead of minutes.
    `gnss_noise_m`: a GNSS position error (m per coordinate and fix) on both
    sides; None: the randomization's (0 in "deployment").
    `first`: the number of the first mission (missions first .. first +
    missions - 1), to fly more missions than an earlier soak without
    repeating its. `mission_s`: each mission's time, on both sides (the
    simulator's 80 s by default; 600 s is a mission's default on the water)."""
    slew = None
    if sim_slew == "firmware":
        slew = float((fw_params or {}).get("SLEW", firmware_params()["SLEW"]))
    policy = OnnxPolicy(policy_path)
    rows = []
    t0 = time.monotonic()
    old_rows = {r["mission"]: r for r in reuse_loop["rows"]} if reuse_loop is not None else {}
    for k in range(first, first + missions):
        mi = k % maps.n_maps
        one = MapSet([maps.maps[mi]], maps.task)
        sim_ok, faults = simulate(policy, one, seed=k, randomization=randomization, slew_per_s=slew, supervisor=sim_supervisor, gnss_noise_m=gnss_noise_m, mission_s=mission_s)
        if reuse_loop is not None:
            old = old_rows[k]
            assert old["lake"] == one.names[0], (old["lake"], k, one.names[0])
            rows.append(dict(old, sim_success=sim_ok))
            log(f"{k:3d} {old['lake']}: sim {'success' if sim_ok else 'fail':7s} | loop {old['hil_outcome']} ({old['hil_reason']}; world: {old.get('world_outcome')}) [reused]")
            continue
        with tempfile.TemporaryDirectory() as d:
            hil = run("unused", 0, k, Path(policy_path), Path(d), mission_s=mission_s, clock=clock, faults=faults, maps=one, fw_params=fw_params)
        # Success in the loop: the companion reached the target and the world saw no unsafe water first.
        hil_ok = hil["outcome"] == "success" and hil.get("world_outcome", "success") == "success"
        rows.append(
            {
                "mission": k,
                "lake": hil["lake"],
                "geodesic_m": hil["geodesic_m"],
                "sim_success": sim_ok,
                "hil_success": hil_ok,
                "hil_outcome": hil["outcome"],
                "hil_reason": hil["reason"],
                "world_outcome": hil.get("world_outcome"),
                "mission_time_s": hil["summary"].get("mission_time_s"),
                "wall_s": hil["wall_s"],
                "latency_ms": hil["summary"]["sample_to_command_latency_ms"],
                "compute_ms": hil["summary"]["compute_ms"],
            }
        )
        log(f"{k:3d} {hil['lake']}: sim {'success' if sim_ok else 'fail':7s} | loop {hil['outcome']} ({hil['reason']}; world: {hil.get('world_outcome')}) {hil['wall_s']:.1f} s")
    sim = sum(r["sim_success"] for r in rows) / len(rows)
    hil = sum(r["hil_success"] for r in rows) / len(rows)
    agree = sum(r["sim_success"] == r["hil_success"] for r in rows) / len(rows)
    return {
        "missions": len(rows),
        "first_mission": first,
        "mission_s": mission_s,
        "policy": str(policy_path),
        "clock": clock,
        "randomization": _randomization(policy, randomization, gnss_noise_m),
        "firmware_params": dict(fw_params or {}),
        "escape": dataclasses.asdict(MISSION_DEFAULT),  # both sides
        "sim_supervisor": sim_supervisor,
        "loop_reused_from": reuse_loop.get("_path") if reuse_loop is not None else None,
        "sim_slew_per_s": slew if slew is not None else ((policy.world_config or {}).get("mixer") or {}).get("slew_per_s", 0.0),
        "sim_success_rate": sim,
        "hil_success_rate": hil,
        "gap_points": round(100 * (sim - hil), 1),
        "same_outcome_rate": agree,
        "sim_only_successes": sum(1 for r in rows if r["sim_success"] and not r["hil_success"]),
        "loop_only_successes": sum(1 for r in rows if r["hil_success"] and not r["sim_success"]),
        "sim_only_loop_ends": loop_ends([r for r in rows if r["sim_success"] and not r["hil_success"]]),
        "mcnemar_p": round(mcnemar_p([r["sim_success"] for r in rows], [r["hil_success"] for r in rows]), 4),
        "wall_s": round(time.monotonic() - t0, 1),
        "rows": rows,
    }


def firmware_params() -> dict[str, float]:
    """The parameter table's names and defaults, read from the firmware source (the one definition)."""
    src = (HERE.parent / "firmware" / "lib" / "Control" / "src" / "Vehicle.cpp").read_text()
    table = src[src.index("kParamDefs[kParamCount] = {") :]
    rows = re.findall(r'\{"([A-Z_]+)",\s*([-0-9.e]+)f,\s*([-0-9.e]+)f,\s*([-0-9.e]+)f,\s*(?:true|false)\}', table[: table.index("};")])
    return {name: float(default) for name, _lo, _hi, default in rows}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policy", type=onnx_policy, default="models/default.onnx")
    p.add_argument("--maps", type=existing_dir, default="data/maps/test")
    p.add_argument("--missions", type=int_at_least(1), default=20)
    p.add_argument("--first", type=int_at_least(0), default=0, metavar="K", help="fly missions K .. K + missions - 1 (default 0), e.g. 60 after a 60-mission soak")
    p.add_argument("--clock", choices=("sim", "real"), default="sim")
    p.add_argument("--randomization", choices=("deployment", "policy"), default="deployment", help="the simulator side: the deployment world (default) or the policy's training world")
    p.add_argument("--fw-param", action="append", default=[], metavar="NAME=VALUE", help="a firmware parameter for every mission (e.g. SLEW=0); repeatable")
    p.add_argument(
        "--sim-slew",
        choices=("policy", "firmware"),
        default="firmware",
        help="the simulator side's thruster slew limit: the firmware's SLEW (default: the loop's boat has it), or as the policy's world config",
    )
    p.add_argument("--sim-supervisor", action="store_true", help="the simulator side also stops on an echosounder reading beyond the limits, as the companion does")
    p.add_argument("--gnss-noise", type=number(0, 10), metavar="M", help="a GNSS position error (m, per coordinate and fix) on both sides; default: the randomization's (none)")
    p.add_argument("--mission-s", type=number(0, 36000, lo_open=True), default=MISSION_S, metavar="S", help=f"each mission's time on both sides (default {MISSION_S:g} s, the simulator's episode; a mission on the water has 600)")
    p.add_argument("--reuse-loop", type=existing_file, metavar="JSON", help="take the loop outcomes from this earlier result (same policy, missions, firmware parameters); run only the simulator")
    p.add_argument("--json", type=writable_output)
    a = p.parse_args(argv)
    if not a.mission_s > 0:
        p.error(f"--mission-s {a.mission_s}: must be > 0")
    if a.missions < 1 or a.first < 0:
        p.error(f"--missions {a.missions} --first {a.first}: need at least one mission and a first mission number >= 0")
    fw_params = {}
    for item in a.fw_param:
        name, sep, value = item.partition("=")
        try:
            fw_params[name.strip().upper()] = float(value)
        except ValueError:
            sep = ""
        if not sep or not name.strip():
            p.error(f"--fw-param {item!r}: expected NAME=VALUE with a number, e.g. SLEW=0")
    known = list(firmware_params())
    for name in fw_params:
        if name not in known:
            p.error(f"--fw-param {name}: the firmware has no such parameter (it has {', '.join(known)})")
    reuse = None
    if a.reuse_loop:
        reuse = json.loads(Path(a.reuse_loop).read_text())
        reuse["_path"] = a.reuse_loop
        same = {"policy": str(Path(a.policy)), "clock": a.clock, "firmware_params": fw_params, "gnss_noise_m": a.gnss_noise or 0.0, "mission_s": a.mission_s}
        theirs = {
            "policy": reuse.get("policy"),
            "clock": reuse.get("clock"),
            "firmware_params": reuse.get("firmware_params", {}),
            "gnss_noise_m": (reuse.get("randomization") or {}).get("gnss_noise_m", 0.0),
            "mission_s": reuse.get("mission_s", MISSION_S),
        }
        have = {r["mission"] for r in reuse.get("rows", [])}
        if same != theirs or not set(range(a.first, a.first + a.missions)) <= have:
            p.error(f"--reuse-loop {a.reuse_loop}: made with {theirs} and missions {min(have, default=0)}-{max(have, default=-1)}; "
                    f"this run is {same} with missions {a.first}-{a.first + a.missions - 1}")
    res = soak(
        Path(a.policy),
        MapSet.from_dir(a.maps),
        a.missions,
        a.clock,
        randomization=None if a.randomization == "policy" else "deployment",
        fw_params=fw_params,
        sim_slew=a.sim_slew,
        sim_supervisor=a.sim_supervisor,
        reuse_loop=reuse,
        gnss_noise_m=a.gnss_noise,
        first=a.first,
        mission_s=a.mission_s,
    )
    print(json.dumps({k: v for k, v in res.items() if k != "rows"}, indent=2))
    if a.json:
        Path(a.json).parent.mkdir(parents=True, exist_ok=True)
        Path(a.json).write_text(json.dumps(res, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
