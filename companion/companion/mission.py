"""The mission file (``lake.yaml``), validated once into typed objects.

``load_mission(path)`` returns a ``Mission`` or raises ``MissionError`` whose
``problems`` are lines "field: what is wrong" (every problem found, not just
the first). Nothing past this module sees the raw YAML.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from .belief import BeliefConfig
from .escape import MISSION_DEFAULT, EscapeConfig
from .route import RouteConfig
from .geo import LocalFrame

LINK_RE = re.compile(r"^(serial://(?P<dev>[^:]+)(:(?P<baud>\d+))?|(?P<net>udpin|udpout|tcp)://(?P<host>[^:]+):(?P<port>\d+))$")


class MissionError(ValueError):
    def __init__(self, path: str, problems: list[str]):
        self.path = path
        self.problems = problems
        super().__init__(f"{path}: " + "; ".join(problems))


@dataclass(frozen=True)
class LinkSpec:
    url: str
    kind: str  # "serial", "udpin", "udpout", "tcp"
    device: str = ""
    baud: int = 921600
    host: str = ""
    port: int = 0


@dataclass(frozen=True)
class Timeouts:
    heartbeat_s: float = 3.0
    """No firmware heartbeat for this long: link lost."""
    sample_s: float = 1.0
    """No ASV_SAMPLE for this long: link lost."""
    sbes_s: float = 1.0
    """No depth reading for this long (the firmware's time of its last one, so a link drop does not count): echosounder silent."""
    gnss_s: float = 1.0
    """No GNSS fix for this long: fix lost."""
    compass_s: float = 1.0
    """With heading_source "compass": no usable compass heading for this long: compass lost."""
    connect_s: float = 30.0
    """Waiting for the firmware at start (and per reconnect attempt)."""
    mission_s: float = 600.0
    """Whole mission, counted on the firmware's clock from the first sample. (On the wall
    clock a mission stops at twice this at the latest: a backstop for a firmware clock that
    runs slow, which leaves a simulated boat on simulated time -- faster or slower than the
    wall clock, with the machine's load -- the same mission on any machine.)"""


@dataclass(frozen=True)
class Mission:
    path: Path
    link: LinkSpec
    frame: LocalFrame
    target_xy: tuple[float, float]
    depth_limit_m: float
    shallow_limit_m: float
    goal_radius_m: float
    area_m: tuple[float, float]
    geofence_xy: tuple[tuple[float, float], ...] | None
    prior_map: Path | None
    policy: Path
    belief: BeliefConfig
    timeouts: Timeouts
    on_link_loss: str
    log_dir: Path
    signing_key: bytes | None
    gcs_forward: LinkSpec | None
    heading_source: str = "auto"
    """"auto": the compass while it gives a usable heading, else the GNSS course
    estimate; "compass": the compass only (the mission stops without it);
    "gnss": the GNSS course estimate only (a boat without a compass)."""
    escape: EscapeConfig = MISSION_DEFAULT
    """A detour target when the boat has stopped moving (companion.escape);
    ``escape: off`` in the file turns it off."""
    route: RouteConfig = RouteConfig()
    """Route planning on the prior map (companion.route): on when the mission
    has a ``prior_map`` unless ``route: off``; a mapping tunes it."""

HEADING_SOURCES = ("auto", "compass", "gnss")

ALLOWED = {
    "link",
    "origin",
    "target",
    "depth_limit_m",
    "shallow_limit_m",
    "goal_radius_m",
    "area",
    "geofence",
    "prior_map",
    "policy",
    "belief",
    "timeouts",
    "on_link_loss",
    "log_dir",
    "signing_key",
    "gcs_forward",
    "heading_source",
    "escape",
    "route",
}
BELIEF_KEYS = {"cell_size_m", "lengthscale_m", "sigma_sbes_m", "prior_mean_m", "prior_var", "delta", "extrapolation_step_m", "extrapolation_confidence"}


def parse_link(url: Any, where: str, problems: list[str], base: Path | None = None) -> LinkSpec | None:
    """A link URL; a relative serial device path is relative to `base` (the mission's folder)."""
    if not isinstance(url, str) or not LINK_RE.match(url.strip()):
        problems.append(f"{where}: expected serial:///dev/ttyUSB0:921600, udpin://HOST:PORT, udpout://HOST:PORT or tcp://HOST:PORT, got {url!r}")
        return None
    m = LINK_RE.match(url.strip())
    if m.group("dev"):
        dev = m.group("dev")
        if base is not None and not Path(dev).is_absolute():
            dev = str((base / dev).resolve())
        return LinkSpec(url, "serial", device=dev, baud=int(m.group("baud") or 921600))
    port = int(m.group("port"))
    if not 0 < port < 65536:
        problems.append(f"{where}: port {port} out of range")
        return None
    return LinkSpec(url, m.group("net"), host=m.group("host"), port=port)


def _number(raw: dict, key: str, where: str, problems: list[str], default=None, lo=None, hi=None, lo_open=False):
    v = raw.get(key, default)
    name = f"{where}{key}"
    if v is None:
        problems.append(f"{name}: required")
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        hint = ""
        if isinstance(v, str) and re.fullmatch(r"[-+]?\d+(\.\d*)?[eE][-+]?\d+", v.strip()):
            hint = f" (YAML reads an exponent without a decimal point as text: write {float(v):.1e})"
        problems.append(f"{name}: expected a number, got {v!r}{hint}")
        return None
    if lo is not None and (v <= lo if lo_open else v < lo):
        problems.append(f"{name}: must be {'>' if lo_open else '>='} {lo}, got {v}")
        return None
    if hi is not None and v > hi:
        problems.append(f"{name}: must be <= {hi}, got {v}")
        return None
    return float(v)


def _point(v: Any, frame: LocalFrame | None, where: str, problems: list[str]) -> tuple[float, float] | None:
    if isinstance(v, dict) and set(v) == {"x", "y"}:
        x, y = v["x"], v["y"]
        if all(isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in (x, y)):
            return float(x), float(y)
    elif isinstance(v, dict) and set(v) == {"lat", "lon"}:
        lat, lon = v["lat"], v["lon"]
        if all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in (lat, lon)) and -90 < lat < 90 and -180 <= lon <= 180:
            if frame is None:
                problems.append(f"{where}: lat/lon needs an origin")
                return None
            x, y = frame.to_xy(lat, lon)
            return float(x), float(y)
    problems.append(f"{where}: expected {{x: .., y: ..}} in metres or {{lat: .., lon: ..}} in degrees, got {v!r}")
    return None


