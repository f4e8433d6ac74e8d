"""Smoke tests: the real training entry point with tiny budgets."""

import csv
import json
import shutil
from pathlib import Path

import pytest
import yaml

from training.cli import main as cli
from training.learn.train import TrainConfig


def write_config(tmp_path, lake_dir, total=600):
    cfg = {
        "name": "smoke",
        "total_timesteps": total,
        "n_envs": 4,
        "world": {"variant": "gp", "maps_dir": str(lake_dir), "max_steps": 50},
        "sac": {"learning_starts": 100, "gradient_steps": 1, "buffer_size": 5000, "batch_size": 32, "net_arch": [32, 32]},
        "eval_maps_dir": str(lake_dir),
        "eval_every_steps": 300,
        "eval_episodes": 8,
        "checkpoint_every_steps": 300,
        "test_maps_dir": str(lake_dir),
        "test_episodes": 10,
        "keep_snapshots": 1,
        "rescore_episodes": 6,
        "runs_dir": str(tmp_path / "runs"),
    }
    path = tmp_path / "smoke.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def test_train_writes_model_config_logs_and_eval_then_resumes(tmp_path, lake_dir):
    path = write_config(tmp_path, lake_dir)
    assert cli(["train", "--config", str(path)]) == 0
    (run,) = (tmp_path / "runs").iterdir()
    assert run.name.startswith("gp__smoke__0__")
    for name in ("final_model.zip", "best_model.zip", "config.yaml", "world_config.yaml", "command.txt", "progress.csv", "policy.onnx", "eval_test.json"):
        assert (run / name).exists(), name
    assert list(run.glob("events.out.tfevents.*"))
    with open(run / "eval.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["timesteps"]) for r in rows] == [300, 600]
    assert all(0.0 <= float(r["success_rate"]) <= 1.0 for r in rows)
    assert TrainConfig.load(run / "config.yaml").world["variant"] == "gp"
    # One snapshot kept (keep_snapshots: 1): the best held-out evaluation's, the earlier of equals.
    scores = [float(r["success_rate"]) for r in rows]
    best_step = int(rows[scores.index(max(scores))]["timesteps"])
    assert [p.name for p in (run / "snapshots").iterdir()] == [f"step_{best_step:09d}.zip"]
    # finalize re-scored it and the final model on fresh held-out episodes and exported the better.
    with open(run / "rescore.csv") as f:
        rescored = list(csv.DictReader(f))
    assert [r["model"] for r in rescored] == [f"snapshots/step_{best_step:09d}.zip", "final_model.zip"]
    (chosen,) = [r for r in rescored if r["selected"] == "1"]
    assert float(chosen["score"]) == max(float(r["score"]) for r in rescored)
    assert json.loads((run / "eval_test.json").read_text())["model"] == chosen["model"]
    assert (run / "selected_model.zip").read_bytes() == (run / chosen["model"]).read_bytes()
    # Resume to a larger budget: continues from the checkpoint, appends to eval.csv -- in the world
    # the run began in, though a default changed since (as the belief's did): a length-scale no
    # default has, written to the run's world as if it had been the default then.
    wc = yaml.safe_load((run / "world_config.yaml").read_text())
    wc["belief"]["lengthscale_m"] = 2.5
    (run / "world_config.yaml").write_text(yaml.safe_dump(wc, sort_keys=False))
    assert cli(["train", "--resume", str(run), "--total-timesteps", "900"]) == 0
    assert yaml.safe_load((run / "world_config.yaml").read_text())["belief"]["lengthscale_m"] == 2.5
    from companion.policy import OnnxPolicy

    assert OnnxPolicy(run / "policy.onnx").world_config["belief"]["lengthscale_m"] == 2.5  # finalize exported the resumed run's world
    with open(run / "eval.csv") as f:
        steps = [int(r["timesteps"]) for r in csv.DictReader(f)]
    assert steps == [300, 600, 900]
    with open(run / "eval.csv") as f:
        walls = [float(r["wall_s"]) for r in csv.DictReader(f)]
    assert walls == sorted(walls)  # the resumed part's wall time goes on from the checkpoint's
    assert (run / "progress_to_600.csv").stat().st_size > 0 and (run / "progress.csv").exists()  # SB3's first log kept
    assert (run / "checkpoints" / "last_step.txt").read_text().strip() == "900"
    assert len((run / "command.txt").read_text().splitlines()) == 2
    # The report turns the run into the tables and a curve.
    out = tmp_path / "results"
    assert cli(["report", "--runs", str(tmp_path / "runs"), "--out", str(out)]) == 0
    md = (out / "tables.md").read_text()
    assert f"| `{run.name}` | gp-smoke-net32 |" in md and (out / "learning_curves.png").stat().st_size > 5000  # not a paper row: its own key
    assert list(out.glob("trajectories_gp-smoke-net32_seed0.png"))  # tracks over the map with the belief


def test_keep_snapshot_keeps_the_best_n_and_the_earlier_of_equals(tmp_path):
    from stable_baselines3 import SAC

    from training.learn.train import keep_snapshot, snapshot_path

    model = SAC("MlpPolicy", "Pendulum-v1", buffer_size=100, learning_starts=10, batch_size=8, policy_kwargs={"net_arch": [8]}, seed=0, device="cpu")
    top = []
    for step, score in ((100, 0.2), (200, 0.5), (300, 0.3), (400, 0.5), (500, 0.1), (600, 0.6)):
        keep_snapshot(model, tmp_path, step, score, 3, top)
    assert top == [(0.6, 600), (0.5, 200), (0.5, 400)]
    assert sorted(p.name for p in (tmp_path / "snapshots").iterdir()) == [snapshot_path(tmp_path, s).name for s in (200, 400, 600)]
    keep_snapshot(model, tmp_path, 700, 0.5, 3, top)  # equal to the worst kept: the earlier one stays
    assert [s for _, s in top] == [600, 200, 400] and not snapshot_path(tmp_path, 700).exists()
    keep_snapshot(model, tmp_path / "none", 100, 0.9, 0, [])  # keep 0: nothing written
    assert not (tmp_path / "none").exists()


def test_a_checkpoint_stopped_mid_write_leaves_the_previous_one_whole(tmp_path, monkeypatch):
    from stable_baselines3 import SAC

    from training.learn.train import complete_checkpoint, save_checkpoint

    model = SAC("MlpPolicy", "Pendulum-v1", buffer_size=200, learning_starts=10, batch_size=8, policy_kwargs={"net_arch": [8]}, seed=0, device="cpu")
    model.learn(20)
    save_checkpoint(model, tmp_path)
    assert (tmp_path / "checkpoints" / "last_step.txt").read_text().strip() == "20"
    model.learn(20, reset_num_timesteps=False)

    def stopped(path):  # Ctrl-C while the replay buffer is being written
        Path(path).write_bytes(b"partial")
        raise KeyboardInterrupt

    monkeypatch.setattr(model, "save_replay_buffer", stopped)
    with pytest.raises(KeyboardInterrupt):
        save_checkpoint(model, tmp_path)
    ck = complete_checkpoint(tmp_path)
    assert ck == tmp_path / "checkpoints" and (ck / "last_step.txt").read_text().strip() == "20"
    assert SAC.load(ck / "last_model.zip", device="cpu").num_timesteps == 20  # the model of that step, not the newer one
    model2 = SAC.load(ck / "last_model.zip", device="cpu")
    model2.load_replay_buffer(ck / "last_replay_buffer.pkl")
    assert model2.replay_buffer.size() == 20
    monkeypatch.undo()
    save_checkpoint(model, tmp_path)  # the next checkpoint replaces it and clears the partial one
    assert (tmp_path / "checkpoints" / "last_step.txt").read_text().strip() == "40"
    assert not (tmp_path / "checkpoints.new").exists() and not (tmp_path / "checkpoints.old").exists()
    # Stopped between the renames: the new checkpoint is whole but not yet in place.
    (tmp_path / "checkpoints").rename(tmp_path / "checkpoints.new")
    assert complete_checkpoint(tmp_path) == tmp_path / "checkpoints"
    assert (tmp_path / "checkpoints" / "last_step.txt").read_text().strip() == "40"
    shutil.rmtree(tmp_path / "checkpoints")
    assert complete_checkpoint(tmp_path) is None


def test_ppo_trains_exports_and_resumes(tmp_path, lake_dir):
    path = write_config(tmp_path, lake_dir, total=256)
    cfg = yaml.safe_load(path.read_text())
    del cfg["sac"]
    cfg.update(algo="ppo", eval_every_steps=128, checkpoint_every_steps=128, ppo={"n_steps": 32, "batch_size": 64, "n_epochs": 2, "net_arch": [32, 32], "log_std_init": -1.5})
    path.write_text(yaml.safe_dump(cfg))
    assert cli(["train", "--config", str(path)]) == 0
    (run,) = (tmp_path / "runs").iterdir()
    assert run.name.startswith("ppo-gp__smoke__0__")
    saved = yaml.safe_load((run / "config.yaml").read_text())
    assert saved["ppo"]["n_steps"] == 32 and "sac" not in saved  # only the algorithm's own settings
    res = json.loads((run / "eval_test.json").read_text())
    assert res["onnx_max_abs_difference"] <= 1e-5  # the ONNX acts as SB3's PPO predict does
    assert not (run / "checkpoints" / "last_replay_buffer.pkl").exists()
    from training.learn.export import load_model

    assert load_model(run / "final_model.zip").policy_kwargs["log_std_init"] == -1.5
    assert cli(["train", "--resume", str(run), "--total-timesteps", "512"]) == 0
    assert (run / "checkpoints" / "last_step.txt").read_text().strip() == "512"
    with open(run / "eval.csv") as f:
        assert [int(r["timesteps"]) for r in csv.DictReader(f)] == [128, 256, 384, 512]
    from training.analysis.report import load_runs

    assert [r["key"] for r in load_runs(tmp_path / "runs")] == ["ppo-gp-smoke-net32"]  # never a seed of SAC's gp row
    bad = dict(cfg, init_model=str(run / "final_model.zip"))
    path.write_text(yaml.safe_dump(bad))
    with pytest.raises(ValueError, match="ppo takes neither"):
        TrainConfig.load(path)


def test_bad_train_config_fails_before_training(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("name: x\nwrold: {}\n")
    with pytest.raises(ValueError, match="unknown keys \\['wrold'\\]"):
        TrainConfig.load(p)
    p.write_text("name: x\nworld: {variant: gps}\n")
    with pytest.raises(ValueError, match="variant"):
        TrainConfig.load(p)
    assert cli(["train", "--config", str(p)]) == 2


def test_init_model_fine_tunes_from_another_run(tmp_path, lake_dir):
    path = write_config(tmp_path, lake_dir, total=300)
    assert cli(["train", "--config", str(path)]) == 0
    (first,) = (tmp_path / "runs").iterdir()
    cfg = yaml.safe_load(path.read_text())
    cfg["name"] = "tuned"
    cfg["world"]["randomization"] = "deployment"
    path.write_text(yaml.safe_dump(cfg))
    assert cli(["train", "--config", str(path), "--init-model", str(first / "final_model.zip")]) == 0
    tuned = next(p for p in (tmp_path / "runs").iterdir() if "tuned" in p.name)
    assert (tuned / "final_model.zip").exists()
    assert TrainConfig.load(tuned / "config.yaml").init_model == str(first / "final_model.zip")
    assert yaml.safe_load((tuned / "world_config.yaml").read_text())["randomization"]["latency_mean_s"] > 0


def test_sweep_runs_the_grid_as_local_processes_and_reports(tmp_path, lake_dir):
    path = write_config(tmp_path, lake_dir, total=200)
    cfg = yaml.safe_load(path.read_text())
    cfg["eval_every_steps"] = 100
    cfg["name"] = "paper"  # the tables' rows are the paper's settings; other names get rows of their own
    for variant in ("gp", "no_gp"):
        c = dict(cfg, world=dict(cfg["world"], variant=variant))
        (tmp_path / f"{variant}.yaml").write_text(yaml.safe_dump(c))
    configs = f"{tmp_path / 'gp.yaml'},{tmp_path / 'no_gp.yaml'}"
    assert cli(["sweep", "--configs", configs, "--seeds", "0,1", "--dry-run"]) == 0
    rc = cli(["sweep", "--configs", configs, "--seeds", "0", "--parallel", "2", "--logs", str(tmp_path / "logs"), "--runs", str(tmp_path / "runs"), "--report", str(tmp_path / "results")])
    assert rc == 0
    runs = sorted(p.name.split("__")[0] for p in (tmp_path / "runs").iterdir())
    assert runs == ["gp", "no_gp"]
    md = (tmp_path / "results" / "tables.md").read_text()
    assert "| Ours (gp), 2×32 networks | 1 |" in md and "| w/o GP, 2×32 networks | 1 |" in md  # the tiny test networks
    assert cli(["sweep", "--configs", "nonsense", "--seeds", "0", "--dry-run"]) == 2  # "neither a YAML file nor one of ..."


def test_sweep_runs_on_a_ray_instance(tmp_path, lake_dir):
    pytest.importorskip("ray")  # a dev dependency; users without Ray keep the local path
    path = write_config(tmp_path, lake_dir, total=200)
    cfg = yaml.safe_load(path.read_text())
    cfg.update(eval_every_steps=100, name="paper")
    (tmp_path / "gp.yaml").write_text(yaml.safe_dump(cfg))
    rc = cli(["sweep", "--configs", str(tmp_path / "gp.yaml"), "--seeds", "0", "--ray", "local", "--cpus-per-job", "1", "--logs", str(tmp_path / "logs"), "--runs", str(tmp_path / "runs"), "--report", str(tmp_path / "results")])
    assert rc == 0
    (run,) = (tmp_path / "runs").iterdir()
    assert run.name.startswith("gp__paper__0__") and (run / "eval_test.json").exists()
    assert "unseen maps: success" in (tmp_path / "logs" / "gp__seed0.log").read_text()  # the worker's output came back
    assert "| Ours (gp), 2×32 networks | 1 |" in (tmp_path / "results" / "tables.md").read_text()


def test_report_counts_runs_of_one_seed_once_the_newest(tmp_path):
    import yaml

    from training.analysis.report import load_runs, one_per_seed, tables_markdown

    for name, variant, seed, sr in (("gp__paper__0__20260101-100000", "gp", 0, 0.5), ("gp__paper__0__20260102-100000", "gp", 0, 0.7), ("gp__paper__1__20260101-120000", "gp", 1, 0.6)):
        d = tmp_path / name
        d.mkdir()
        (d / "config.yaml").write_text(yaml.safe_dump({"name": "paper", "seed": seed, "world": {"variant": variant}}))
        (d / "eval_test.json").write_text(json.dumps({"success_rate": sr, "efficiency_score": 0.1, "depth_break_rate": 0.1, "velocity_smoothness": 0.1, "heading_smoothness": 0.1, "episodes": 10}))
    runs = load_runs(tmp_path)
    kept = one_per_seed(runs)
    assert sorted(Path(r["dir"]).name for r in kept) == ["gp__paper__0__20260102-100000", "gp__paper__1__20260101-120000"]
    row = next(line for line in tables_markdown(runs).splitlines() if line.startswith("| Ours (gp)"))
    assert "| 2 |" in row and "65.00 ± 7.07" in row  # (70 + 60) / 2, not the stale 50


def test_report_reads_several_run_directories_and_each_run_once(tmp_path):
    import yaml

    from training.analysis.report import write_report

    metrics = {"efficiency_score": 0.1, "depth_break_rate": 0.1, "velocity_smoothness": 0.1, "heading_smoothness": 0.1, "episodes": 10}

    def run(parent, name, seed, sr):
        d = tmp_path / parent / name
        d.mkdir(parents=True)
        (d / "config.yaml").write_text(yaml.safe_dump({"name": "paper", "seed": seed, "world": {"variant": "gp"}}))
        (d / "eval_test.json").write_text(json.dumps({"success_rate": sr, **metrics}))

    run("train", "gp__paper__1__20260102-100000", 1, 0.6)  # this session's run
    run("results", "gp__paper__0__20260101-100000", 0, 0.8)  # committed earlier, its policy not kept
    run("results", "gp__paper__1__20260102-100000", 1, 0.1)  # a stale copy of the run above
    run("results", "gp__paper__0__20251231-100000", 0, 0.2)  # an older try of seed 0
    out = tmp_path / "out"
    out.mkdir()
    (out / "trajectories_gp_seed0.png").write_bytes(b"png")  # plotted when the run had its policy
    md = write_report([tmp_path / "train", tmp_path / "results"], out).read_text()
    row = next(line for line in md.splitlines() if line.startswith("| Ours (gp) |"))
    assert "| 2 |" in row and "70.00 ± 14.14" in row  # seeds 0 and 1, the copy of seed 1 not read
    assert md.count("![trajectories gp seed 0](trajectories_gp_seed0.png)") == 1  # once, not once per try
    assert "seed 1](" not in md  # no policy and no plot: no link


def test_report_keeps_other_network_sizes_in_their_own_rows(tmp_path):
    import yaml

    from training.analysis.report import load_runs, tables_markdown

    metrics = {"efficiency_score": 0.1, "depth_break_rate": 0.1, "velocity_smoothness": 0.1, "heading_smoothness": 0.1, "episodes": 10}
    for name, algo, arch, sr in (
        ("gp__paper__0__20260101-100000", "sac", None, 0.6),
        ("gp__net128__0__20260102-100000", "sac", [128, 128], 0.8),
        ("saclag-gp__net128__0__20260102-100000", "saclag", [128, 128], 0.4),
        ("gp__gamma995__0__20260103-100000", "sac", [128, 128], 0.9),
    ):
        d = tmp_path / name
        d.mkdir()
        cfg = {"name": name.split("__")[1], "seed": 0, "algo": algo, "world": {"variant": "gp"}}
        if arch:
            cfg["sac"] = {"net_arch": arch}
        (d / "config.yaml").write_text(yaml.safe_dump(cfg))
        (d / "eval_test.json").write_text(json.dumps({"success_rate": sr, **metrics}))
    runs = load_runs(tmp_path)
    assert sorted(r["key"] for r in runs) == ["gp", "gp-gamma995-net128", "gp-net128", "saclag-net128"]
    lines = tables_markdown(runs).splitlines()
    assert "| Ours (gp) | 1 | 60.00 (1 seed)" in "\n".join(lines)  # the 2x128 seed 0 does not replace the 2x256 one
    assert any(line.startswith("| Ours (gp), 2×128 networks | 1 | 80.00 (1 seed)") for line in lines)
    assert any(line.startswith("| Safe-RL (SAC-Lag), 2×128 networks | 1 | 40.00 (1 seed)") for line in lines)
    assert not any(line.startswith("| Safe-RL (SAC-Lag) |") for line in lines)  # the empty 2x256 row gives way
    assert any(line.startswith("| gp, discount 0.995 instead of 0.99 (`gp_net128_gamma995`), 2×128 networks | 1 | 90.00 (1 seed)") for line in lines)


def test_report_keeps_bfloat16_seeds_in_rows_of_their_own(tmp_path):
    """A seed trained with ``matmul_dtype: bfloat16`` is not averaged with (or, same seed, taken
    for a newer try of) the float32 seeds; it fills an otherwise empty row, labelled so."""
    import yaml

    from training.analysis.report import curve_groups, load_runs, tables_markdown

    metrics = {"efficiency_score": 0.1, "depth_break_rate": 0.1, "velocity_smoothness": 0.1, "heading_smoothness": 0.1, "episodes": 10}
    for name, variant, dtype, sr in (
        ("gp__paper__0__20260101-100000", "gp", None, 0.6),
        ("gp__paper-bf16__0__20260102-100000", "gp", "bfloat16", 0.8),
        ("gp_extrap_variance__paper-bf16__0__20260102-100000", "gp_extrap_variance", "bfloat16", 0.5),
        ("gp__net128-bf16__0__20260103-100000", "gp", "bfloat16", 0.7),
    ):
        d = tmp_path / name
        d.mkdir()
        cfg = {"name": name.split("__")[1], "seed": 0, "world": {"variant": variant}}
        if dtype:
            cfg["matmul_dtype"] = dtype
        if "net128" in name:
            cfg["sac"] = {"net_arch": [128, 128]}
        (d / "config.yaml").write_text(yaml.safe_dump(cfg))
        (d / "eval_test.json").write_text(json.dumps({"success_rate": sr, **metrics}))
    runs = load_runs(tmp_path)
    assert sorted(r["key"] for r in runs) == ["gp", "gp-bf16", "gp-net128-bf16", "gp_extrap_variance-bf16"]
    md = tables_markdown(runs)
    assert "| Ours (gp) | 1 | 60.00 (1 seed)" in md  # the newer bfloat16 seed 0 does not replace it
    assert "| Ours (gp), bfloat16 hidden layers | 1 | 80.00 (1 seed)" in md
    assert "| Ours (gp), 2×128 networks, bfloat16 hidden layers | 1 | 70.00 (1 seed)" in md
    assert "| GP + extrapolation + variance, bfloat16 hidden layers | 1 | 50.00 (1 seed)" in md
    assert "| GP + extrapolation + variance | 0 |" not in md  # the empty float32 row gives way
    assert dict(curve_groups(["gp", "gp-bf16", "gp_extrap_variance-bf16"]))["Table I rows"] == ["gp", "gp-bf16"]


def test_report_has_a_table_for_gp_ring_and_the_controllers(tmp_path):
    import yaml

    from training.analysis.report import load_controllers, load_runs, tables_markdown

    metrics = {"efficiency_score": 0.2, "depth_break_rate": 0.05, "velocity_smoothness": 0.1, "heading_smoothness": 0.2, "episodes": 10}
    d = tmp_path / "runs" / "gp_ring__paper__0__20260101-100000"
    d.mkdir(parents=True)
    (d / "config.yaml").write_text(yaml.safe_dump({"name": "paper", "seed": 0, "world": {"variant": "gp_ring"}}))
    (d / "eval_test.json").write_text(json.dumps({"success_rate": 0.81, **metrics}))
    d2 = tmp_path / "runs" / "gp_ring__ring-from-gp__0__20260102-100000"
    d2.mkdir(parents=True)
    (d2 / "config.yaml").write_text(yaml.safe_dump({"name": "ring-from-gp", "seed": 0, "init_model": "gp/best_model.zip", "world": {"variant": "gp_ring"}}))
    (d2 / "eval_test.json").write_text(json.dumps({"success_rate": 0.7, **metrics}))
    plain = tables_markdown(load_runs(tmp_path / "runs"))
    assert "| gp + belief rings (`gp_ring`) | 1 | 81.00 (1 seed)" in plain  # not averaged with the run trained on from gp
    assert "| gp + belief rings, trained on from the gp network (`gp_ring_from_gp`) | 1 | 70.00 (1 seed)" in plain
    assert "goal-seeking" not in plain
    (tmp_path / "out" / "controllers").mkdir(parents=True)
    (tmp_path / "out" / "controllers" / "band_follower_test.json").write_text(json.dumps({"success_rate": 0.333, **metrics}))
    md = tables_markdown(load_runs(tmp_path / "runs"), load_controllers(tmp_path / "out"))
    row = next(line for line in md.splitlines() if line.startswith("| band follower"))
    assert row.startswith("| band follower on the GP belief | — | 33.30 | 0.200 | 5.00 |")
    assert "goal-seeking" not in md  # no file, no row


def test_report_tables_success_by_detour_over_the_seeds_that_recorded_it(tmp_path):
    import yaml

    from training.analysis.report import load_runs, tables_markdown

    metrics = {"efficiency_score": 0.2, "depth_break_rate": 0.05, "velocity_smoothness": 0.1, "heading_smoothness": 0.2, "episodes": 100}

    def bins(*rates):
        edges = [(1.0, 1.1), (1.1, 1.3), (1.3, 1.6), (1.6, None)]
        return [{"detour_from": lo, "detour_to": hi, "episodes": 25, "success_rate": r, "depth_break_rate": 0.0, "timeout_rate": None if r is None else 1 - r} for (lo, hi), r in zip(edges, rates)]

    for seed, sr, detours in ((0, 0.5, None), (1, 0.6, bins(0.9, 0.7, 0.5, 0.3)), (2, 0.4, bins(0.7, 0.5, 0.3, None))):
        d = tmp_path / f"gp__paper__{seed}__20260101-100000"
        d.mkdir()
        (d / "config.yaml").write_text(yaml.safe_dump({"name": "paper", "seed": seed, "world": {"variant": "gp"}}))
        (d / "eval_test.json").write_text(json.dumps({"success_rate": sr, **metrics, **({"by_detour": detours} if detours else {})}))
    md = tables_markdown(load_runs(tmp_path))
    assert "| Method | seeds | < 1.1 | 1.1–1.3 | 1.3–1.6 | ≥ 1.6 | all |" in md
    rows = [line for line in md.split("### Success by detour", 1)[1].splitlines() if line.startswith("| Ours (gp)")]
    assert len(rows) == 1  # gp is a row of both paper tables: listed once
    # seeds 1 and 2 only (seed 0 has no detours); the last bin is empty on seed 2: seed 1's value alone
    assert rows[0] == "| Ours (gp) | 2 | 80.00 ± 14.14 | 60.00 ± 14.14 | 40.00 ± 14.14 | 30.00 | 50.00 ± 14.14 |"
    (tmp_path / "gp__paper__1__20260101-100000" / "eval_test.json").write_text(json.dumps({"success_rate": 0.6, **metrics}))
    (tmp_path / "gp__paper__2__20260101-100000" / "eval_test.json").write_text(json.dumps({"success_rate": 0.4, **metrics}))
    assert "Success by detour" not in tables_markdown(load_runs(tmp_path))  # nothing recorded, no table


def test_policy_warmup_fills_the_buffer_with_the_policy_not_uniform_actions(lake_dir):
    import numpy as np
    import torch
    from stable_baselines3 import SAC

    from training.sim.config import WorldConfig
    from training.envs import make_vec_env
    from training.learn.train import policy_warmup

    env = make_vec_env(4, WorldConfig.from_any({"variant": "gp", "maps_dir": str(lake_dir), "max_steps": 50}), seed=0)
    kw = dict(learning_starts=1000, buffer_size=2000, batch_size=32, policy_kwargs={"net_arch": [16, 16]}, device="cpu", seed=0)
    with torch.no_grad():
        warm, plain = policy_warmup(SAC)("MlpPolicy", env, **kw), SAC("MlpPolicy", env, **kw)
        for m in (warm, plain):  # an actor that always says "full ahead, hard left"
            m.actor.mu.weight.zero_()
            m.actor.mu.bias.copy_(torch.tensor([5.0, 5.0]))
            m.actor.log_std.weight.zero_()
            m.actor.log_std.bias.fill_(-5.0)
            m._last_obs = env.reset()
    a_warm = np.concatenate([warm._sample_action(1000, None, 4)[0] for _ in range(20)])
    a_plain = np.concatenate([plain._sample_action(1000, None, 4)[0] for _ in range(20)])
    assert np.all(a_warm > 0.99)  # the policy's own actions during the warm-up
    assert a_plain.min() < 0 and a_plain.std() > 0.3  # SB3's uniform warm-up
    with pytest.raises(ValueError, match="warmup"):
        TrainConfig(warmup="greedy")


def test_transplant_starts_gp_ring_as_the_gp_network_it_came_from(lake_dir):
    import numpy as np
    import torch
    from stable_baselines3 import SAC

    from companion.observation import ObservationConfig
    from training.sim.config import WorldConfig
    from training.envs import make_vec_env
    from training.learn.train import input_index, transplant

    src_obs, dst_obs = ObservationConfig(variant="gp"), ObservationConfig(variant="gp_ring")
    idx = input_index(src_obs, dst_obs)
    assert idx.shape == (dst_obs.size,) and (idx >= 0).sum() == src_obs.size
    assert idx[dst_obs.frame_size] == src_obs.frame_size  # frame 1's "range" is frame 1's
    envs = {v: make_vec_env(2, WorldConfig.from_any({"variant": v, "maps_dir": str(lake_dir)}), seed=0) for v in ("gp", "gp_ring")}
    kw = dict(policy_kwargs={"net_arch": [16, 16]}, device="cpu", buffer_size=100)
    src, dst = SAC("MlpPolicy", envs["gp"], seed=1, **kw), SAC("MlpPolicy", envs["gp_ring"], seed=2, **kw)
    with torch.no_grad():
        src.log_ent_coef.fill_(-3.0)
    transplant(src, dst, idx)
    rng = np.random.default_rng(0)
    obs_ring = rng.normal(size=(64, dst_obs.size)).astype(np.float32)
    obs_gp = obs_ring[:, np.flatnonzero(idx >= 0)][:, np.argsort(idx[idx >= 0])]
    act = rng.uniform(-1, 1, (64, 2)).astype(np.float32)
    np.testing.assert_allclose(dst.predict(obs_ring, deterministic=True)[0], src.predict(obs_gp, deterministic=True)[0], atol=1e-6)
    with torch.no_grad():
        q_dst = dst.critic(torch.as_tensor(obs_ring), torch.as_tensor(act))
        q_src = src.critic(torch.as_tensor(obs_gp), torch.as_tensor(act))
        for a, b in zip(q_dst, q_src):
            np.testing.assert_allclose(a.numpy(), b.numpy(), atol=1e-5)
    assert dst.log_ent_coef.item() == -3.0
    # A model of fewer or other frames: the frames it saw (the same steps back) are copied, the rest start at 0.
    two = input_index(ObservationConfig(variant="gp", n_frames=2), ObservationConfig(variant="gp", frame_lags=(0, 1, 2, 12)))
    fs = ObservationConfig(variant="gp").frame_size
    assert (two[: 2 * fs] == -1).all()  # 12 and 2 steps back: not in the model
    assert two[2 * fs :].tolist() == list(range(2 * fs))  # 1 step back and this step, in the same order


def test_train_from_a_model_of_another_variant(tmp_path, lake_dir):
    path = write_config(tmp_path, lake_dir, total=200)
    assert cli(["train", "--config", str(path)]) == 0
    (gp_run,) = (tmp_path / "runs").iterdir()
    raw = yaml.safe_load(path.read_text())
    raw.update({"name": "ring", "warmup": "policy", "test_episodes": 0})
    raw["world"]["variant"] = "gp_ring"
    ring_cfg = tmp_path / "ring.yaml"
    ring_cfg.write_text(yaml.safe_dump(raw))
    assert cli(["train", "--config", str(ring_cfg), "--init-model", str(gp_run / "final_model.zip")]) == 0
    ring_run = next(p for p in (tmp_path / "runs").iterdir() if p.name.startswith("gp_ring__ring__"))
    assert (ring_run / "final_model.zip").exists()
    (gp_run / "world_config.yaml").unlink()
    assert cli(["train", "--config", str(ring_cfg), "--init-model", str(gp_run / "final_model.zip")]) != 0  # which observation? refused


def test_learning_curves_are_grouped_by_table(tmp_path):
    from training.analysis.report import curve_groups, plot_curves

    keys = ["gp", "gp-net128", "privileged-net128", "saclag-net128", "gp_plain-net128", "gp_extrap", "gp-asym-net128", "ppo-gp", "no_gp"]
    assert curve_groups(keys) == [
        ("Table I rows", ["gp", "gp-net128", "no_gp", "privileged-net128", "saclag-net128"]),
        ("Ablation rows", ["gp", "gp-net128", "gp_extrap", "gp_plain-net128", "no_gp"]),  # with the rows they ablate
        ("Other experiments", ["gp-asym-net128", "ppo-gp"]),
    ]
    assert [title for title, _ in curve_groups(["gp_ring-ring-asym-net128"])] == ["Other experiments"]  # no empty panels
    assert [title for title, _ in curve_groups(["gp", "no_gp-net128"])] == ["Table I rows"]  # no panel of references alone
    runs = [{"dir": Path(f"{k}__x__{s}__2026010{s}-000000"), "key": k, "seed": s, "curve": [(100, 0.1 * s, 1.0), (200, 0.2, 2.0)]} for k in ("gp", "ppo-gp") for s in (0, 1)]
    plot_curves(runs, tmp_path / "curves.png")
    assert (tmp_path / "curves.png").stat().st_size > 5000


def test_every_committed_config_loads_and_builds_its_observation():
    """A typo in a committed config (an unknown key, a bad stack) fails here, not an hour into a run."""
    from training.sim.config import WorldConfig
    from training.learn.train import TrainConfig, _world_observation_config

    configs = Path(__file__).resolve().parents[1] / "training" / "configs"
    paths = sorted(configs.glob("*.yaml")) + sorted((configs / "experiments").glob("*.yaml"))
    assert len(paths) >= 10
    sizes = {}
    for p in paths:
        cfg = TrainConfig.load(p)
        sizes[p.stem] = _world_observation_config(WorldConfig.from_any(cfg.world)).size
    assert sizes["gp"] == 60 and sizes["privileged"] == sizes["no_gp"] + 16 == 44
    assert sizes["gp_lags_net128"] == sizes["gp_memory_net128"] == 120  # 8 frames of 15


def test_the_shipped_networks_recipes_train_on_the_belief_those_networks_learned_on():
    """A recipe at the top of configs/ says it makes the shipped networks: its world must give
    the belief and gradients they were trained with (read from their ONNX), whatever today's
    defaults are -- else "train with the shipped recipe" trains something else."""
    import dataclasses

    from companion.policy import OnnxPolicy
    from training.learn.train import TrainConfig
    from training.sim.config import WorldConfig

    root = Path(__file__).resolve().parents[2]
    configs = root / "training" / "training" / "configs"
    for recipe, model in (("deployment_plane_dbpen_net128", "gp_plane_deployment"), ("deployment_asym_gnss1_dbpen_net128", "gp_deployment_dbpen"), ("gp_plane_net128", "gp_plane_seed1")):
        made = WorldConfig.from_any(TrainConfig.load(configs / f"{recipe}.yaml").world)
        trained = WorldConfig.from_any(OnnxPolicy(root / "models" / f"{model}.onnx").world_config)
        assert dataclasses.asdict(made.belief) == dataclasses.asdict(trained.belief), recipe
        assert (made.variant, made.gradient_reference, made.gradient_scale) == (trained.variant, trained.gradient_reference, trained.gradient_scale), recipe


def test_a_signal_checkpoints_the_run_and_stops_it_without_the_final_test_then_it_resumes(tmp_path, lake_dir):
    """SIGTERM (a session or scheduler ending the job) mid-run: the run checkpoints where it
    is, exits 143 naming the resume and finalize commands, and writes no final model or
    test; the resume goes on from that step."""
    import os
    import signal
    import subprocess
    import sys
    import time

    path = write_config(tmp_path, lake_dir, total=1_000_000)
    root = Path(__file__).resolve().parents[2]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(root / "training"), str(root / "companion"), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.Popen([sys.executable, "-m", "training", "train", "--config", str(path)], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 120
        while not list((tmp_path / "runs").glob("*/eval.csv")) and time.time() < deadline and proc.poll() is None:
            time.sleep(0.2)
        assert proc.poll() is None, proc.communicate()
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    (run,) = (tmp_path / "runs").iterdir()
    assert proc.returncode == 128 + signal.SIGTERM, err[-2000:]
    step = int((run / "checkpoints" / "last_step.txt").read_text())
    assert step >= 300 and f"--resume {run}" in err and f"finalize {run}" in err
    assert not (run / "final_model.zip").exists() and not (run / "eval_test.json").exists()
    assert cli(["train", "--resume", str(run), "--total-timesteps", str(step + 300)]) == 0
    assert (run / "final_model.zip").exists() and (run / "eval_test.json").exists()
    assert int((run / "checkpoints" / "last_step.txt").read_text()) >= step + 300


def test_a_resume_sets_aside_what_came_after_the_checkpoint(tmp_path):
    from training.learn.train import set_aside_after_checkpoint

    rows = "timesteps,wall_s,success_rate\n100,10.0,0.1\n200,20.0,0.2\n300,30.0,0.5\n"
    (tmp_path / "eval.csv").write_text(rows)
    (tmp_path / "progress.csv").write_text("time/total_timesteps\n300\n")
    set_aside_after_checkpoint(tmp_path, 200)
    with open(tmp_path / "eval.csv") as f:
        assert [r["timesteps"] for r in csv.DictReader(f)] == ["100", "200"]
    with open(tmp_path / "eval_discarded_after_200.csv") as f:
        assert [(r["timesteps"], r["success_rate"]) for r in csv.DictReader(f)] == [("300", "0.5")]
    assert (tmp_path / "progress_to_200.csv").read_text().endswith("300\n") and not (tmp_path / "progress.csv").exists()
    (tmp_path / "progress.csv").write_text("second\n")
    set_aside_after_checkpoint(tmp_path, 200)  # a second resume from the same checkpoint overwrites nothing
    assert (tmp_path / "progress_to_200.2.csv").read_text() == "second\n"
    with open(tmp_path / "eval.csv") as f:
        assert len(list(csv.DictReader(f))) == 2


@pytest.mark.parametrize("variant, panels", [("gp", 2), ("privileged", 1)])
def test_trajectory_plot_shows_the_belief_only_where_the_variant_has_one(tmp_path, lake_dir, variant, panels):
    import sys

    import matplotlib.image

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "companion" / "tests"))
    from policy_factory import make_policy  # a small ONNX policy without torch

    from training.analysis.report import plot_trajectories

    png = plot_trajectories(make_policy(tmp_path / "p.onnx", variant=variant), str(lake_dir), tmp_path / "t.png", boats=2)
    h, w = matplotlib.image.imread(png).shape[:2]
    assert (h, w) == (560, 600 * panels)  # 6 in per panel at 100 dpi: no empty axes beside a belief-less policy


def test_report_runs_table_sets_the_best_held_out_evaluation_beside_the_test(tmp_path):
    import yaml

    from training.analysis.report import load_runs, runs_markdown

    metrics = {"efficiency_score": 0.2, "depth_break_rate": 0.05, "velocity_smoothness": 0.1, "heading_smoothness": 0.2, "episodes": 100}
    # (run, held-out success per evaluation at 100 k, 200 k, 300 k, 400 k, test success)
    for name, curve, test in (
        ("gp__paper__0__20260101-100000", [0.1, 0.6, 0.4, 0.6], 0.5),  # best 0.6 first at 200 k; 2nd half (300 k, 400 k) 0.5
        ("gp__paper__1__20260101-100000", [0.0, 0.2, 0.9, 0.5], 0.6),  # best 0.9 at 300 k; 2nd half 0.7
        ("no_gp__paper__0__20260101-100000", [0.0, 0.0, 0.0, 0.0], 0.0),  # never succeeded: not in the summary
        ("privileged__paper__0__20260101-100000", [0.5, 0.7], None),  # no test yet
    ):
        d = tmp_path / name
        d.mkdir()
        (d / "config.yaml").write_text(yaml.safe_dump({"name": "paper", "seed": int(name.split("__")[2]), "world": {"variant": name.split("__")[0]}}))
        rows = "".join(f"{(i + 1) * 100000},{(i + 1) * 60.0},{sr},0.0,300\n" for i, sr in enumerate(curve))
        (d / "eval.csv").write_text("timesteps,wall_s,success_rate,depth_break_rate,mean_episode_length\n" + rows)
        if test is not None:
            (d / "eval_test.json").write_text(json.dumps({"success_rate": test, "model": "best_model.zip", **metrics}))
    md = runs_markdown(load_runs(tmp_path))
    lines = md.splitlines()
    assert "| `gp__paper__0__20260101-100000` | gp | 400,000 | 4 | 60.0 % | 60.0 % (0.2 M) | 50.0 % | 50.0 % |" in lines
    assert "| `gp__paper__1__20260101-100000` | gp | 400,000 | 4 | 50.0 % | 90.0 % (0.3 M) | 70.0 % | 60.0 % |" in lines
    assert "| `privileged__paper__0__20260101-100000` | privileged | 200,000 | 2 | 70.0 % | 70.0 % (0.2 M) | 70.0 % | — |" in lines
    # best - test: 10 and 30 points (mean 20, std 14.1); test - 2nd half: 0 and -10 (mean -5, std 7.1)
    assert "Over the 2 runs with some success whose test was of their best held-out snapshot: the best held-out evaluation is 20.0 ± 14.1 points above the test of that snapshot, and the test 5.0 ± 7.1 points below the mean" in md


def test_report_gap_counts_a_re_scored_run_only_where_it_tested_the_best_held_out_snapshot(tmp_path):
    """A run whose re-scoring kept the best held-out snapshot tested that
    snapshot and belongs in the best-vs-test summary; one whose re-scoring
    chose another does not (its test says nothing of the best's flattery)."""
    import yaml

    from training.analysis.report import load_runs, runs_markdown

    for name, curve, test, chosen in (
        ("gp__paper__0__20260101-100000", [0.1, 0.6, 0.4, 0.6], 0.5, None),  # best_model.zip: best 60, test 50, 2nd half 50
        ("gp__paper__1__20260101-100000", [0.0, 0.3, 0.8, 0.4], 0.7, 300000),  # re-scoring kept the best (300 k): 80 vs 70, 2nd half 60
        ("gp__paper__2__20260101-100000", [0.0, 0.2, 0.9, 0.5], 0.2, 400000),  # re-scoring chose 400 k over the best: left out
    ):
        d = tmp_path / name
        d.mkdir()
        (d / "config.yaml").write_text(yaml.safe_dump({"name": "paper", "seed": int(name.split("__")[2]), "world": {"variant": "gp"}}))
        rows = "".join(f"{(i + 1) * 100000},{(i + 1) * 60.0},{sr},0.0,300\n" for i, sr in enumerate(curve))
        (d / "eval.csv").write_text("timesteps,wall_s,success_rate,depth_break_rate,mean_episode_length\n" + rows)
        res = {"success_rate": test, "model": "best_model.zip"}
        if chosen is not None:
            res |= {"model": f"snapshots/step_{chosen:010d}.zip", "rescore": {"timesteps": chosen, "success_rate": 0.5, "depth_break_rate": 0.1, "heldout_success_rate": 0.5, "episodes": 1000}}
        (d / "eval_test.json").write_text(json.dumps(res))
    md = runs_markdown(load_runs(tmp_path))
    assert "| `gp__paper__2__20260101-100000` | gp | 400,000 | 4 | 50.0 % | 50.0 % (0.4 M, re-scored; best 90.0 % at 0.3 M) | 70.0 % | 20.0 % |" in md.splitlines()
    # best - test: 10 and 10 points; test - 2nd half: 0 and +10
    assert "Over the 2 runs with some success whose test was of their best held-out snapshot: the best held-out evaluation is 10.0 ± 0.0 points above the test of that snapshot, and the test 5.0 ± 7.1 points above the mean" in md


def test_best_by_keeps_the_safer_snapshot_when_asked():
    """The held-out rows of gp__deployment-asym-gnss__0 at 850 k and 1.55 M: by
    success the later one wins (59 % vs 57 %), by success less depth breaks the
    earlier (57 - 21 = 36 points against 59 - 27 = 32)."""
    early = {"success_rate": "0.57", "depth_break_rate": "0.21"}  # as eval.csv gives them back
    late = {"success_rate": 0.59, "depth_break_rate": 0.27}
    by_success = TrainConfig()
    safe = TrainConfig(best_by="success_minus_depth_breaks")
    assert by_success.score(late) > by_success.score(early)
    assert safe.score(early) == pytest.approx(0.36) and safe.score(late) == pytest.approx(0.32)
    with pytest.raises(ValueError, match="best_by"):
        TrainConfig(best_by="depth_breaks")


def test_a_success_floor_keeps_a_timid_snapshot_from_winning():
    """gp__deployment-asym-gnss-safe__0: by success less depth breaks its 250 k
    evaluation (42 % / 7 %) beat every later one, e.g. 1.1 M (47 % / 15.5 %,
    the best of those at or above 45 %); with a 45 % floor the later one
    wins, and below the floor the ranking among the rest is unchanged."""
    timid = {"success_rate": "0.42", "depth_break_rate": "0.07"}
    later = {"success_rate": 0.47, "depth_break_rate": 0.155}
    safe = TrainConfig(best_by="success_minus_depth_breaks")
    floored = TrainConfig(best_by="success_minus_depth_breaks", best_min_success=0.45)
    assert safe.score(timid) > safe.score(later)
    assert floored.score(later) > floored.score(timid)
    worse = {"success_rate": 0.30, "depth_break_rate": 0.20}
    assert floored.score(timid) > floored.score(worse)
    assert floored.score({"success_rate": 0.45, "depth_break_rate": 0.5}) > floored.score(timid)  # the floor itself qualifies
    with pytest.raises(ValueError, match="best_min_success"):
        TrainConfig(best_min_success=45)


def test_report_names_the_snapshot_the_run_kept_by_its_best_by(tmp_path):
    import yaml

    from training.analysis.report import load_runs, runs_markdown

    d = tmp_path / "gp__safe__0__20260101-100000"
    d.mkdir()
    (d / "config.yaml").write_text(yaml.safe_dump({"name": "safe", "seed": 0, "best_by": "success_minus_depth_breaks", "world": {"variant": "gp"}}))
    # 100 k: 40 % / 5 % (score 35); 200 k: 60 % / 30 % (score 30, the best success)
    (d / "eval.csv").write_text("timesteps,wall_s,success_rate,depth_break_rate,mean_episode_length\n100000,60,0.4,0.05,300\n200000,120,0.6,0.3,300\n")
    (d / "eval_test.json").write_text(json.dumps({"success_rate": 0.3, "model": "best_model.zip"}))
    md = runs_markdown(load_runs(tmp_path))
    assert "| `gp__safe__0__20260101-100000` | gp-safe | 200,000 | 2 | 60.0 % | 40.0 % (0.1 M) | 60.0 % | 30.0 % |" in md.splitlines()
    # with a 50 % floor the same run keeps (and names) the 200 k snapshot
    (d / "config.yaml").write_text(yaml.safe_dump({"name": "safe", "seed": 0, "best_by": "success_minus_depth_breaks", "best_min_success": 0.5, "world": {"variant": "gp"}}))
    md = runs_markdown(load_runs(tmp_path))
    assert "| `gp__safe__0__20260101-100000` | gp-safe | 200,000 | 2 | 60.0 % | 60.0 % (0.2 M) | 60.0 % | 30.0 % |" in md.splitlines()



def test_sweep_finds_a_config_by_name_at_the_top_or_among_the_experiments():
    from training.learn.sweep import CONFIG_DIR, resolve_config

    assert resolve_config("gp") == CONFIG_DIR / "gp.yaml"
    assert resolve_config("gp_net128") == CONFIG_DIR / "experiments" / "gp_net128.yaml"
    with pytest.raises(FileNotFoundError, match="configs/experiments"):
        resolve_config("gp_nonsense")
