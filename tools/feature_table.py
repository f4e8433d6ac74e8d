#!/usr/bin/env python3
"""A Markdown table of belief settings from `python -m training probe-error` JSON files.

    python tools/feature_table.py training/results/belief_features/policy_val.json \\
        training/results/belief_features/weave_val.json > training/results/belief_features/README_table.md

One row per belief setting (``by_setting``; the world's own belief as ``world``,
the plane fit as ``plane``), per file: the correlation of each direction's
gradient with the true one (forward / backward / left / right), the
regression slope of the forward estimate on the truth, and the forward and
left correlations near an edge. Exit 2 with one line on a bad file.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

DIRS = ("forward", "backward", "left", "right")


def rows(res: dict) -> list[tuple[str, dict, dict]]:
    out = [("world (the policy's own belief)", res["by_baseline"]["world"], {})]
    for name, entry in res.get("by_setting", {}).items():
        out.append((name, entry, entry.get("settings", {})))
    if "plane" in res:
        out.append(("plane fit (gp_plane's extra input)", res["plane"], {}))
    return out


def fmt(v) -> str:
    return "–" if v is None else f"{v:.2f}"


def table(path: Path, res: dict) -> str:
    lines = [
        f"### {path.name}: driver `{res.get('driver', 'policy')}`, `{Path(res['policy']).name}`, {res['maps_dir']}, {res['boats']} boats x {res['steps']} steps",
        "",
        "| setting | overrides | corr f / b / l / r | slope f | corr near an edge f / l | samples |",
        "|---|---|---|---|---|---|",
    ]
    for name, e, over in rows(res):
        corr = " / ".join(fmt(e.get(f"corr_{d}")) for d in DIRS)
        edge = e.get("near_edge", {})
        over_s = ", ".join(f"{k}={v}" for k, v in over.items()) or "–"
        lines.append(f"| {name} | {over_s} | {corr} | {fmt(e.get('slope_forward'))} | {fmt(edge.get('corr_forward'))} / {fmt(edge.get('corr_left'))} | {e.get('samples', 0)} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("json", nargs="+", type=Path, help="probe-error --json outputs")
    a = ap.parse_args(argv)
    parts = []
    for p in a.json:
        try:
            res = json.loads(p.read_text())
            parts.append(table(p, res))
        except (OSError, ValueError, KeyError, TypeError) as e:
            print(f"feature_table: {p}: {type(e).__name__}: {e}", file=sys.stderr)
            return 2
    print("\n".join(parts), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
