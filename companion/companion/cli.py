"""``companion`` — the program on the boat's Raspberry Pi.

    companion check lake.yaml          validate a mission: exit 0, or 2 with one line per problem
    companion run --mission lake.yaml  run it
    companion replay RUN_DIR           re-run belief and policy on a run's log
    companion survey RUN_DIR --out map.npz   the bathymetry the boat built
    companion gnss-noise RUN_DIR       the receiver's fix-to-fix position error the log shows
    companion bench --policy P.onnx    per-sample compute and memory
    companion lake merge A.npz B.npz --out lake.npz   one prior map from earlier missions' surveys
    companion lake show lake.npz --png coverage.png   what it knows, as a picture
"""

from __future__ import annotations

import argparse
import sys

from .cliargs import existing_file, int_at_least, number, onnx_policy, run_dir, run_log, new_file, signing_key_file, writable_output


def _mission_or_report(path: str):
    """The validated mission, or None after printing one line per problem."""
    from .mission import MissionError, load_mission

    try:
        return load_mission(path)
    except MissionError as e:
        for p in e.problems:
            print(f"{path}: {p}", file=sys.stderr)
        return None


def cmd_check(a) -> int:
    m = _mission_or_report(a.mission)
    if m is None:
        return 2
    print(f"{a.mission}: ok (link {m.link.url}, target ({m.target_xy[0]:.1f}, {m.target_xy[1]:.1f}) m, L_d {m.depth_limit_m:g} m, policy {m.policy.name})")
    return 0


def cmd_run(a) -> int:
    import signal

    from .runner import run_mission

    # Ctrl-C stops the boat and ends the mission cleanly, also when the program was started with
    # SIGINT ignored (as a non-interactive shell starts its background jobs, and Python keeps that).
    signal.signal(signal.SIGINT, signal.default_int_handler)

    m = _mission_or_report(a.mission)
    if m is None:
        return 2
    summary = run_mission(m)
    print(f"outcome: {summary['outcome']} ({summary['reason']}); run directory: {summary['run_dir']}")
    return 0 if summary["outcome"] == "success" else 1


def cmd_replay(a) -> int:
    import json

    from .offline import replay

    print(json.dumps(replay(a.run_dir, a.policy), indent=2))
    return 0


def cmd_survey(a) -> int:
    import json

    from .offline import survey

    print(json.dumps(survey(a.run_dir, a.out, a.min_confidence), indent=2))
    return 0


def cmd_gnss_noise(a) -> int:
    import json

    from .offline import gnss_noise

    res = gnss_noise(a.run_dir)
    print(json.dumps(res, indent=2))
    print(
        f"per-fix GNSS error ~{100 * res['gnss_noise_m']:.1f} cm per axis: evaluate a policy at it with "
        f"`python -m training evaluate ... --set randomization.gnss_noise_m={res['gnss_noise_m']:g}` "
        "(docs/training.md, 'GNSS position error')",
        file=sys.stderr,
    )
    return 0


def cmd_bench(a) -> int:
    import json

    from .offline import bench

    period = a.period_ms if a.period_ms is not None else (20.0 if a.prior else 0.0)
    res = bench(a.policy, samples=a.samples, prior=a.prior, period_ms=period)
    text = json.dumps(res, indent=2)
    print(text)
    if a.json:
        from .atomic import write_text_atomic

        write_text_atomic(a.json, text + "\n")
    return 0


def _png(lake, path, draw) -> str:
    try:
        return str(draw(lake, path))
    except ImportError:  # matplotlib is optional on the boat
        print("lake: no matplotlib here, so no picture (pip install matplotlib, or draw it on another machine)", file=sys.stderr)
        return ""


def cmd_lake(a) -> int:
    import json

    from .lakememory import LakeMemoryError, coverage_png, load_lake_map, merge_maps, summary

    if a.action == "merge" and not a.out:
        print("error: lake merge needs --out", file=sys.stderr)
        return 2
    try:
        if a.action == "merge":
            lake = merge_maps(a.maps)
            lake.save(a.out)
            res = {"out": a.out, **summary(lake)}
            if a.png:
                res["png"] = _png(lake, a.png, coverage_png)
        else:
            if len(a.maps) != 1:
                print("error: lake show takes one map", file=sys.stderr)
                return 2
            lake = load_lake_map(a.maps[0])
            res = summary(lake)
            if a.png:
                res["png"] = _png(lake, a.png, coverage_png)
    except LakeMemoryError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(json.dumps(res, indent=2))
    return 0


def cmd_status(a) -> int:
    import json

    from .health import InspectError, status

    try:
        print(json.dumps(status(a.link, a.seconds), indent=2))
    except InspectError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    return 0


def cmd_signing(a) -> int:
    import json

    from .health import InspectError, setup_signing

    key = a.key
    if a.new_key:
        import os
        import secrets

        key = secrets.token_bytes(32)
        fd = os.open(a.new_key, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)  # readable by its owner only
        with os.fdopen(fd, "w") as f:
            f.write(key.hex() + "\n")
        print(f"new key in {a.new_key} (keep it: the mission's signing_key names it)", file=sys.stderr)
    try:
        res = setup_signing(a.link, None if a.off else key, a.old_key)
    except InspectError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    print(json.dumps(res, indent=2))
    return 0 if res.get("unsigned_request_answered") is not True else 1


def cmd_calibrate(a) -> int:
    import json

    from .health import InspectError, calibrate_sbes, calibrate_thrusters

    try:
        if a.what == "thrusters":
            res = calibrate_thrusters(a.link, a.min, a.max)
        else:
            res = calibrate_sbes(a.link, a.seconds)
    except InspectError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2 if "not confirmed" in str(e) else 1
    print(json.dumps(res, indent=2))
    return 0 if res.get("verdict", ["ok"]) == ["ok"] else 1