def point_in_polygon(p: tuple[float, float], poly: tuple[tuple[float, float], ...]) -> bool:
    """Even-odd rule; points on the boundary count as inside."""
    x, y = p
    inside = False
    n = len(poly)
    for i in range(n):
        (x1, y1), (x2, y2) = poly[i], poly[(i + 1) % n]
        if (y1 > y) != (y2 > y):
            xc = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
            if xc == x:
                return True
            if xc > x:
                inside = not inside
    return inside


def _log_dir_problems(log_dir: Path) -> list[str]:
    """The run directories go here: it must exist as a writable directory, or be creatable."""
    p = log_dir
    while not p.exists():
        p = p.parent
    if not p.is_dir():
        return [f"log_dir: cannot be created: {p} is a file, not a directory"]
    if not os.access(p, os.W_OK | os.X_OK):
        return [f"log_dir: {p} is not writable" + ("" if p == log_dir else f", so {log_dir} cannot be created")]
    return []


def _read_raw(path: Path) -> dict:
    """The mission file's YAML mapping, or MissionError with the one problem that stops reading it."""
    try:
        text = path.read_text()
    except OSError as e:
        raise MissionError(str(path), [f"file: cannot read ({e.strerror})"]) from None
    except UnicodeDecodeError:
        raise MissionError(str(path), ["file: not a text file (a mission is YAML text)"]) from None
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark else "file"
        raise MissionError(str(path), [f"{where}: not valid YAML ({getattr(e, 'problem', e)})"]) from None
    if not isinstance(raw, dict):
        raise MissionError(str(path), ["file: expected a mapping of mission fields"])
    return raw


def _parse_frame(raw: dict, problems: list[str]) -> LocalFrame | None:
    origin = raw.get("origin")
    if origin is None:
        problems.append("origin: required ({lat: .., lon: ..} of the local frame's origin, e.g. the map's lower-left corner)")
    elif not (isinstance(origin, dict) and set(origin) == {"lat", "lon"}):
        problems.append(f"origin: expected {{lat: .., lon: ..}}, got {origin!r}")
    else:
        try:
            return LocalFrame(float(origin["lat"]), float(origin["lon"]))
        except (TypeError, ValueError) as e:
            problems.append(f"origin: {e}")
    return None


