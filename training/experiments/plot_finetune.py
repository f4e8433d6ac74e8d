"""Held-out success of SAC on from the DAgger student against `gp` 2x128 from scratch.

    python training/experiments/plot_finetune.py

Reads the runs' eval.csv (200 held-out episodes every 50 k transitions) from
training/results/runs/gp__net128__{0,1,2}__* and
training/results/distill/finetune/*/eval.csv; writes finetune_curve.png here.
"""

import csv
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = Path(__file__).resolve().parents[1] / "results" / "distill"
RUNS = HERE.parent / "runs"


def curve(path):
    rows = list(csv.DictReader(open(path)))
    return [int(r["timesteps"]) / 1e6 for r in rows], [100 * float(r["success_rate"]) for r in rows]


fig, ax = plt.subplots(figsize=(7, 4))
for i, d in enumerate(sorted(RUNS.glob("gp__net128__[012]__*"))):
    x, y = curve(d / "eval.csv")
    ax.plot(x, y, color="0.6", lw=1, label="gp 2x128 from scratch (seeds 0-2)" if i == 0 else None)
for d in sorted((HERE / "finetune").glob("*/eval.csv")):
    x, y = curve(d)
    ax.plot(x, y, color="C0", lw=2, label="SAC on from the DAgger student (t250k; first point: no gradient step yet)")
ax.axhline(53.3, color="C1", ls="--", lw=1, label="its teacher (privileged, 250 k), unseen lakes")
ax.set_xlabel("SAC transitions (M); not counted: the teacher's 250 k, DAgger's 7 min")
ax.set_ylabel("held-out success (%)")
ax.set_xlim(0, 2.0)
ax.set_ylim(0, 100)
ax.grid(alpha=0.3)
ax.legend(loc="upper left", fontsize=8)
fig.tight_layout()
fig.savefig(HERE / "finetune_curve.png", dpi=120)
print(f"wrote {HERE / 'finetune_curve.png'}")
