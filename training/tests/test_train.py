"""Smoke tests: the real training entry point with tiny budgets."""

import csv
import json
from pathlib import Path

import pytest
import yaml

from training.cli import main as cli
from training.train import TrainConfig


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
    # Resume to a larger budget: continues from the checkpoint, appends to eval.csv.
    assert cli(["train", "--resume", str(run), "--total-timesteps", "900"]) == 0
    with open(run / "eval.csv") as f:
        steps = [int(r["timesteps"]) for r in csv.DictReader(f)]
    assert steps == [300, 600, 900]
    assert (run / "checkpoints" / "last_step.txt").read_text().strip() == "900"
    assert len((run / "command.txt").read_text().splitlines()) == 2
    # The report turns the run into the tables and a curve.
    out = tmp_path / "results"
    assert cli(["report", "--runs", str(tmp_path / "runs"), "--out", str(out)]) == 0
    md = (out / "tables.md").read_text()
    assert "| Ours (gp) | 1 |" in md and (out / "learning_curves.png").stat().st_size > 5000
    assert list(out.glob("trajectories_gp_seed0.png"))  # tracks over the map with the belief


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
    assert "| Ours (gp) | 1 |" in md and "| w/o GP | 1 |" in md
    assert cli(["sweep", "--configs", "nonsense", "--seeds", "0", "--dry-run"]) == 2  # "neither a YAML file nor one of ..."


def test_report_counts_runs_of_one_seed_once_the_newest(tmp_path):
    import yaml

    from training.report import load_runs, one_per_seed, tables_markdown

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
