"""``python -m training <command>`` — the training side's command line."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from companion.cliargs import existing_dir, existing_file, int_at_least, number, onnx_policy, writable_output


def _write_json(path: str | None, data: dict) -> None:
    text = json.dumps(data, indent=2)
    print(text)
    if path:
        from companion.atomic import write_text_atomic

        write_text_atomic(path, text + "\n")
        print(f"wrote {path}", file=sys.stderr)


def cmd_generate_maps(a) -> int:
    import dataclasses

    import yaml

    from .sim.maps import LakeConfig, generate_maps, lake_config_with

    overrides = {}
    for item in a.set:
        key, sep, raw = item.partition("=")
        if not sep or not key.strip():
            print(f"generate-maps: --set {item!r}: expected KEY=VALUE, e.g. holes=[0,0]", file=sys.stderr)
            return 2
        overrides[key.strip()] = yaml.safe_load(raw)
    try:
        cfg = lake_config_with(overrides, LakeConfig(depth_limit_m=a.depth_limit))
    except ValueError as e:
        print(f"generate-maps: --set {e}", file=sys.stderr)
        return 2
    out = Path(a.out)
    if overrides:  # lakes other than the default task's: keep what made them beside them
        from companion.atomic import write_text_atomic

        out.mkdir(parents=True, exist_ok=True)
        fields = {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(cfg).items()}
        write_text_atomic(out / "lake_config.yaml", yaml.safe_dump(fields, sort_keys=False))
        print(f"lake generator: {', '.join(f'{k}={fields[k]}' for k in overrides)} (all fields in {out / 'lake_config.yaml'})")
    for split, count in (("train", a.train), ("val", a.val), ("test", a.test)):
        if count:
            paths = generate_maps(out / split, split, count, cfg, png=not a.no_png)
            print(f"{split}: {len(paths)} maps in {out / split}")
    return 0


def cmd_bench(a) -> int:
    from .analysis.bench import run_bench, run_sac_bench

    if a.sac:
        _write_json(a.json, run_sac_bench())
        return 0
    try:
        res = run_bench(a.maps, n_envs=a.n_envs, steps=a.steps, sync_steps=a.sync_steps, variants=tuple(a.variants.split(",")), neighbour=not a.no_neighbour)
    except ValueError as e:
        print(f"bench: {e}", file=sys.stderr)
        return 2
    _write_json(a.json, res)
    return 0


def cmd_difficulty(a) -> int:
    from .analysis.difficulty import difficulty_report
    from .sim.mapset import MapSet

    maps = MapSet.from_dir(a.maps, progress=True)
    res = difficulty_report(maps, episodes=a.episodes, seed=a.seed, progress=True)
    res["maps_dir"] = a.maps
    _write_json(a.json, res)
    return 0


def cmd_mixer_cases(a) -> int:
    from .sim.mixer import CASES_PATH, write_cases

    path = write_cases(Path(a.out) if a.out else CASES_PATH)
    print(f"wrote {path}")
    return 0


def cmd_gp_vs_exact(a) -> int:
    from .analysis.gp_compare import compare_with_exact_gp

    res = compare_with_exact_gp(a.maps, trajectories=a.trajectories, seed=a.seed, plot=a.plot)
    _write_json(a.json, res)
    return 0


def _plane_settings(specs: list[str] | None) -> dict[str, dict]:
    """``--plane readings=24,lengthscale_m=4`` -> {"readings=24,lengthscale_m=4": {"readings": 24, "lengthscale_m": 4.0}}."""
    import yaml

    out = {}
    for spec in specs or []:
        over = {}
        for part in spec.split(","):
            key, eq, value = part.partition("=")
            if not eq or not key.strip():
                raise ValueError(f"--plane {spec!r}: expected KEY=VALUE[,KEY=VALUE...]")
            over[key.strip()] = yaml.safe_load(value)
        out[spec] = over
    return out


def _belief_settings(specs: list[str] | None) -> dict[str, dict]:
    """``--belief l1:lengthscale_m=1,reference=mean`` -> {"l1": {"lengthscale_m": 1.0, "reference": "mean"}}."""
    out = {}
    for spec in specs or []:
        name, colon, rest = spec.partition(":")
        if not colon or not name.strip():
            raise ValueError(f"--belief {spec!r}: expected NAME:KEY=VALUE[,KEY=VALUE...]")
        if name.strip() in out:
            raise ValueError(f"--belief {spec!r}: the name {name.strip()!r} is given twice")
        out[name.strip()] = _plane_settings([rest])[rest] if rest.strip() else {}
    return out


def cmd_probe_error(a) -> int:
    from .analysis.probe_error import probe_errors

    try:
        res = probe_errors(
            a.policy, a.maps, baselines=a.baselines, boats=a.boats, steps=a.steps, seed=a.seed, config_overrides=_world_overrides(a), planes=_plane_settings(a.plane),
            beliefs=_belief_settings(a.belief), driver=a.driver,
        )
    except (TypeError, ValueError) as e:
        print(f"probe-error: {e}", file=sys.stderr)
        return 2
    _write_json(a.json, res)
    return 0


def cmd_break_anatomy(a) -> int:
    from .analysis.break_anatomy import break_anatomy

    try:
        res = break_anatomy(a.policy, a.maps, boats=a.boats, steps=a.steps, seed=a.seed, margin_m=a.margin, config_overrides=_world_overrides(a))
    except (TypeError, ValueError) as e:
        print(f"break-anatomy: {e}", file=sys.stderr)
        return 2
    _write_json(a.json, res)
    return 0


def cmd_demo(a) -> int:
    from .analysis.demo import run_demo

    res = run_demo(a.maps, out_dir=a.out, boats=a.boats, seed=a.seed)
    _write_json(None, res)
    return 0


def cmd_import_survey(a) -> int:
    from .sim.maps import plot_map
    from .sim.survey import import_survey

    dmap = import_survey(a.csv, resolution_m=a.resolution, margin_m=a.margin, max_gap_m=a.max_gap)
    dmap.save(a.out)
    png = Path(a.out).with_suffix(".png")
    plot_map(dmap, png, a.depth_limit)
    w, h = dmap.extent_m
    print(f"wrote {a.out} ({dmap.shape[1]} x {dmap.shape[0]} cells, {w:.1f} x {h:.1f} m) and {png}")
    return 0


def cmd_train(a) -> int:
    from .analysis.report import finalize
    from .learn.runconfig import TrainConfig
    from .learn.train import TrainingStopped, train_from_cli

    try:
        run_dir = train_from_cli(a.config, a.resume, a.seed, a.total_timesteps, ["python", "-m", "training", *sys.argv[1:]], init_model=a.init_model)
    except TrainingStopped as e:
        print(e, file=sys.stderr)
        return 128 + e.signum
    cfg = TrainConfig.load(run_dir / "config.yaml")
    if cfg.test_episodes > 0:  # the run's report: best vs final re-scored, policy.onnx, the unseen lakes
        res = finalize(run_dir, maps_dir=cfg.test_maps_dir, episodes=cfg.test_episodes, seed=0)
        print(f"unseen maps: success {res['success_rate']:.3f}, depth breaks {res['depth_break_rate']:.3f} -> {run_dir / 'eval_test.json'}")
    print(f"run directory: {run_dir}")
    return 0


def _world_overrides(a) -> dict:
    """--randomization and every --set KEY=VALUE as world-config overrides
    (ValueError on a malformed one)."""
    import yaml

    from .analysis.evaluate import merge_config

    overrides = {"randomization": a.randomization} if a.randomization else {}
    for item in a.set:
        key, sep, raw = item.partition("=")
        parts = key.strip().split(".")
        if not sep or not all(parts):
            raise ValueError(f"--set {item!r}: expected KEY=VALUE with a dotted world-config key, e.g. randomization.gnss_noise_m=0.05")
        one = yaml.safe_load(raw)
        for part in reversed(parts):
            one = {part: one}
        overrides = merge_config(overrides, one)  # a named --randomization is expanded to its fields first
    return overrides


def cmd_evaluate(a) -> int:
    from .analysis.evaluate import evaluate, write_episodes_csv

    if a.max_steps is not None and a.max_steps < 1:
        print(f"--max-steps: must be >= 1, got {a.max_steps}", file=sys.stderr)
        return 2
    try:
        overrides = _world_overrides(a)
        if a.escape:  # the companion's default escape, under any --set escape.*
            import dataclasses

            from companion.escape import MISSION_DEFAULT

            from .analysis.evaluate import merge_config

            overrides = merge_config({"escape": dataclasses.asdict(MISSION_DEFAULT)}, overrides)
        if a.max_steps is not None:
            overrides["max_steps"] = a.max_steps
        res, ep = evaluate(a.policy, a.maps, episodes=a.episodes, seed=a.seed, config_overrides=overrides, paired=a.paired, prior=a.prior)
    except (TypeError, ValueError) as e:
        print(f"evaluate: {e}", file=sys.stderr)
        return 2
    _write_json(a.json, res)
    if a.json:
        csv_path = Path(a.json).with_suffix(".episodes.csv")
        write_episodes_csv(csv_path, ep)
        print(f"wrote {csv_path}", file=sys.stderr)
    return 0


def cmd_export(a) -> int:
    from .learn.export import export_onnx, max_abs_difference

    out = export_onnx(a.model, a.out)
    diff = max_abs_difference(a.model, out)
    print(f"wrote {out}; max |onnx - sb3| over 1000 observations: {diff:.2e}")
    return 0 if diff <= 1e-5 else 1


def cmd_compare(a) -> int:
    from .analysis.compare import compare, markdown, write_json

    try:
        rows = compare(a.evaluations)
    except (FileNotFoundError, ValueError) as e:
        print(f"compare: {e}", file=sys.stderr)
        return 2
    text = markdown(rows)
    print(text, end="")
    if a.json:
        write_json(rows, a.json)
    if a.md:
        from companion.atomic import write_text_atomic

        write_text_atomic(a.md, text)
    return 0


def cmd_ensemble(a) -> int:
    from companion.policy import OnnxPolicy

    from .learn.ensemble import ensemble_onnx

    try:
        out = ensemble_onnx(a.policies, a.out)
    except (FileNotFoundError, ValueError) as e:
        print(f"ensemble: {e}", file=sys.stderr)
        return 2
    pol = OnnxPolicy(out)
    print(f"wrote {out}: the mean action of {len(a.policies)} policies, observation {pol.variant!r} ({pol.obs_size} inputs)")
    return 0


def cmd_ensemble_select(a) -> int:
    from .analysis.ensemble_select import select_ensemble

    try:
        rep = select_ensemble(
            a.policies, a.maps, a.out, episodes=a.episodes, seed=a.seed, config_overrides=_world_overrides(a),
            break_weight=a.break_weight, max_members=a.max_members, json_path=a.json, priors=a.prior,
        )
    except (FileNotFoundError, TypeError, ValueError) as e:
        print(f"ensemble-select: {e}", file=sys.stderr)
        return 2
    r = rep["chosen_result"]
    print(
        f"wrote {rep['out']}: {len(rep['chosen'])} of {len(rep['candidates'])} networks, on {a.maps}: "
        f"success {100 * r['success_rate']:.1f} %, depth breaks {100 * r['depth_break_rate']:.1f} % ({len(rep['sets'])} sets scored)"
    )
    return 0


def cmd_distill(a) -> int:
    from .learn.distill import DistillConfig, distill

    try:
        cfg = DistillConfig(teacher=a.teacher, variant=a.variant, out=a.out, iterations=a.iterations, steps_per_iteration=a.steps,
                            n_envs=a.boats, epochs=a.epochs, beta=a.beta, maps_dir=a.maps, val_maps_dir=a.val_maps,
                            val_episodes=a.val_episodes, seed=a.seed)
        distill(cfg, argv=sys.argv)
    except (FileNotFoundError, ValueError) as e:
        print(f"distill: {e}", file=sys.stderr)
        return 2
    return 0


def cmd_finalize(a) -> int:
    from .analysis.report import finalize

    res = finalize(a.run, maps_dir=a.maps, episodes=a.episodes, seed=a.seed, rescore_episodes=a.rescore)
    _write_json(None, res)
    return 0


def cmd_report(a) -> int:
    from .analysis.report import write_report

    path = write_report(a.runs, a.out)
    print(f"wrote {path}")
    return 0


def cmd_train_lstm(a) -> int:
    from .learn.lstm import train_lstm

    res = train_lstm(a.maps, a.out, boats=a.boats, steps=a.steps, epochs=a.epochs, hidden=a.hidden, seed=a.seed)
    _write_json(None, res)
    return 0


def cmd_sweep(a) -> int:
    from .analysis.report import write_report
    from .learn.sweep import jobs_for, run_local, run_ray

    jobs = jobs_for(a.configs.split(","), [int(x) for x in a.seeds.split(",")], a.total_timesteps)
    print(f"{len(jobs)} jobs: " + ", ".join(j.name for j in jobs))
    if a.dry_run:
        for j in jobs:
            print(" ".join(j.argv()))
        return 0
    results = run_ray(jobs, a.ray, a.cpus_per_job, Path(a.logs)) if a.ray else run_local(jobs, a.parallel, Path(a.logs))
    failed = [j.name for j, rc, _ in results if rc != 0]
    if a.report:
        print(f"wrote {write_report(a.runs, a.report)}")
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


def map_dir(text: str) -> str:
    """A directory holding map files (.npz)."""
    if not any(Path(existing_dir(text)).glob("*.npz")):
        raise argparse.ArgumentTypeError(f"{text}: no map files (.npz) in it (`python -m training generate-maps` writes data/maps/)")
    return text


def policy_or_baseline(text: str):
    """An ONNX policy, or baseline:goal_seeking / baseline:band_follower."""
    return text if text.startswith("baseline:") else onnx_policy(text)


def _world_args(p) -> None:
    """--randomization and --set: the world a policy runs in, on top of its training world's."""
    p.add_argument(
        "--randomization",
        choices=("none", "deployment", "deployment_no_compass"),
        help="override the policy's training world: none, deployment (what the boat with its compass sees) or deployment_no_compass",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="any world-config field, dotted, the value as YAML (repeatable): e.g. randomization.gnss_noise_m=0.05, mixer.slew_per_s=4, randomization.sbes_noise_m=[0.08,0.08]",
    )


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m training", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)

    g = sub.add_parser("generate-maps", help="random lakes: train and unseen test maps (.npz + PNG)")
    g.add_argument("--out", default="data/maps", help="writes OUT/train, OUT/val and OUT/test (default: data/maps)")
    g.add_argument("--train", type=int_at_least(0), default=120, help="training maps (default 120)")
    g.add_argument("--val", type=int_at_least(0), default=20, help="held-out maps for evaluation during training (default 20)")
    g.add_argument("--test", type=int_at_least(0), default=100, help="unseen test maps, disjoint seeds (default 100)")
    g.add_argument("--depth-limit", type=number(0.5, 100), default=3.0, help="L_d in metres the lakes are built around")
    g.add_argument("--no-png", action="store_true", help="skip the PNG of each map")
    g.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a lake-generator field (training.sim.maps.LakeConfig), the value as YAML (repeatable): "
        "e.g. gentler lakes with holes=[0,0] islands=[0,0] max_depth_m=[3.3,4.0]; the fields used go to OUT/lake_config.yaml",
    )
    g.set_defaults(func=cmd_generate_maps)

    b = sub.add_parser("bench", help="env-steps/s of the vectorized world vs a gymnasium SyncVectorEnv (--sac: SAC's gradient steps/s)")
    b.add_argument("--maps", type=map_dir, default="data/maps/train")
    b.add_argument("--n-envs", type=int_at_least(1), default=256)
    b.add_argument("--steps", type=int_at_least(1), default=400)
    b.add_argument("--sync-steps", type=int_at_least(1), default=40)
    b.add_argument("--variants", default="gp,privileged,no_gp", help="comma-separated; the first is the headline")
    b.add_argument("--json", type=writable_output, help="write the results here")
    b.add_argument("--no-neighbour", action="store_true", help="skip the second timing beside a CPU-bound process the bench starts")
    b.add_argument("--sac", action="store_true", help="instead: SAC gradient steps/s for 2x256, 2x128 and 2x64 networks on 2 and 1 torch threads")
    b.set_defaults(func=cmd_bench)

    d = sub.add_parser("difficulty", help="how often the straight line is unsafe; a depth-blind controller's success")
    d.add_argument("--maps", type=map_dir, default="data/maps/test")
    d.add_argument("--episodes", type=int_at_least(1), default=1000)
    d.add_argument("--seed", type=int, default=0)
    d.add_argument("--json", type=writable_output)
    d.set_defaults(func=cmd_difficulty)

    m = sub.add_parser("mixer-cases", help="regenerate protocol/vectors/mixer_cases.json")
    m.add_argument("--out")
    m.set_defaults(func=cmd_mixer_cases)

    e = sub.add_parser("gp-vs-exact", help="RMSE and update time of the belief vs an exact GP (scikit-learn)")
    e.add_argument("--maps", type=map_dir, default="data/maps/test")
    e.add_argument("--trajectories", type=int_at_least(1), default=10)
    e.add_argument("--seed", type=int, default=0)
    e.add_argument("--plot", type=writable_output, help="PNG of one trajectory's maps")
    e.add_argument("--json", type=writable_output)
    e.set_defaults(func=cmd_gp_vs_exact)

    i = sub.add_parser("import-survey", help="an xyz survey CSV (x,y,depth or lat,lon,depth) -> a .npz map + PNG")
    i.add_argument("csv", type=existing_file, help="an x,y,depth or lat,lon,depth CSV, or a map (.npz) made by `companion survey`")
    i.add_argument("--out", required=True, type=writable_output, help="the .npz to write")
    i.add_argument("--resolution", type=number(0, 100, lo_open=True), default=0.1, help="cell size in metres (default 0.1)")
    i.add_argument("--margin", type=number(0, 1000), default=2.0, help="metres of border around the survey")
    i.add_argument("--max-gap", type=number(0, 1000, lo_open=True), default=2.0, help="cells farther than this from any point become unknown (NaN)")
    i.add_argument("--depth-limit", type=number(0, 100, lo_open=True), default=3.0, help="L_d drawn on the PNG")
    i.set_defaults(func=cmd_import_survey)

    t = sub.add_parser("train", help="SAC on the vectorized world (YAML config per variant)")
    t.add_argument("--config", type=existing_file, help="e.g. training/training/configs/gp.yaml")
    t.add_argument("--resume", type=existing_dir, help="a run directory: continue from its last checkpoint")
    t.add_argument("--seed", type=int)
    t.add_argument("--total-timesteps", type=int_at_least(1))
    t.add_argument("--init-model", type=existing_file, help="start from this model's networks (fine-tuning)")
    t.set_defaults(func=cmd_train)

    v = sub.add_parser("evaluate", help="run an ONNX policy (or baseline:goal_seeking / baseline:band_follower) on maps")
    v.add_argument("--policy", required=True, type=policy_or_baseline)
    v.add_argument("--maps", type=map_dir, default="data/maps/test")
    v.add_argument("--episodes", type=int_at_least(1), default=1000)
    v.add_argument("--seed", type=int, default=0, help="another seed, other episodes (none shared with seed 0's)")
    v.add_argument("--json", type=writable_output, help="metrics here, and every episode in the .episodes.csv beside it")
    v.add_argument("--max-steps", type=int_at_least(1), help="episode time limit in steps (default: the policy's training world, 400 = 80 s)")
    v.add_argument(
        "--escape",
        action="store_true",
        help="as the companion flies: a parked boat is shown a turned target for a while (companion.escape; tune with --set escape.stuck_s=...)",
    )
    v.add_argument(
        "--paired",
        action="store_true",
        help="episode j drawn from (seed, j) alone: every policy run with the same maps, seed, episodes and world meets the same episodes (compare them with `compare`)",
    )
    v.add_argument(
        "--prior",
        default="none",
        metavar="none|true|surveys:K|campaign:K",
        help="route on a prior chart of each lake (companion.route): none (default, as before), true (the true map: the upper bound), surveys:K (what K earlier missions of the policy on the lake measured, flown without a route) or campaign:K (the same K missions one after another, each after the first routed on the lake memory of the ones before, as docs/field.md's workflow)",
    )
    _world_args(v)
    v.set_defaults(func=cmd_evaluate)

    pe = sub.add_parser("probe-error", help="the belief's probe gradients against the true map's, per extrapolation baseline, on the same readings")
    pe.add_argument("--policy", required=True, type=onnx_policy, help="the ONNX policy that drives the boats (a belief variant)")
    pe.add_argument("--maps", type=map_dir, default="data/maps/test")
    pe.add_argument("--baselines", type=number(0, 50), nargs="+", default=[0.0, 1.0], help="extrapolation_baseline_m of each shadow belief (m)")
    pe.add_argument("--boats", type=int_at_least(1), default=100)
    pe.add_argument("--steps", type=int_at_least(1), default=400)
    pe.add_argument("--seed", type=int, default=0)
    pe.add_argument("--plane", action="append", metavar="KEY=VALUE[,KEY=VALUE]", help="also compare a plane fit with these settings changed (repeatable), e.g. readings=24,lengthscale_m=4")
    pe.add_argument(
        "--belief",
        action="append",
        metavar="NAME:KEY=VALUE[,KEY=VALUE]",
        help="also compare a shadow belief with these settings changed (repeatable): BeliefConfig fields, probe_m, reference=reading|mean; e.g. l1:lengthscale_m=1",
    )
    pe.add_argument("--driver", choices=["policy", "weave"], default="policy", help="who drives: the policy, or a scripted weave to the target")
    pe.add_argument("--json", type=writable_output)
    _world_args(pe)
    pe.set_defaults(func=cmd_probe_error)

    ba = sub.add_parser("break-anatomy", help="how a policy's depth breaks happen: time in the margin before the limit, what it commanded there")
    ba.add_argument("--policy", required=True, type=onnx_policy, help="an ONNX policy")
    ba.add_argument("--maps", type=map_dir, default="data/maps/val")
    ba.add_argument("--boats", type=int_at_least(1), default=100)
    ba.add_argument("--steps", type=int_at_least(1), default=2000, help="decision steps of every boat (auto-reset)")
    ba.add_argument("--margin", type=number(0, 10, lo_open=True), default=0.5, help="metres inside either limit that count as the margin (default 0.5)")
    ba.add_argument("--seed", type=int, default=0)
    ba.add_argument("--json", type=writable_output)
    _world_args(ba)
    ba.set_defaults(func=cmd_break_anatomy)

    x = sub.add_parser("export", help="SB3 SAC model -> ONNX (checked against the SB3 actor)")
    x.add_argument("--model", required=True, type=existing_file)
    x.add_argument("--out", required=True, type=writable_output)
    x.set_defaults(func=cmd_export)

    cp = sub.add_parser("compare", help="policies on the same episodes (evaluate --paired): paired differences, 95 %% intervals, McNemar's test")
    cp.add_argument("evaluations", nargs="+", type=existing_file, help="evaluate --json outputs (or their .episodes.csv); the first is the reference")
    cp.add_argument("--json", type=writable_output, help="the comparison here")
    cp.add_argument("--md", type=writable_output, help="the Markdown table here")
    cp.set_defaults(func=cmd_compare)

    en = sub.add_parser("ensemble", help="several ONNX policies -> one whose action is their mean (observations must nest, e.g. gp in gp_plane)")
    en.add_argument("policies", nargs="+", type=onnx_policy, help="exported ONNX policies")
    en.add_argument("--out", required=True, type=writable_output)
    en.set_defaults(func=cmd_ensemble)

    es = sub.add_parser(
        "ensemble-select",
        help="which networks to average: greedy forward selection by paired evaluations on fresh lakes (choose there, report on the test lakes)",
    )
    es.add_argument("policies", nargs="+", type=onnx_policy, help="the candidates: exported ONNX policies whose observations nest")
    es.add_argument(
        "--maps",
        type=map_dir,
        required=True,
        help="the lakes it chooses on: not the 20 validation lakes the runs chose their snapshots on, but fresh ones (generate-maps --out data/maps_select --train 0 --val 100 --test 0)",
    )
    es.add_argument("--out", required=True, type=writable_output, help="the chosen ensemble (or the one network) here")
    es.add_argument("--json", type=writable_output, help="every scored set here, written as each is scored")
    es.add_argument("--episodes", type=int_at_least(1), default=1000)
    es.add_argument("--seed", type=int, default=0)
    es.add_argument("--break-weight", type=number(0), default=1.0, help="score = success rate - this x depth-break rate (default 1)")
    es.add_argument("--max-members", type=int_at_least(1), help="at most this many networks (default: no limit)")
    es.add_argument(
        "--prior",
        nargs="+",
        default=["none"],
        metavar="none|true|surveys:K|campaign:K",
        help="score every set under each of these evaluate --prior settings and average (default: none); e.g. --prior none surveys:3 keeps the routed repeat-mission figure in the choice",
    )
    _world_args(es)
    es.set_defaults(func=cmd_ensemble_select)

    di = sub.add_parser("distill", help="DAgger: a policy of --variant taught by a trained policy that sees more (e.g. privileged -> gp)")
    di.add_argument("--teacher", required=True, type=existing_file, help="the teacher's SB3 model (a run's best_model.zip; world_config.yaml beside it or in its run)")
    di.add_argument("--variant", default="gp", help="the student's observation variant")
    di.add_argument("--out", required=True, help="directory: student.zip, world_config.yaml, distill.csv")
    di.add_argument("--iterations", type=int_at_least(1), default=6)
    di.add_argument("--steps", type=int_at_least(1), default=1500, help="decision steps of every boat per iteration")
    di.add_argument("--boats", type=int_at_least(1), default=64)
    di.add_argument("--epochs", type=int_at_least(1), default=6, help="passes over all labels per iteration")
    di.add_argument("--beta", type=number(0, 1), default=0.5, help="iteration k hands an episode to the teacher with probability beta**k")
    di.add_argument("--maps", type=map_dir, help="lakes to collect on (default: the teacher's)")
    di.add_argument("--val-maps", type=map_dir, default="data/maps/val")
    di.add_argument("--val-episodes", type=int_at_least(1), default=500)
    di.add_argument("--seed", type=int, default=0)
    di.set_defaults(func=cmd_distill)

    lt = sub.add_parser("train-lstm", help="the LSTM baseline's gradient estimator (frozen, numpy runtime)")
    lt.add_argument("--maps", type=map_dir, default="data/maps/train")
    lt.add_argument("--out", type=writable_output, default="models/gradient_lstm.npz")
    lt.add_argument("--boats", type=int_at_least(1), default=64)
    lt.add_argument("--steps", type=int_at_least(1), default=1000, help="logged steps per boat (64 x 1000 ~ the paper's 65 k)")
    lt.add_argument("--epochs", type=int_at_least(1), default=40)
    lt.add_argument("--hidden", type=int_at_least(1), default=64)
    lt.add_argument("--seed", type=int, default=0)
    lt.set_defaults(func=cmd_train_lstm)

    f = sub.add_parser("finalize", help="a run's best model -> policy.onnx, evaluated on unseen maps -> eval_test.json")
    f.add_argument("run", type=existing_dir)
    f.add_argument("--maps", type=map_dir, default="data/maps/test")
    f.add_argument("--episodes", type=int_at_least(0), default=1000)
    f.add_argument("--seed", type=int, default=0)
    f.add_argument(
        "--rescore",
        type=int_at_least(0),
        default=None,
        metavar="N",
        help="fresh held-out episodes per candidate (kept snapshots, final model) to choose the exported one by (default: the run's rescore_episodes, 1000; 0: best_model.zip)",
    )
    f.set_defaults(func=cmd_finalize)

    r = sub.add_parser("report", help="runs -> the paper's tables (Markdown) and learning curves (PNG)")
    r.add_argument("--runs", nargs="+", default=["runs/train"], help="directories of runs (several: read in order, a run in two read once)")
    r.add_argument("--out", default="training/results")
    r.set_defaults(func=cmd_report)

    w = sub.add_parser("sweep", help="the tables' grid (configs x seeds) as local processes or on a Ray cluster")
    w.add_argument("--configs", default="gp,privileged,no_gp", help="config names under training/training/configs or YAML paths")
    w.add_argument("--seeds", default="0,1,2")
    w.add_argument("--total-timesteps", type=int_at_least(1), help="override every config's budget")
    w.add_argument("--parallel", type=int_at_least(1), default=1, help="local jobs at once (each uses 2 threads)")
    w.add_argument("--ray", help="Ray cluster address (ray://host:10001 or auto); default: local processes")
    w.add_argument("--cpus-per-job", type=int_at_least(1), default=2)
    w.add_argument("--logs", default="runs/sweep")
    w.add_argument("--runs", default="runs/train", help="where the runs land (for the report)")
    w.add_argument("--report", help="write the tables here when done (e.g. training/results)")
    w.add_argument("--dry-run", action="store_true", help="print the commands only")
    w.set_defaults(func=cmd_sweep)

    s = sub.add_parser("demo", help="a few boats on an unseen lake; PNG of their trajectories")
    s.add_argument("--maps", type=map_dir, default="data/maps/test")
    s.add_argument("--out", default="runs/demo")
    s.add_argument("--boats", type=int_at_least(1), default=6)
    s.add_argument("--seed", type=int, default=0)
    s.set_defaults(func=cmd_demo)
    return p


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as e:  # argparse: --help (0) or a bad argument (2, its message printed)
        return e.code if isinstance(e.code, int) else 2
    try:
        return args.func(args)
    except (FileNotFoundError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