def _parse_limits(raw: dict, problems: list[str]) -> tuple[float | None, float | None, float | None]:
    """depth_limit_m, shallow_limit_m (below it) and goal_radius_m."""
    depth_limit = _number(raw, "depth_limit_m", "", problems, lo=0, lo_open=True, hi=100)
    shallow = _number(raw, "shallow_limit_m", "", problems, default=0.3, lo=0)
    if depth_limit is not None and shallow is not None and shallow >= depth_limit:
        problems.append(f"shallow_limit_m: must be below depth_limit_m ({depth_limit}), got {shallow}")
    goal_radius = _number(raw, "goal_radius_m", "", problems, default=1.0, lo=0, lo_open=True, hi=50)
    return depth_limit, shallow, goal_radius


def _parse_area(raw: dict, problems: list[str]) -> tuple[float, float] | None:
    area = raw.get("area", {"width_m": 50.0, "height_m": 50.0})
    if not isinstance(area, dict) or set(area) - {"width_m", "height_m"}:
        problems.append(f"area: expected {{width_m: .., height_m: ..}}, got {area!r}")
        return None
    w = _number(area, "width_m", "area.", problems, default=50.0, lo=1, hi=5000)
    h = _number(area, "height_m", "area.", problems, default=50.0, lo=1, hi=5000)
    return (w, h) if w is not None and h is not None else None


def _parse_target_and_fence(raw: dict, frame, area_m, problems: list[str]):
    """The target (inside the area and the geofence) and the geofence polygon."""
    target = None
    if "target" in raw:
        target = _point(raw["target"], frame, "target", problems)
    else:
        problems.append("target: required")
    if target is not None and area_m is not None and not (0 <= target[0] < area_m[0] and 0 <= target[1] < area_m[1]):
        problems.append(f"target: ({target[0]:.1f}, {target[1]:.1f}) m lies outside the area (0..{area_m[0]:g}, 0..{area_m[1]:g}) m")
    fence = None
    if raw.get("geofence") is not None:
        g = raw["geofence"]
        if not isinstance(g, list) or len(g) < 3:
            problems.append("geofence: expected a list of at least 3 points")
        else:
            pts = [_point(p, frame, f"geofence[{i}]", problems) for i, p in enumerate(g)]
            if all(p is not None for p in pts):
                fence = tuple(pts)
                if target is not None and not point_in_polygon(target, fence):
                    problems.append("target: outside the geofence")
    return target, fence


def _mission_file(raw: dict, here: Path, key: str, required: bool, problems: list[str], default: str | None = None) -> Path | None:
    """A file the mission names, relative to the mission file's folder."""
    v = raw.get(key, default)
    if v is None:
        if required:
            problems.append(f"{key}: required")
        return None
    if not isinstance(v, str):
        problems.append(f"{key}: expected a file path, got {v!r}")
        return None
    p = Path(v) if Path(v).is_absolute() else (here / v)
    if not p.is_file():
        problems.append(f"{key}: file not found: {p}")
        return None
    return p


def _parse_signing_key(key_path: Path | None, problems: list[str]) -> bytes | None:
    if key_path is None:
        return None
    hexkey = key_path.read_text().strip()
    if not re.fullmatch(r"[0-9a-fA-F]{64}", hexkey):
        problems.append(f"signing_key: {key_path} must hold 64 hex characters (a 32-byte key)")
        return None
    return bytes.fromhex(hexkey)


def _parse_belief(raw: dict, problems: list[str]) -> tuple[BeliefConfig | None, dict[str, float]]:
    """The mission's belief entries (checked as a BeliefConfig) and the overrides they make."""
    braw = raw.get("belief", {}) or {}
    if not isinstance(braw, dict):
        problems.append("belief: expected a mapping")
        return None, {}
    for k in sorted(set(braw) - BELIEF_KEYS):
        problems.append(f"belief.{k}: unknown field (known: {', '.join(sorted(BELIEF_KEYS))})")
    try:
        overrides = {k: float(v) for k, v in braw.items() if k in BELIEF_KEYS}
        return BeliefConfig(**overrides), overrides
    except (TypeError, ValueError) as e:
        problems.append(f"belief: {e}")
        return None, {}


def _parse_timeouts(raw: dict, problems: list[str]) -> Timeouts | None:
    traw = raw.get("timeouts", {}) or {}
    if not isinstance(traw, dict):
        problems.append("timeouts: expected a mapping")
        return None
    names = {f for f in Timeouts.__dataclass_fields__}
    for k in sorted(set(traw) - names):
        problems.append(f"timeouts.{k}: unknown field (known: {', '.join(sorted(names))})")
    vals = {k: _number(traw, k, "timeouts.", problems, lo=0, lo_open=True) for k in names & set(traw)}
    return Timeouts(**vals) if all(v is not None for v in vals.values()) else None


