"""DAgger from a policy that sees more (``training.learn.distill``), with tiny budgets."""

import csv
import json

import numpy as np
import pytest
import torch
import yaml

from test_train import write_config
from training.cli import main as cli
from training.learn.export import load_model


@pytest.fixture(scope="module")
def teacher(tmp_path_factory, lake_dir):
    """A privileged model trained for 300 steps (a poor driver, a fine teacher for the mechanics)."""
    tmp_path = tmp_path_factory.mktemp("teacher")
    path = write_config(tmp_path, lake_dir, total=300)
    cfg = yaml.safe_load(path.read_text())
    cfg["world"]["variant"] = "privileged"
    path.write_text(yaml.safe_dump(cfg))
    assert cli(["train", "--config", str(path)]) == 0
    (run,) = (tmp_path / "runs").iterdir()
    return run / "final_model.zip"


def test_distill_fits_a_gp_student_to_a_privileged_teacher_and_exports(tmp_path, lake_dir, teacher):
    out = tmp_path / "student"
    args = ["distill", "--teacher", str(teacher), "--variant", "gp", "--out", str(out), "--iterations", "2", "--steps", "30",
            "--boats", "4", "--epochs", "40", "--val-maps", str(lake_dir), "--val-episodes", "4"]
    assert cli(args) == 0
    rows = list(csv.DictReader(open(out / "distill.csv")))
    assert [int(r["labelled"]) for r in rows] == [120, 240]  # 4 boats x 30 steps per iteration, all kept
    assert all(0.0 <= float(r["val_success"]) <= 1.0 for r in rows)
    tj = json.loads((out / "teacher.json").read_text())
    assert tj["variant"] == "privileged" and tj["episodes"] == 4
    wc = yaml.safe_load((out / "world_config.yaml").read_text())
    assert wc["variant"] == "gp" and wc["max_steps"] == 50  # the teacher's world, the student's observation
    student = load_model(out / "student.zip")
    o = torch.zeros(5, student.observation_space.shape[0])
    log_std = student.policy.actor.get_action_dist_params(o)[1]
    assert torch.allclose(log_std, torch.full_like(log_std, np.log(0.3)))  # the fine-tune's noise, not the untrained head's
    assert float(student.log_ent_coef.exp()) == pytest.approx(0.1)
    t = load_model(teacher)
    assert student.observation_space.shape[0] > t.observation_space.shape[0]  # gp's frames are wider than privileged's

    # The student imitates: on the teacher's own states (the lockstep worlds of iteration 0), its
    # action is far closer to the teacher's than an untrained network of the same shape.
    from training.sim.config import WorldConfig
    from training.sim.mapset import MapSet
    from training.sim.world import BoatWorld

    twc = WorldConfig.from_any(yaml.safe_load((teacher.parent / "world_config.yaml").read_text()))
    swc = WorldConfig.from_any(wc)
    maps = MapSet.from_dir(str(lake_dir), twc.task, progress=False)
    tw, sw = BoatWorld(4, twc, seed=0, maps=maps), BoatWorld(4, swc, seed=0, maps=maps)
    tw.reset(), sw.reset()
    fresh = load_model(out / "student.zip")
    for p in fresh.policy.actor.parameters():
        torch.nn.init.normal_(p, std=0.3)
    err_s, err_f = [], []
    with torch.no_grad():
        for _ in range(30):
            a_t = t.policy.actor(torch.as_tensor(tw.obs, dtype=torch.float32), deterministic=True).numpy()
            so = torch.as_tensor(sw.obs, dtype=torch.float32)
            err_s.append(np.abs(student.policy.actor(so, deterministic=True).numpy() - a_t).mean())
            err_f.append(np.abs(fresh.policy.actor(so, deterministic=True).numpy() - a_t).mean())
            tw.step(a_t), sw.step(a_t)
    assert np.mean(err_s) < 0.5 * np.mean(err_f)

    # The student exports as any trained model does.
    assert cli(["export", "--model", str(out / "student.zip"), "--out", str(tmp_path / "student.onnx")]) == 0


def test_distill_refuses_a_student_of_the_teachers_variant_and_a_missing_teacher(tmp_path, lake_dir, teacher, capsys):
    assert cli(["distill", "--teacher", str(teacher), "--variant", "privileged", "--out", str(tmp_path / "s"), "--val-maps", str(lake_dir)]) == 2
    assert "nothing to distil" in capsys.readouterr().err
    assert cli(["distill", "--teacher", str(tmp_path / "none.zip"), "--out", str(tmp_path / "s")]) == 2
    assert "argument --teacher: no such file" in capsys.readouterr().err
