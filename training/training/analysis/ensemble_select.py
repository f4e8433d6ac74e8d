"""Which trained networks to average: greedy forward selection on held-out lakes.

    python -m training generate-maps --out data/maps_select --train 0 --val 100 --test 0 --no-png
    python -m training ensemble-select RUN_A/policy.onnx RUN_B/policy.onnx ... \\
        --maps data/maps_select/val --randomization deployment --set mixer.slew_per_s=4 \\
        --out models/candidate.onnx --json selection.json

Averaging several networks' actions (``python -m training ensemble``) is what
carries the shipped policy, but not every network helps the mean: one that
breaks depth often pulls the others toward the bank. This starts from the best
single network and adds, one at a time, the candidate whose addition scores
best, as long as the score rises (ensemble selection without replacement).
Each set is scored by ``evaluate --paired`` on the given lakes and world, so
every set meets the same episodes. The score is the success rate minus
``break_weight`` times the depth-break rate (a break already counts as a
failure; the weight makes it dearer than a timeout).

Choose on lakes nothing else was chosen on and report the chosen file on the
test lakes: the selection has seen the lakes it ran on. Not the 20 validation
lakes either: every run chose its snapshot on them, so every candidate reads
better there than elsewhere (docs/training.md, "Which networks to average").
Every scored set goes to the JSON as it is scored, so a stopped selection
keeps what it measured.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path


def _label(path: str) -> str:
    """A run's policy.onnx by its run's name, any other file by its own."""
    p = Path(path)
    return p.parent.name if p.name == "policy.onnx" and p.parent.name else p.stem


def score_of(success_rate: float, depth_break_rate: float, break_weight: float) -> float:
    return success_rate - break_weight * depth_break_rate


def greedy_select(candidates: Sequence[str], score: Callable[[tuple[str, ...]], float], max_members: int | None = None) -> tuple[tuple[str, ...], list[dict]]:
    """Forward selection over ``candidates`` (names) with ``score`` of a set (tuple, in the
    order added). Returns the chosen set and every scored set as
    ``{"round", "members", "score"}``. Round 0 scores each single; round r adds to the
    best set so far the remaining candidate that scores best, and stops when that
    best addition does not beat the set without it (ties keep the smaller set)."""
    names = list(dict.fromkeys(candidates))
    if not names:
        raise ValueError("ensemble-select: no candidates")
    if len(names) != len(candidates):
        raise ValueError("ensemble-select: a candidate is given twice")
    limit = len(names) if max_members is None else max_members
    if limit < 1:
        raise ValueError("ensemble-select: max_members must be >= 1")
    trail: list[dict] = []
    chosen: tuple[str, ...] = ()
    best = float("-inf")
    for rnd in range(limit):
        tried = []
        for name in names:
            if name in chosen:
                continue
            members = chosen + (name,)
            s = float(score(members))
            trail.append({"round": rnd, "members": list(members), "score": s})
            tried.append((s, members))
        if not tried:
            break
        s, members = max(tried, key=lambda t: t[0])  # the first of equals: the candidates' order
        if s <= best:
            break
        chosen, best = members, s
    return chosen, trail


def select_ensemble(
    candidates: Sequence[str | Path],
    maps_dir: str,
    out: str | Path,
    episodes: int = 1000,
    seed: int = 0,
    config_overrides: dict | None = None,
    break_weight: float = 1.0,
    max_members: int | None = None,
    json_path: str | Path | None = None,
    log=sys.stderr,
    priors: Sequence[str] = ("none",),
) -> dict:
    """Greedy selection (``greedy_select``) scored by paired evaluations; the chosen set
    is written to ``out`` (one network: a copy of it; more: their ensemble).

    ``priors``: the ``evaluate --prior`` settings each set is scored under (``none``, ``true``,
    ``surveys:K``, ``campaign:K``); a set's success and depth-break rates, and so its score,
    are the means over them, each prior's own in ``by_prior``. Choosing under ``none`` alone
    can pick a set that routes worse on a repeat mission's surveys (docs/training.md)."""
    import shutil
    import tempfile

    from companion.atomic import atomic_path, write_text_atomic

    from ..learn.ensemble import ensemble_onnx
    from .evaluate import evaluate

    paths = [str(Path(p)) for p in candidates]
    for p in paths:
        if not Path(p).is_file():
            raise FileNotFoundError(f"{p}: no such policy")
    if break_weight < 0:
        raise ValueError("break_weight must be >= 0")
    from ..sim.prior import parse_prior

    priors = list(priors)
    if not priors:
        raise ValueError("ensemble-select: no prior to score under")
    if len(set(priors)) != len(priors):
        raise ValueError("ensemble-select: a prior is given twice")
    for pr in priors:
        parse_prior(pr)  # a bad one is refused before anything runs
    report: dict = {
        "maps_dir": str(maps_dir), "episodes": episodes, "seed": seed, "paired": True,
        "config_overrides": config_overrides or {}, "break_weight": break_weight, "priors": priors,
        "candidates": paths, "sets": [],
    }

    def save() -> None:
        if json_path:
            write_text_atomic(json_path, json.dumps(report, indent=2) + "\n")

    with tempfile.TemporaryDirectory(prefix="ensemble-select-") as tmp:
        seen: dict[tuple[str, ...], dict] = {}
        built: dict[tuple[str, ...], str] = {}  # each scored set's ONNX file, reused for ``out``

        def score(members: tuple[str, ...]) -> float:
            key = tuple(sorted(members))
            if key not in seen:
                if len(members) == 1:
                    policy = members[0]
                else:
                    policy = str(ensemble_onnx(list(members), Path(tmp) / f"set{len(seen)}.onnx"))
                built[key] = policy
                by_prior = {}
                for pr in priors:
                    res, _ = evaluate(policy, maps_dir, episodes=episodes, seed=seed, config_overrides=config_overrides, progress=False, paired=True, prior=pr)
                    by_prior[pr] = {"success_rate": res["success_rate"], "depth_break_rate": res["depth_break_rate"]}
                success = sum(r["success_rate"] for r in by_prior.values()) / len(priors)
                breaks = sum(r["depth_break_rate"] for r in by_prior.values()) / len(priors)
                row = {
                    "members": list(members),
                    "success_rate": success,
                    "depth_break_rate": breaks,
                    "score": score_of(success, breaks, break_weight),
                    "by_prior": by_prior,
                }
                seen[key] = row
                report["sets"].append(row)
                save()
                print(
                    f"ensemble-select: {len(members)} network(s) {', '.join(_label(m) for m in members)}: "
                    f"success {100 * row['success_rate']:.1f} %, breaks {100 * row['depth_break_rate']:.1f} %, score {row['score']:.3f}",
                    file=log, flush=True,
                )
            return seen[key]["score"]

        chosen, trail = greedy_select(paths, score, max_members)
        report["rounds"] = trail
        report["chosen"] = list(chosen)
        report["chosen_result"] = seen[tuple(sorted(chosen))]
        out = Path(out)
        out.parent.mkdir(parents=True, exist_ok=True)
        source = chosen[0] if len(chosen) == 1 else built[tuple(sorted(chosen))]
        with atomic_path(out) as t:
            shutil.copyfile(source, t)
    report["out"] = str(out)
    save()
    return report
