"""Route planning on what the boat knows of the lake: a shortest path to the
target over a chart (a prior map from earlier missions, ``companion.lakememory``,
merged with the live belief), and a waypoint along it shown to the policy in
place of the target -- the same hook the stuck-boat escape uses, so the policy
is unchanged.

One class for N boats, run alike by the companion (N = 1, ``companion.pilot``)
and the simulator (``training.sim.world``, ``evaluate --prior``). Per boat and
cell of the belief grid, a cost:

- 1, plus ``unknown_cost * (1 - c)`` for how little is known (c: the chart's
  confidence merged with the belief's, ``1 - (1 - c_prior)(1 - c_belief)``);
- plus ``band_cost * c * (metres outside the comfortable band)``;
- plus ``unsafe_cost`` where a known cell (c >= ``known_confidence``) is
  deeper than ``L_d - unsafe_margin_m`` or shallower than ``shallow_m``, and
  where a reading beyond those limits was taken (with its neighbours; kept
  for the mission), and a clearance cost falling off within
  ``clearance_m`` of such cells.

Nothing is forbidden, so a boat in a bad cell still has a way out. The cost
to go from every cell is one Dijkstra from the target (scipy's ``csgraph``,
8-connected, each edge its length times the mean of its cells' costs), every
``replan_every`` samples. The waypoint is the cell ``lookahead_cells`` steps
down the cost to go; while the route is nearly straight (at most
``straight_factor`` times the straight line plus 1 m), and wherever the
route's next cells are known on average less than ``min_known_ahead``
(water no survey measured), the policy sees the true target: a chart guides
the boat only over water someone has measured. A feasibility probe on the project's code found the true map's
route lifting the shipped policy from 53.5 % to 81.5 % success on the unseen
lakes at the same depth-break rate; planning on the live belief alone did
not pay (it traded timeouts for depth breaks), which is why the planner runs
only when the mission has a prior map. On charts made of earlier missions'
surveys, an optimistic cost of unknown water (0.3) and waypoints over it
broke depth more than the policy alone; the cost of 2 and the
``min_known_ahead`` gate were chosen on the validation lakes
(docs/training.md "Routes on a prior map").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RouteConfig:
    enabled: bool = False
    """Plan at all (the companion turns it on for a mission with a prior map)."""
    replan_every: int = 10
    """Samples between plans (2 s at 5 Hz: the boat moves ~2 m). A plan (the cell costs and
    one Dijkstra) costs ~1.5-4 ms on one boat's 50 x 50 grid; every sample walks
    ``lookahead_cells`` steps down the last plan from the boat's cell."""
    plan_delay: int = 1
    """Samples between a plan's inputs (the belief and hazards after sample k) and its first
    use (sample k + plan_delay). With 1 the companion plans in a background thread while the
    boat waits for its next sample (200 ms), so no sample pays for a plan; the simulator
    plans at once and holds the result back as long, so both fly the same route. 0: plan and
    use at the same sample (runs logged before 2026-12-18)."""
    lookahead_cells: int = 14
    """The waypoint: this many cell steps down the cost to go."""
    straight_factor: float = 1.08
    """A route no longer than this times the straight line (plus 1 m) shows the true target."""
    band_low: float = 0.3
    """The comfortable band's shallow edge, a fraction of L_d (0.9 m of 3 m)."""
    band_high: float = 0.57
    """... and its deep edge (1.7 m of 3 m)."""
    unknown_cost: float = 2.0
    """Added per cell times how little it is known: 2 makes unknown water cost 3 times band
    water (0.3, optimism, broke depth more on one survey's chart: docs/training.md)."""
    band_cost: float = 3.0
    unsafe_cost: float = 30.0
    unsafe_margin_m: float = 0.8
    """A known cell deeper than L_d minus this is unsafe."""
    shallow_m: float = 0.5
    """... and one shallower than this."""
    known_confidence: float = 0.3
    clearance_m: float = 4.0
    clearance_cost: float = 8.0
    hazard_margin_m: float = 0.6
    """A reading deeper than L_d minus this (or shallower than ``shallow_m`` - 0.05) marks its cell and neighbours unsafe."""
    min_known_ahead: float = 0.5
    """Show a waypoint only where the route's next ``lookahead_cells`` cells are known
    at least this well on average (the chart and the belief's confidence merged); over
    water nobody has measured the policy sees the true target, as without a chart (0: always)."""

    def __post_init__(self) -> None:
        problems = []
        if self.replan_every < 1 or self.lookahead_cells < 1:
            problems.append("replan_every and lookahead_cells must be >= 1")
        if not 0 <= self.plan_delay < self.replan_every:
            problems.append("plan_delay must be >= 0 and below replan_every (one plan in flight at a time)")
        if not 0 <= self.band_low < self.band_high <= 1:
            problems.append("need 0 <= band_low < band_high <= 1")
        if not self.straight_factor >= 1:
            problems.append("straight_factor must be >= 1")
        for name in ("unknown_cost", "band_cost", "unsafe_cost", "clearance_cost", "clearance_m", "unsafe_margin_m", "shallow_m", "hazard_margin_m"):
            if not getattr(self, name) >= 0:
                problems.append(f"{name} must be >= 0")
        if problems:
            raise ValueError("RouteConfig: " + "; ".join(problems))


