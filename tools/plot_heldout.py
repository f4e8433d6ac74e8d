#!/usr/bin/env python3
"""Held-out success during training, several runs on one plot.

    python tools/plot_heldout.py --out curve.png RUN_DIR[=LABEL] RUN_DIR[=LABEL] ...

Each RUN_DIR holds the ``eval.csv`` a training run writes (the 200 fixed
held-out episodes on the validation lakes every 50 k transitions), so runs
are compared on the same episodes at equal budgets. Exit 2 on a bad input.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path


def read_curve(run: Path) -> tuple[list[float], list[float], list[float]]:
    with open(run / "eval.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or not {"timesteps", "success_rate", "depth_break_rate"} <= set(rows[0]):
        raise ValueError(f"{run / 'eval.csv'}: not a training run's held-out log")
    return [int(r["timesteps"]) / 1e6 for r in rows], [100 * float(r["success_rate"]) for r in rows], [100 * float(r["depth_break_rate"]) for r in rows]


def main(argv=None) -> int:
    from companion.cliargs import writable_output

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", help="RUN_DIR or RUN_DIR=LABEL")
    ap.add_argument("--out", required=True, type=writable_output, help="the PNG to write")
    a = ap.parse_args(argv)
    curves = []
    for spec in a.runs:
        path, _, label = spec.partition("=")
        try:
            curves.append((label or Path(path).name, *read_curve(Path(path))))
        except (OSError, ValueError, KeyError) as e:
            print(f"plot_heldout: {spec}: {e}", file=sys.stderr)
            return 2
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from companion.atomic import atomic_path

    fig, (s, b) = plt.subplots(1, 2, figsize=(11, 4), dpi=100)
    # tab10 repeats its colours after ten curves: past that, tab20's twenty
    colours = plt.get_cmap("tab10" if len(curves) <= 10 else "tab20").colors
    for (label, steps, success, breaks), colour in zip(curves, colours * len(curves)):
        s.plot(steps, success, ".-", label=label, color=colour)
        b.plot(steps, breaks, ".-", label=label, color=colour)
    s.set_ylabel("held-out success (%)")
    b.set_ylabel("held-out depth breaks (%)")
    for ax in (s, b):
        ax.set_xlabel("transitions (M)")
        ax.grid(alpha=0.3)
    s.legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(a.out) as tmp:
        fig.savefig(tmp, format="png")
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
