"""Why the new belief's `gp` seed plateaus: where it fails, paired with the earlier belief's seed.

Two policies' `evaluate --paired` episode files on the same unseen-lake episodes
(the same seed, maps and starts), split by how far the way round is from the
straight line (start geodesic / straight distance) and by outcome; plus the
tracks of both on the lakes where the new one loses most (PNG, one row each).

    PYTHONPATH=training:companion .venv/bin/python training/experiments/plateau_anatomy.py \\
        --new training/results/runs_in_progress/gp__paper__0__20261218-133023/eval_test.episodes.csv \\
        --old training/results/anatomy/gp_seed0_test.episodes.csv \\
        --new-policy training/results/runs_in_progress/gp__paper__0__20261218-133023/policy.onnx \\
        --old-policy models/gp_seed0.onnx --out training/results/plateau
"""

from __future__ import annotations

import argparse
import collections
import csv
import json
import math
from pathlib import Path

BINS = ((1.0, 1.1), (1.1, 1.3), (1.3, 1.6), (1.6, 99.0))


def _load(path: str) -> dict:
    return {(r["map_index"], r["start_x"], r["start_y"], r["target_x"], r["target_y"]): r for r in csv.DictReader(open(path))}


def anatomy(new_csv: str, old_csv: str) -> dict:
    new, old = _load(new_csv), _load(old_csv)
    keys = sorted(set(new) & set(old))
    if not keys:
        raise SystemExit("the two episode files share no episode (same seed, maps and --paired?)")

    def ratio(k):
        r = new[k]
        straight = math.dist((float(r["start_x"]), float(r["start_y"])), (float(r["target_x"]), float(r["target_y"])))
        return float(r["start_geodesic_m"]) / max(straight, 1e-6)

    rows = []
    for lo, hi in BINS:
        ks = [k for k in keys if lo <= ratio(k) < hi]
        if not ks:
            continue
        row = {"detour": f"{lo:g}-{hi:g}" if hi < 99 else f">= {lo:g}", "episodes": len(ks)}
        for name, d in (("old", old), ("new", new)):
            c = collections.Counter(d[k]["outcome"] for k in ks)
            row[name] = {o: round(c[o] / len(ks), 3) for o in ("success", "timeout", "depth_break")}
        rows.append(row)
    pairs = collections.Counter(f"{old[k]['outcome']} -> {new[k]['outcome']}" for k in keys)
    timeouts = [new[k] for k in keys if new[k]["outcome"] == "timeout"]
    ends = sorted(float(r["end_geodesic_m"]) for r in timeouts)
    lost_maps = collections.Counter(k[0] for k in keys if old[k]["outcome"] == "success" and new[k]["outcome"] != "success")
    return {
        "episodes": len(keys),
        "by_detour": rows,
        "pairs": dict(sorted(pairs.items())),
        "new_timeouts": {
            "count": len(timeouts),
            "end_geodesic_m_median": round(ends[len(ends) // 2], 1) if ends else None,
            "start_geodesic_m_median": round(sorted(float(r["start_geodesic_m"]) for r in timeouts)[len(timeouts) // 2], 1) if timeouts else None,
            "receding_steps_median": sorted(int(r["receding_steps"]) for r in timeouts)[len(timeouts) // 2] if timeouts else None,
        },
        "maps_lost_most": [int(m) for m, _ in lost_maps.most_common(3)],
    }


def tracks(new_policy: str, old_policy: str, maps: list[int], out: Path) -> Path:
    from PIL import Image

    from training.analysis.report import plot_trajectories

    panels = []
    for m in maps:
        for name, p in (("new", new_policy), ("old", old_policy)):
            png = out / f"_tracks_{m}_{name}.png"
            plot_trajectories(p, "data/maps/test", png, map_index=m, boats=8, seed=1)
            panels.append(png)
    imgs = [Image.open(p) for p in panels]
    w, h = imgs[0].width, imgs[0].height
    sheet = Image.new("RGB", (2 * w, h * len(maps)), "white")
    for i, im in enumerate(imgs):
        sheet.paste(im, ((i % 2) * w, (i // 2) * h))
    path = out / "tracks_new_vs_old.png"
    sheet.save(path)
    for p in panels:
        p.unlink()
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--new", required=True)
    ap.add_argument("--old", required=True)
    ap.add_argument("--new-policy")
    ap.add_argument("--old-policy")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    res = anatomy(a.new, a.old)
    (out / "anatomy.json").write_text(json.dumps(res, indent=1) + "\n")
    print(json.dumps(res, indent=1))
    if a.new_policy and a.old_policy:
        print(tracks(a.new_policy, a.old_policy, res["maps_lost_most"][:2], out))


if __name__ == "__main__":
    main()