def chart_on_grid(depth: np.ndarray, resolution_m: float, confidence: np.ndarray | None, shape: tuple[int, int], cell_m: float) -> tuple[np.ndarray, np.ndarray]:
    """A map (its own resolution, a divisor of ``cell_m``) as (depth, confidence) on the
    belief grid: per belief cell the mean of the map's known cells, and their mean confidence."""
    k = int(round(cell_m / resolution_m))
    if k < 1 or abs(cell_m / resolution_m - k) > 1e-6:
        raise ValueError(f"chart resolution {resolution_m} m must divide the belief cell {cell_m} m")
    h, w = shape
    d = np.full((h * k, w * k), np.nan)
    c = np.zeros((h * k, w * k))
    src = np.where(np.isfinite(depth) & (depth > 0), depth, np.nan)[: h * k, : w * k]
    d[: src.shape[0], : src.shape[1]] = src
    conf = np.isfinite(src).astype(np.float64) if confidence is None else np.where(np.isfinite(src), np.asarray(confidence, dtype=np.float64)[: src.shape[0], : src.shape[1]], 0.0)
    c[: conf.shape[0], : conf.shape[1]] = conf
    with np.errstate(invalid="ignore"):
        known = np.isfinite(d).reshape(h, k, w, k).sum(axis=(1, 3))
        dsum = np.nan_to_num(d).reshape(h, k, w, k).sum(axis=(1, 3))
        cells = np.where(known > 0, dsum / np.maximum(known, 1), np.nan)
    return cells, c.reshape(h, k, w, k).mean(axis=(1, 3))


class _Job:
    """A plan for the worker thread: made there once started, here if it never was."""

    def __init__(self, fn, args):
        self.fn, self.args, self.future = fn, args, None

    def start(self, pool) -> None:
        if self.future is None:
            self.future = pool.submit(self.fn, *self.args)

    def result(self):
        return self.future.result() if self.future is not None else self.fn(*self.args)


