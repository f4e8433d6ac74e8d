"""How a policy's depth breaks happen: what it commanded on the way in.

    python -m training break-anatomy --policy models/default.onnx --maps data/maps/val --steps 2000

The policy drives the boats (auto-reset, as in ``evaluate``). A boat is "in
the margin" at a decision step when the true depth under it is within
``margin_m`` of a limit: deeper than ``L_d - margin`` or shallower than the
shore depth + margin. Every stay in the margin ends one of three ways: the
boat leaves it (recovered), the episode ends another way (success or
timeout, or leaving the map), or a depth break ends the episode. For each
break the record says how many steps the boat spent in the margin first,
the surge the policy commanded when it entered, the most it commanded
inside, what it commanded at the last step, and the boat's surge speed
then: whether it pushed on into the limit or braked too late.
"""

from __future__ import annotations

import numpy as np

from ..sim.mapset import MapSet
from ..sim.world import DEPTH_BREAK, RUNNING, BoatWorld, spaced_seed


def break_anatomy(policy: str, maps_dir: str, boats: int = 100, steps: int = 2000, seed: int = 0, margin_m: float = 0.5, forward_cmd: float = 0.2, config_overrides: dict | None = None) -> dict:
    from companion.policy import OnnxPolicy

    from .evaluate import merge_config

    if not (margin_m > 0 and steps > 0 and boats > 0):
        raise ValueError("break-anatomy: margin, steps and boats must be > 0")
    onnx = OnnxPolicy(policy)
    cfg = merge_config(dict(onnx.world_config or {}, maps_dir=str(maps_dir), max_maps=None), config_overrides or {})
    world = BoatWorld(boats, cfg, seed=spaced_seed(seed, boats), maps=MapSet.from_dir(maps_dir))
    deep_at = world.cfg.task.depth_limit_m - margin_m
    shallow_at = world.cfg.task.shore_depth_m + margin_m
    world.reset()
    inside = np.zeros(boats, dtype=bool)
    entered = np.zeros(boats, dtype=np.int64)  # steps in the margin so far
    cmd_in = np.zeros(boats)  # the surge command on entering
    cmd_max = np.zeros(boats)
    deep_side = np.zeros(boats, dtype=bool)
    stays = {"recovered": 0, "episode_ended_otherwise": 0, "broke": 0}
    breaks = []
    episodes_ended = 0
    breaks_outside = 0  # breaks with the boat outside the margin at its last decision (a jump through it in one step)
    for _ in range(steps):
        depth = world.maps.depth_at(world.map_index, world.state.xy())
        action = np.asarray(onnx(world.obs), dtype=np.float64).reshape(boats, 2)
        u_cmd, u_now = action[:, 0], world.state.u.copy()
        now_in = np.isfinite(depth) & ((depth > deep_at) | (depth < shallow_at))
        new = now_in & ~inside
        left = inside & ~now_in
        stays["recovered"] += int(left.sum())
        entered = np.where(new, 0, entered)
        cmd_in = np.where(new, u_cmd, cmd_in)
        cmd_max = np.where(new, u_cmd, np.maximum(cmd_max, u_cmd))
        deep_side = np.where(now_in, depth > deep_at, deep_side)
        entered = entered + now_in
        inside = now_in
        r = world.step(action, auto_reset=True)
        done = r.outcome != RUNNING
        broke = r.outcome == DEPTH_BREAK
        for i in np.flatnonzero(broke):
            if not inside[i]:
                breaks_outside += 1
                continue
            breaks.append((entered[i], cmd_in[i], cmd_max[i], u_cmd[i], u_now[i], deep_side[i]))
        stays["broke"] += int((broke & inside).sum())
        stays["episode_ended_otherwise"] += int((done & ~broke & inside).sum())
        episodes_ended += int(done.sum())
        inside = inside & ~done
    out = {
        "policy": str(policy),
        "maps_dir": str(maps_dir),
        "boats": boats,
        "steps": steps,
        "margin_m": margin_m,
        "margin_band_m": [shallow_at, deep_at],
        "stays_in_margin": stays,
        "episodes_ended": episodes_ended,
        "breaks": len(breaks) + breaks_outside,
        "breaks_from_outside_the_margin": breaks_outside,
    }
    if breaks:
        b = np.array(breaks, dtype=np.float64)
        out.update(
            {
                "steps_in_margin_before_break": {"median": float(np.median(b[:, 0])), "p10": float(np.percentile(b[:, 0], 10)), "p90": float(np.percentile(b[:, 0], 90))},
                "entered_commanding_forward": round(float((b[:, 1] > forward_cmd).mean()), 4),
                "commanded_forward_inside": round(float((b[:, 2] > forward_cmd).mean()), 4),
                "braking_or_reversing_at_last_step": round(float((b[:, 3] < 0).mean()), 4),
                "surge_at_break_mps": {"median": float(np.median(b[:, 4])), "backward_fraction": round(float((b[:, 4] < 0).mean()), 4)},
                "deep_side": round(float(b[:, 5].mean()), 4),
                "forward_cmd_threshold": forward_cmd,
            }
        )
    total = sum(stays.values())
    if total:
        out["stays_ending_in_a_break"] = round(stays["broke"] / total, 4)
    return out