def _parse_choice(raw: dict, key: str, default: str, choices, problems: list[str]) -> str:
    value = raw.get(key, default)
    if value not in choices:
        expected = "'reconnect' or 'stop'" if key == "on_link_loss" else f"one of {', '.join(choices)}"
        problems.append(f"{key}: expected {expected}, got {value!r}")
    return value


def _parse_log_dir(raw: dict, here: Path, problems: list[str]) -> str:
    log_dir = raw.get("log_dir", "runs/missions")
    if not isinstance(log_dir, str):
        problems.append(f"log_dir: expected a directory path, got {log_dir!r}")
    else:
        problems += _log_dir_problems(Path(log_dir) if Path(log_dir).is_absolute() else here / log_dir)
    return log_dir


def load_mission(path: str | Path) -> Mission:
    """The mission file checked whole into a Mission, or MissionError with one line per problem."""
    path = Path(path)
    here = path.parent
    raw = _read_raw(path)
    problems: list[str] = []
    for k in sorted(set(raw) - ALLOWED):
        problems.append(f"{k}: unknown field (known: {', '.join(sorted(ALLOWED))})")
    link = None
    if "link" in raw:
        link = parse_link(raw["link"], "link", problems, Path(path).resolve().parent)
    else:
        problems.append("link: required")
    frame = _parse_frame(raw, problems)
    depth_limit, shallow, goal_radius = _parse_limits(raw, problems)
    area_m = _parse_area(raw, problems)
    target, fence = _parse_target_and_fence(raw, frame, area_m, problems)
    prior = _mission_file(raw, here, "prior_map", False, problems)
    policy = _mission_file(raw, here, "policy", True, problems, "../models/default.onnx")
    signing_key = _parse_signing_key(_mission_file(raw, here, "signing_key", False, problems), problems)
    belief, belief_overrides = _parse_belief(raw, problems)
    timeouts = _parse_timeouts(raw, problems)
    on_loss = _parse_choice(raw, "on_link_loss", "reconnect", ("reconnect", "stop"), problems)
    heading_source = _parse_choice(raw, "heading_source", "auto", HEADING_SOURCES, problems)
    escape = parse_escape(raw.get("escape", None), problems)
    route = parse_route(raw.get("route", None), problems, has_prior="prior_map" in raw and raw["prior_map"] is not None)
    log_dir = _parse_log_dir(raw, here, problems)
    gcs = parse_link(raw["gcs_forward"], "gcs_forward", problems) if raw.get("gcs_forward") else None
    # what needs the rest: the policy's own belief, then the prior map against it
    if policy is not None and belief is not None:
        problems += policy_problems(policy)
        if not problems:
            belief = trained_belief(policy, belief_overrides)
    if prior is not None:
        from .priormap import prior_map_problems

        problems += prior_map_problems(prior, frame, belief.cell_size_m if belief is not None and not problems else None, target, shallow)
    if problems:
        raise MissionError(str(path), problems)
    return Mission(
        path=path,
        link=link,
        frame=frame,
        target_xy=target,
        depth_limit_m=depth_limit,
        shallow_limit_m=shallow,
        goal_radius_m=goal_radius,
        area_m=area_m,
        geofence_xy=fence,
        prior_map=prior,
        policy=policy,
        belief=belief,
        timeouts=timeouts,
        on_link_loss=on_loss,
        log_dir=Path(log_dir) if Path(log_dir).is_absolute() else Path(os.path.normpath(here / log_dir)),
        signing_key=signing_key,
        gcs_forward=gcs,
        heading_source=heading_source,
        escape=escape,
        route=route,
    )