class RoutePlanner:
    """Waypoints for N boats on grids of ``shape`` cells of ``cell_m``."""

    def __init__(self, cfg: RouteConfig, n: int, shape: tuple[int, int], cell_m: float, depth_limit_m: float, background: bool = False):
        """``background`` (one boat, ``cfg.plan_delay`` >= 1): plans run in a worker thread
        and are collected ``plan_delay`` samples later -- the same numbers at the same
        samples as planning at once, off the sample's path."""
        from scipy.sparse import csr_matrix

        self.cfg, self.n, self.shape, self.cell_m, self.L = cfg, int(n), tuple(shape), float(cell_m), float(depth_limit_m)
        h, w = self.shape
        self.chart_depth = np.full((self.n, h, w), np.nan)
        self.chart_conf = np.zeros((self.n, h, w))
        self.has_chart = np.zeros(self.n, dtype=bool)
        self.hazard = np.zeros((self.n, h, w), dtype=bool)
        self.cost_to_go = np.full((self.n, h, w), np.inf)
        self.steps = np.zeros(self.n, dtype=np.int64)
        self.waypoint = np.full((self.n, 2), np.nan)
        self.route_m = np.full(self.n, np.nan)
        self.plans = 0
        self.worker_plans = 0  # of them, made in the worker thread
        # The 8-connected grid's edges, built once: only their weights change per plan.
        ii, jj = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
        a_list, b_list, length = [], [], []
        for di, dj in ((0, 1), (1, 0), (1, 1), (1, -1)):
            i2, j2 = ii + di, jj + dj
            ok = (i2 < h) & (j2 >= 0) & (j2 < w)
            a_list.append((ii * w + jj)[ok])
            b_list.append((i2 * w + j2)[ok])
            length.append(np.full(int(ok.sum()), self.cell_m * np.hypot(di, dj)))
        a, b, ln = np.concatenate(a_list), np.concatenate(b_list), np.concatenate(length)
        self._edge_a = np.concatenate([a, b])  # both directions
        self._edge_b = np.concatenate([b, a])
        self._edge_len = np.concatenate([ln, ln])
        # One block-diagonal graph for all boats, built once; a plan rewrites the weights of
        # the boats it plans (``_perm``: CSR entry -> edge), and Dijkstra from a boat's target
        # only walks that boat's block.
        cells, e = h * w, len(self._edge_a)
        offset = (np.arange(self.n) * cells)[:, None]
        rows = (self._edge_a[None, :] + offset).ravel()
        cols = (self._edge_b[None, :] + offset).ravel()
        order = csr_matrix((np.arange(1, self.n * e + 1, dtype=np.float64), (rows, cols)), shape=(self.n * cells, self.n * cells))
        self._perm = order.data.astype(np.int64) - 1
        self._graph = order
        self._edge_w = np.ones((self.n, e))
        # each cell's 8 neighbours (flat index, or -1 off the grid)
        nbr = np.full((cells, 8), -1, dtype=np.int64)
        for k, (di, dj) in enumerate([(di, dj) for di in (-1, 0, 1) for dj in (-1, 0, 1) if di or dj]):
            i2, j2 = ii + di, jj + dj
            ok = (i2 >= 0) & (i2 < h) & (j2 >= 0) & (j2 < w)
            nbr[:, k] = np.where(ok, i2 * w + j2, -1).ravel()
        self._nbr = nbr
        self._nb = np.where(nbr >= 0, nbr, np.arange(cells)[:, None])  # off the grid: the cell itself
        # Per boat and cell, from the last plan: the next cell down the cost to go (itself at the
        # bottom), and how well each cell was known. The waypoint is walked from the boat's cell
        # at each sample (lookahead_cells gathers), not for every cell at each plan.
        self._next = np.tile(np.arange(cells), (self.n, 1))
        self._known = np.zeros((self.n, cells))
        # A plan made at sample k is used from sample k + plan_delay: per boat the sample it is
        # due at (-1: none pending) and the plan itself (arrays, or a worker's Future).
        self._pending_at = np.full(self.n, -1, dtype=np.int64)
        self._pending: dict[int, object] = {}
        self._worker = None
        self._waiting: _Job | None = None
        if background and self.cfg.plan_delay >= 1:
            if self.n != 1:
                raise ValueError("RoutePlanner: background planning is for one boat (the companion)")
            from concurrent.futures import ThreadPoolExecutor

            self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="route-plan")

    # -------------------------------------------------------------- charts
    def set_chart(self, boats: np.ndarray | slice, depth: np.ndarray, confidence: np.ndarray) -> None:
        """The prior chart (on the belief grid) of the boats selected."""
        self.chart_depth[boats] = depth
        self.chart_conf[boats] = np.clip(np.nan_to_num(confidence), 0.0, 1.0) * np.isfinite(depth)
        self.has_chart[boats] = True

    def reset(self, mask: np.ndarray | None = None) -> None:
        sel = slice(None) if mask is None else np.asarray(mask, dtype=bool)
        for b in np.arange(self.n)[sel].tolist():  # a plan still in flight belongs to the old episode
            self._collect(b)
        self._pending_at[sel] = -1
        self.hazard[sel] = False
        self.cost_to_go[sel] = np.inf
        self.steps[sel] = 0
        self.waypoint[sel] = np.nan
        self.route_m[sel] = np.nan

    def clear_chart(self, mask: np.ndarray | None = None) -> None:
        sel = slice(None) if mask is None else np.asarray(mask, dtype=bool)
        self.chart_depth[sel] = np.nan
        self.chart_conf[sel] = 0.0
        self.has_chart[sel] = False

    def note_readings(self, xy: np.ndarray, depth_m: np.ndarray) -> None:
        """A reading beyond the limits marks its cell and the cells around it unsafe for the mission."""
        c = self.cfg
        xy = np.asarray(xy, dtype=np.float64).reshape(self.n, 2)
        z = np.asarray(depth_m, dtype=np.float64).reshape(self.n)
        bad = np.isfinite(z) & np.isfinite(xy).all(axis=1) & ((z > self.L - c.hazard_margin_m) | (z < c.shallow_m - 0.05))
        h, w = self.shape
        for b in np.flatnonzero(bad):
            i, j = int(xy[b, 1] // self.cell_m), int(xy[b, 0] // self.cell_m)
            self.hazard[b, max(i - 1, 0) : i + 2, max(j - 1, 0) : j + 2] = True

    # ---------------------------------------------------------------- plan
    def cell_costs(self, belief_mean: np.ndarray, belief_conf: np.ndarray, boats: np.ndarray | None = None, known_out: list | None = None) -> np.ndarray:
        """(len(boats), H, W) cost per cell from the chart merged with the belief (all boats if None);
        ``known_out`` gets the merged confidence appended."""
        sel = np.arange(self.n) if boats is None else np.asarray(boats, dtype=np.int64)
        return self._costs(sel, np.asarray(belief_mean, dtype=np.float64)[sel], np.asarray(belief_conf, dtype=np.float64)[sel], self.hazard[sel], known_out)

    def _costs(self, sel: np.ndarray, mean: np.ndarray, belief_conf: np.ndarray, hazard: np.ndarray, known_out: list | None) -> np.ndarray:
        """cell_costs on the inputs of the boats ``sel`` (already selected)."""
        from scipy import ndimage

        c = self.cfg
        bc = np.clip(np.nan_to_num(belief_conf), 0.0, 1.0)
        chart_conf, chart_depth = self.chart_conf[sel], self.chart_depth[sel]
        conf = 1.0 - (1.0 - chart_conf) * (1.0 - bc)
        if known_out is not None:
            known_out.append(conf)
        with np.errstate(invalid="ignore", divide="ignore"):
            w_chart = chart_conf * (1.0 - bc)
            depth = (np.nan_to_num(chart_depth) * w_chart + mean * bc) / (w_chart + bc)
        depth = np.where(np.isfinite(depth), depth, mean)
        lo, hi = c.band_low * self.L, c.band_high * self.L
        outside = np.maximum(lo - depth, 0.0) + np.maximum(depth - hi, 0.0)
        cost = 1.0 + c.unknown_cost * (1.0 - conf) + c.band_cost * conf * outside
        unsafe = ((conf >= c.known_confidence) & ((depth > self.L - c.unsafe_margin_m) | (depth < c.shallow_m))) | hazard
        cost = cost + c.unsafe_cost * unsafe
        if c.clearance_cost > 0 and c.clearance_m > 0:
            for k in range(len(sel)):
                if unsafe[k].any():
                    dist = ndimage.distance_transform_edt(~unsafe[k]) * self.cell_m
                    cost[k] += c.clearance_cost * np.clip(1.0 - dist / c.clearance_m, 0.0, None) * ~unsafe[k]
        return cost

    def plan(self, boats: np.ndarray, target_xy: np.ndarray, belief_mean: np.ndarray, belief_conf: np.ndarray) -> None:
        """Plan the boats selected (indices) on what is known now, one Dijkstra over their grids
        together; each boat uses its plan from ``cfg.plan_delay`` of its samples on (at once with 0)."""
        boats = np.asarray(boats, dtype=np.int64)
        if boats.size == 0:
            return
        inputs = (
            np.asarray(target_xy, dtype=np.float64).reshape(self.n, 2)[boats],
            np.asarray(belief_mean, dtype=np.float64)[boats],  # fancy indexing: copies, which the
            np.asarray(belief_conf, dtype=np.float64)[boats],  # worker needs (the next sample
            self.hazard[boats],  # updates the belief and the hazards while it runs)
        )
        if self.cfg.plan_delay == 0:
            self._apply(boats, self._compute(boats, *inputs))
            return
        if self._worker is not None:  # started by start_plans() once the sample's own work is done
            job = self._waiting = _Job(self._compute, (boats, *inputs))
        else:
            job = self._compute(boats, *inputs)
        for k, b in enumerate(boats.tolist()):
            self._pending[b] = (job, k)
        self._pending_at[boats] = self.steps[boats] + self.cfg.plan_delay

    def start_plans(self) -> None:
        """Hand the plan this sample made to the worker thread (the pilot calls it after the
        policy has acted, so the plan does not compete with the sample for the interpreter).
        A plan never started is made when it is due."""
        if self._waiting is not None:
            self._waiting.start(self._worker)
            self._waiting = None
            self.worker_plans += 1

    def _compute(self, boats: np.ndarray, target_xy: np.ndarray, mean: np.ndarray, conf: np.ndarray, hazard: np.ndarray):
        """The plan of ``boats`` from these inputs alone: per boat and cell the cost to go, the
        next cell down it and how well the cell is known."""
        from scipy.sparse.csgraph import dijkstra

        h, w = self.shape
        cells = h * w
        known: list = []
        cost = self._costs(boats, mean, conf, hazard, known).reshape(len(boats), cells)
        known = known[0].reshape(len(boats), cells)
        self._edge_w[boats] = self._edge_len[None, :] * 0.5 * (cost[:, self._edge_a] + cost[:, self._edge_b])
        self._graph.data[:] = self._edge_w.ravel()[self._perm]
        ti = np.clip((target_xy[:, 1] // self.cell_m).astype(np.int64), 0, h - 1)
        tj = np.clip((target_xy[:, 0] // self.cell_m).astype(np.int64), 0, w - 1)
        dist = dijkstra(self._graph, directed=True, indices=ti * w + tj + boats * cells, min_only=True)
        ctg = dist.reshape(self.n, cells)[boats]
        # where each cell leads: its neighbour lowest in the cost to go, or itself at the bottom
        nb = self._nb
        around = ctg[:, nb]  # (boats, cells, 8)
        best = np.argmin(around, axis=2)
        lowest = around.min(axis=2)
        nxt = np.where(lowest < ctg, nb[np.arange(cells)[None, :], best], np.arange(cells)[None, :])
        return ctg, nxt, known

    def _apply(self, boats: np.ndarray, plan, rows=slice(None)) -> None:
        ctg, nxt, known = plan
        self.cost_to_go[boats] = ctg[rows].reshape(-1, *self.shape)
        self._next[boats] = nxt[rows]
        self._known[boats] = known[rows]
        self.plans += 1

    def _collect(self, b: int):
        """Boat ``b``'s pending plan and its row in it (waiting for the worker if it is still on it), or None."""
        entry = self._pending.pop(b, None)
        if entry is None:
            return None
        job, k = entry
        if job is self._waiting:
            self._waiting = None
        return (job.result() if isinstance(job, _Job) else job), k

    def _use_due_plans(self) -> None:
        """Plans whose sample has come are put to use before this sample walks its route."""
        for b in np.flatnonzero(self._pending_at == self.steps).tolist():
            got = self._collect(b)
            if got is not None:
                self._apply(np.array([b]), got[0], slice(got[1], got[1] + 1))
            self._pending_at[b] = -1

    def _ahead(self, boats: np.ndarray, cell: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """From each boat's cell, ``lookahead_cells`` steps down its last plan: the cell reached,
        the length of the way there, and how well the cells on it are known, on average."""
        w, steps = self.shape[1], self.cfg.lookahead_cells
        if len(boats) <= 4:  # the companion's one boat: plain Python beats numpy's per-call overhead 20 times
            out_cell, out_path, out_known = [], [], []
            for b, c in zip(boats.tolist(), cell.tolist()):
                nxt, known = self._next[b], self._known[b]
                path = known_sum = 0.0
                for _ in range(steps):
                    step = int(nxt[c])
                    di, dj = step // w - c // w, step % w - c % w
                    path += self.cell_m * math.hypot(di, dj)
                    known_sum += float(known[step])
                    c = step
                out_cell.append(c)
                out_path.append(path)
                out_known.append(known_sum / steps)
            return np.array(out_cell, dtype=np.int64), np.array(out_path), np.array(out_known)
        path = np.zeros(len(boats))
        known_sum = np.zeros(len(boats))
        for _ in range(steps):
            step = self._next[boats, cell]
            path += self.cell_m * np.hypot(step // w - cell // w, step % w - cell % w)
            known_sum += self._known[boats, step]
            cell = step
        return cell, path, known_sum / steps

    def target(self, xy: np.ndarray, target_xy: np.ndarray, belief_mean: np.ndarray, belief_conf: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
        """What each boat's policy is shown: the true target, or the waypoint
        down its route; plans for the boats due (a chart, a position), every
        ``replan_every`` calls."""
        xy = np.asarray(xy, dtype=np.float64).reshape(self.n, 2)
        target_xy = np.asarray(target_xy, dtype=np.float64).reshape(self.n, 2)
        if self.n == 1 and mask is None:
            return self._target_one(xy, target_xy, belief_mean, belief_conf)
        active = self.has_chart & np.isfinite(xy).all(axis=1)
        if mask is not None:
            active &= np.asarray(mask, dtype=bool)
        out = target_xy.copy()
        if not active.any():
            return out
        if self.cfg.plan_delay:
            self._use_due_plans()
        due = np.flatnonzero(active & (self.steps % self.cfg.replan_every == 0))
        self.plan(due, target_xy, belief_mean, belief_conf)
        self.steps[active] += 1
        h, w = self.shape
        act = np.flatnonzero(active)
        i = np.clip((xy[act, 1] // self.cell_m).astype(np.int64), 0, h - 1)
        j = np.clip((xy[act, 0] // self.cell_m).astype(np.int64), 0, w - 1)
        cell = i * w + j
        here = self.cost_to_go[act].reshape(len(act), -1)[np.arange(len(act)), cell]
        self.route_m[act] = here
        cell, path_m, known_ahead = self._ahead(act, cell)
        wp = np.stack([(cell % w + 0.5) * self.cell_m, (cell // w + 0.5) * self.cell_m], axis=1)
        ok = np.isfinite(here)
        self.waypoint[act[ok]] = wp[ok]
        straight = np.hypot(*(target_xy[act] - xy[act]).T)
        bends = ok & (here > self.cfg.straight_factor * straight + 1.0) & (path_m > 0) & (known_ahead >= self.cfg.min_known_ahead)
        out[act[bends]] = wp[bends]
        return out

    def _target_one(self, xy: np.ndarray, target_xy: np.ndarray, belief_mean: np.ndarray, belief_conf: np.ndarray) -> np.ndarray:
        """``target`` for the companion's one boat in Python scalars (the same arithmetic, without
        numpy's per-call overhead on arrays of one: ~0.05 ms a sample instead of ~0.35)."""
        out = target_xy.copy()
        x, y = float(xy[0, 0]), float(xy[0, 1])
        if not (self.has_chart[0] and math.isfinite(x) and math.isfinite(y)):
            return out
        if self._pending_at[0] == self.steps[0]:
            self._use_due_plans()
        if self.steps[0] % self.cfg.replan_every == 0:
            self.plan(np.zeros(1, dtype=np.int64), target_xy, belief_mean, belief_conf)
        self.steps[0] += 1
        h, w = self.shape
        i = min(max(int(np.floor_divide(y, self.cell_m)), 0), h - 1)
        j = min(max(int(np.floor_divide(x, self.cell_m)), 0), w - 1)
        here = float(self.cost_to_go[0, i, j])
        self.route_m[0] = here
        cells, path, known = self._ahead(np.zeros(1, dtype=np.int64), np.array([i * w + j]))
        cell = int(cells[0])
        wp = ((cell % w + 0.5) * self.cell_m, (cell // w + 0.5) * self.cell_m)
        if not math.isfinite(here):
            return out
        self.waypoint[0] = wp
        straight = float(np.hypot(target_xy[0, 0] - x, target_xy[0, 1] - y))
        if here > self.cfg.straight_factor * straight + 1.0 and path[0] > 0 and known[0] >= self.cfg.min_known_ahead:
            out[0] = wp
        return out
