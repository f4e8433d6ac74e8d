"""Compare policies on the same episodes: paired differences and their uncertainty.

    python -m training evaluate --policy A.onnx --maps data/maps/val --paired --json a.json
    python -m training evaluate --policy B.onnx --maps data/maps/val --paired --json b.json
    python -m training compare a.json b.json [c.json ...]

Every policy after the first is compared with the first, episode by episode
(the ``.episodes.csv`` beside each JSON): the difference in success and in
depth-break rate, its 95 % interval from the per-episode differences, and
McNemar's exact test on the episodes where exactly one of the two succeeded.
With unpaired evaluations the two policies meet different episodes, and the
easy and hard episodes they happened to draw swamp a two-point difference;
on the same episodes that noise cancels. Refuses files whose episodes are not
the same (another map, start or target in any row).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

OUTCOMES = ("success", "depth_break", "timeout", "left_map")


def episodes_csv(path: str | Path) -> Path:
    """The episode table of an evaluation: the file itself, or the CSV beside its JSON."""
    p = Path(path)
    if p.suffix == ".json":
        p = p.with_suffix(".episodes.csv")
    if not p.is_file():
        raise FileNotFoundError(f"{path}: no episode table ({p}); run evaluate with --json")
    return p


def load_episodes(path: str | Path) -> dict:
    p = episodes_csv(path)
    try:
        with open(p, newline="") as f:
            rows = list(csv.DictReader(f))
    except UnicodeDecodeError:
        raise ValueError(f"{p}: not a text CSV (an evaluate --json output's .episodes.csv)") from None
    if not rows:
        raise ValueError(f"{p}: no episodes")
    need = ("map_index", "start_x", "start_y", "target_x", "target_y", "outcome")
    missing = [k for k in need if k not in rows[0]]
    if missing:
        raise ValueError(f"{p}: not an evaluate episode table (missing {', '.join(missing)})")
    return {
        "path": str(p),
        "where": np.array([[float(r[k]) for k in need[:5]] for r in rows]),
        "outcome": np.array([r["outcome"] for r in rows]),
        "length": np.array([int(r["length"]) for r in rows]) if "length" in rows[0] else None,
    }


def check_paired(a: dict, b: dict) -> None:
    if len(a["outcome"]) != len(b["outcome"]):
        raise ValueError(f"{b['path']}: {len(b['outcome'])} episodes, {a['path']} has {len(a['outcome'])}: not the same episodes")
    off = np.flatnonzero(np.abs(a["where"] - b["where"]).max(axis=1) > 1e-3)
    if off.size:
        raise ValueError(
            f"{b['path']}: {off.size} of {len(a['outcome'])} episodes differ from {a['path']} (first: row {off[0]}) in map, start or target;"
            " evaluate both with --paired and the same --maps, --seed, --episodes and world"
        )


def mcnemar_p(only_a: int, only_b: int) -> float:
    """Two-sided exact McNemar p-value: under no difference each discordant
    episode is a fair coin's toss between the two policies."""
    m = only_a + only_b
    if m == 0:
        return 1.0
    k = min(only_a, only_b)
    tail = sum(math.comb(m, i) for i in range(k + 1))
    return min(1.0, 2 * tail / 2**m)


def paired_difference(a: np.ndarray, b: np.ndarray) -> dict:
    """``b - a`` of two 0/1 vectors over the same episodes."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    n = len(a)
    d = b - a
    se = float(d.std(ddof=1) / math.sqrt(n)) if n > 1 else float("nan")
    pa, pb = a.mean(), b.mean()
    se_unpaired = math.sqrt(pa * (1 - pa) / n + pb * (1 - pb) / n)
    only_a, only_b = int(((a == 1) & (b == 0)).sum()), int(((a == 0) & (b == 1)).sum())
    return {
        "a": float(pa),
        "b": float(pb),
        "difference": float(d.mean()),
        "ci95": [float(d.mean() - 1.96 * se), float(d.mean() + 1.96 * se)],
        "se": se,
        "se_if_unpaired": se_unpaired,
        "only_a": only_a,
        "only_b": only_b,
        "mcnemar_p": mcnemar_p(only_a, only_b),
    }


def compare(paths: list[str | Path]) -> list[dict]:
    if len(paths) < 2:
        raise ValueError("compare: give at least two evaluations (the first is the reference)")
    base = load_episodes(paths[0])
    out = []
    for p in paths[1:]:
        other = load_episodes(p)
        check_paired(base, other)
        row = {"reference": base["path"], "policy": other["path"], "episodes": int(len(base["outcome"]))}
        for name in ("success", "depth_break"):
            row[name] = paired_difference(base["outcome"] == name, other["outcome"] == name)
        out.append(row)
    return out


def markdown(rows: list[dict]) -> str:
    def pct(x):
        return f"{100 * x:.1f}"

    lines = [
        f"reference: `{rows[0]['reference']}` ({rows[0]['episodes']} paired episodes)",
        "",
        "| policy | success | Δ success (95 % CI) | won / lost | McNemar p | depth breaks | Δ breaks (95 % CI) | McNemar p |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        s, d = r["success"], r["depth_break"]
        lines.append(
            f"| `{r['policy']}` | {pct(s['a'])} → {pct(s['b'])} % | {pct(s['difference']):>5} ({pct(s['ci95'][0])} … {pct(s['ci95'][1])}) |"
            f" {s['only_b']} / {s['only_a']} | {s['mcnemar_p']:.3f} | {pct(d['a'])} → {pct(d['b'])} % |"
            f" {pct(d['difference'])} ({pct(d['ci95'][0])} … {pct(d['ci95'][1])}) | {d['mcnemar_p']:.3f} |"
        )
    s = rows[0]["success"]
    lines += ["", f"(standard error of the first row's success difference: {100 * s['se']:.1f} points paired, {100 * s['se_if_unpaired']:.1f} had the episodes been drawn apart)"]
    return "\n".join(lines) + "\n"


def write_json(rows: list[dict], path: str | Path) -> None:
    from companion.atomic import write_text_atomic

    write_text_atomic(path, json.dumps(rows, indent=2) + "\n")