def parse_route(raw: Any, problems: list[str], has_prior: bool) -> RouteConfig:
    """The mission's ``route``: absent for on-with-the-defaults when there is a prior
    map (off without one), ``off`` for none, or a mapping of RouteConfig's fields."""
    if raw is False or (isinstance(raw, str) and raw.strip().lower() == "off"):
        return RouteConfig()
    if raw is None or raw is True or (isinstance(raw, str) and raw.strip().lower() == "on"):
        if raw is not None and not has_prior:
            problems.append("route: needs a prior_map to plan on")
        return RouteConfig(enabled=has_prior)
    names = {f.name for f in dataclasses.fields(RouteConfig)} - {"enabled"}
    if not isinstance(raw, dict):
        problems.append(f"route: expected on, off or a mapping of {', '.join(sorted(names))}; got {raw!r}")
        return RouteConfig()
    if not has_prior:
        problems.append("route: needs a prior_map to plan on")
    for k in sorted(set(raw) - names):
        problems.append(f"route.{k}: unknown field (known: {', '.join(sorted(names))})")
    ints = {"replan_every", "lookahead_cells", "plan_delay"}
    vals = {}
    for k in names & set(raw):
        v = _number(raw, k, "route.", problems, lo=0)
        if v is not None:
            vals[k] = int(v) if k in ints else v
    try:
        return RouteConfig(enabled=has_prior, **vals)
    except ValueError as e:
        problems.append(f"route: {e}")
        return RouteConfig()


def parse_escape(raw: Any, problems: list[str]) -> EscapeConfig:
    """The mission's ``escape``: absent for the default (companion.escape.MISSION_DEFAULT),
    ``off`` (or false) for none, or a mapping of EscapeConfig's fields over the default."""
    if raw is None:
        return MISSION_DEFAULT
    if raw is False or (isinstance(raw, str) and raw.strip().lower() == "off"):
        return EscapeConfig()
    if not isinstance(raw, dict):
        problems.append(f"escape: expected a mapping of {', '.join(f.name for f in dataclasses.fields(EscapeConfig))}, or off; got {raw!r}")
        return MISSION_DEFAULT
    names = {f.name for f in dataclasses.fields(EscapeConfig)}
    for k in sorted(set(raw) - names):
        problems.append(f"escape.{k}: unknown field (known: {', '.join(sorted(names))})")
    vals = {k: _number(raw, k, "escape.", problems, lo=0) for k in names & set(raw)}
    if any(v is None for v in vals.values()):
        return MISSION_DEFAULT
    try:
        return dataclasses.replace(MISSION_DEFAULT, **vals)
    except ValueError as e:
        problems.append(str(e))
        return MISSION_DEFAULT


def trained_belief(policy: Path, overrides: dict[str, float]) -> BeliefConfig:
    """The belief the policy was trained with (its asv.world_config), the
    extrapolation on or off as its variant has it, then the mission's own
    ``belief:`` entries on top. A policy sees the observation it learned on
    without the mission having to repeat every setting (the extrapolation's
    baseline, say); what the mission changes is its choice."""
    import dataclasses

    from .observation import variant_spec
    from .policy import OnnxPolicy

    wc = OnnxPolicy(policy).world_config or {}
    known = {f.name for f in dataclasses.fields(BeliefConfig)}
    trained = {k: v for k, v in (wc.get("belief") or {}).items() if k in known}
    trained["extrapolation"] = variant_spec(wc.get("variant", "gp")).extrapolation
    return BeliefConfig(**{**trained, **overrides})


def policy_problems(policy: Path) -> list[str]:
    """The ONNX policy must load and expect the observation our builder makes for its variant."""
    from .observation import observation_config_of
    from .policy import OnnxPolicy, PolicyError

    try:
        pol = OnnxPolicy(policy)
    except PolicyError as e:
        return [f"policy: {e}"]
    wc = pol.world_config or {}
    variant = wc.get("variant")
    if variant is None:
        return [f"policy: {policy} carries no asv.world_config metadata (export it with `python -m training export`)"]
    try:
        obs = observation_config_of(wc)
    except ValueError as e:
        return [f"policy: {e}"]
    if obs.size != pol.obs_size:
        return [f"policy: expects observations of size {pol.obs_size}, but variant {variant!r} with {obs.n_frames} frames builds {obs.size}"]
    import dataclasses

    from .belief import BeliefConfig

    unknown = sorted(set(wc.get("belief") or {}) - {f.name for f in dataclasses.fields(BeliefConfig)})
    if unknown:
        return [f"policy: trained with belief settings this companion does not have ({', '.join(unknown)}): update the companion"]
    from .plane import PlaneConfig

    unknown = sorted(set(wc.get("plane") or {}) - {f.name for f in dataclasses.fields(PlaneConfig)})
    if obs.spec.plane and unknown:
        return [f"policy: trained with plane settings this companion does not have ({', '.join(unknown)}): update the companion"]
    if obs.spec.gradients not in ("belief", "true", None):
        return [f"policy: variant {variant!r} needs an estimator the boat does not run"]
    if obs.spec.gradients == "true":
        return [f"policy: variant {variant!r} needs the true depth map (a simulator-only upper bound)"]
    return []
