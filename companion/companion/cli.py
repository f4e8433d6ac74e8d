"""``companion`` — the program on the boat's Raspberry Pi.

    companion check lake.yaml          validate a mission: exit 0, or 2 with one line per problem
    companion run --mission lake.yaml  run it
"""

from __future__ import annotations

import argparse
import sys


def cmd_check(a) -> int:
    from .mission import MissionError, load_mission

    try:
        m = load_mission(a.mission)
    except MissionError as e:
        for p in e.problems:
            print(f"{a.mission}: {p}", file=sys.stderr)
        return 2
    print(f"{a.mission}: ok (link {m.link.url}, target ({m.target_xy[0]:.1f}, {m.target_xy[1]:.1f}) m, L_d {m.depth_limit_m:g} m, policy {m.policy.name})")
    return 0


def cmd_run(a) -> int:
    from .mission import MissionError, load_mission
    from .runner import run_mission

    try:
        m = load_mission(a.mission)
    except MissionError as e:
        for p in e.problems:
            print(f"{a.mission}: {p}", file=sys.stderr)
        return 2
    summary = run_mission(m)
    print(f"outcome: {summary['outcome']} ({summary['reason']}); run directory: {summary['run_dir']}")
    return 0 if summary["outcome"] == "success" else 1


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="companion", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    c = sub.add_parser("check", help="validate a mission file")
    c.add_argument("mission")
    c.set_defaults(func=cmd_check)
    r = sub.add_parser("run", help="run a mission")
    r.add_argument("--mission", required=True)
    r.set_defaults(func=cmd_run)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