def cmd_bench_test(a) -> int:
    import json

    from .health import InspectError, bench_test

    try:
        res = bench_test(a.link, a.power, a.seconds, confirmed=a.yes)
    except InspectError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2 if "not confirmed" in str(e) or "must be" in str(e) else 1
    print(json.dumps(res, indent=2))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="companion", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    c = sub.add_parser("check", help="validate a mission file")
    c.add_argument("mission")
    c.set_defaults(func=cmd_check)
    r = sub.add_parser("run", help="run a mission")
    r.add_argument("--mission", required=True)
    r.set_defaults(func=cmd_run)
    rp = sub.add_parser("replay", help="re-run belief and policy on a run's log")
    rp.add_argument("run_dir", type=run_dir)
    rp.add_argument("--policy", type=onnx_policy, help="another ONNX policy to compare (default: the one that flew)")
    rp.set_defaults(func=cmd_replay)
    sv = sub.add_parser("survey", help="export the bathymetric map a run built (mean, variance, confidence) + PNG")
    sv.add_argument("run_dir", type=run_dir)
    sv.add_argument("--out", required=True, type=writable_output, help="the .npz to write (the project's map format)")
    sv.add_argument("--min-confidence", type=number(0, 1), default=0.05, help="cells below this confidence are unknown (NaN)")
    sv.set_defaults(func=cmd_survey)
    gn = sub.add_parser("gnss-noise", help="the GNSS fix-to-fix position error a run's log shows (the simulator's gnss_noise_m)")
    gn.add_argument("run_dir", type=run_log)
    gn.set_defaults(func=cmd_gnss_noise)
    st = sub.add_parser("status", help="one screen: link, GNSS fix, echosounder rate and jitter, failsafes, parameters")
    st.add_argument("--link", default="serial:///dev/ttyUSB0:921600")
    st.add_argument("--seconds", type=number(0, 3600, lo_open=True), default=3.0)
    st.set_defaults(func=cmd_status)
    cal = sub.add_parser("calibrate", help="calibration checks against the firmware")
    cal.add_argument("what", choices=["sbes", "thrusters"], help="sbes: echosounder rate, jitter and confidence; thrusters: dead band and endpoints (interactive)")
    cal.add_argument("--min", type=number(800, 2200), default=1100.0, help="thrusters: PWM endpoint for full reverse (us)")
    cal.add_argument("--max", type=number(800, 2200), default=1900.0, help="thrusters: PWM endpoint for full forward (us)")
    cal.add_argument("--link", default="serial:///dev/ttyUSB0:921600")
    cal.add_argument("--seconds", type=number(0, 3600, lo_open=True), default=60.0)
    cal.set_defaults(func=cmd_calibrate)
    bt = sub.add_parser("bench-test", help="props out of the water: spin each thruster at low power, read back the PWM")
    bt.add_argument("--link", default="serial:///dev/ttyUSB0:921600")
    bt.add_argument("--power", type=number(0, 0.3, lo_open=True), default=0.1, help="thrust fraction, at most 0.3")
    bt.add_argument("--seconds", type=number(0, 30, lo_open=True), default=2.0)
    bt.add_argument("--yes", action="store_true", help="confirm the props are out of the water (otherwise you are asked)")
    bt.set_defaults(func=cmd_bench_test)
    sg = sub.add_parser("signing", help="switch MAVLink signing on the firmware on (a key file, stored on the board) or off, and confirm it")
    sg.add_argument("--link", default="serial:///dev/ttyUSB0:921600")
    g = sg.add_mutually_exclusive_group(required=True)
    g.add_argument("--key", type=signing_key_file, help="a file of 64 hex characters (the mission's signing_key file)")
    g.add_argument("--new-key", type=new_file, metavar="FILE", help="make a new random key in FILE (64 hex characters; never overwrites) and use it")
    g.add_argument("--off", action="store_true", help="switch signing off")
    sg.add_argument("--old-key", type=signing_key_file, help="the key the board has now, if signing is on already")
    sg.set_defaults(func=cmd_signing)
    b = sub.add_parser("bench", help="per-sample compute (belief + observation + ONNX) and peak memory")
    b.add_argument("--policy", type=onnx_policy, default="models/default.onnx")
    b.add_argument("--samples", type=int_at_least(100), default=3000, help="samples to time (the first 50 warm up; at least 100)")
    b.add_argument("--json", type=writable_output)
    b.add_argument("--prior", type=existing_file, help="a map of the 50 x 50 m bench area: time the route planner too")
    b.add_argument("--period-ms", type=number(lo=0, hi=1000), help="start a sample every this many ms, as the boat does (every 200): the route's plans run in the time between (default 20 with --prior, else 0: back to back)")
    b.set_defaults(func=cmd_bench)
    lk = sub.add_parser("lake", help="lake memory: merge earlier missions' survey maps of one lake into one prior map, or show one")
    lk.add_argument("action", choices=["merge", "show"])
    lk.add_argument("maps", nargs="+", type=existing_file, help="maps of the lake (companion survey or import-survey output); show: one")
    lk.add_argument("--out", type=writable_output, help="merge: the prior map to write (.npz)")
    lk.add_argument("--png", type=writable_output, help="a picture of the depth and how well each cell is known")
    lk.set_defaults(func=cmd_lake)
    return p


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as e:  # argparse: --help (0) or a bad argument (2, its message printed)
        return e.code if isinstance(e.code, int) else 2
    try:
        return args.func(args)
    except (FileNotFoundError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
