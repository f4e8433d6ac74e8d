"""Every command line the project ships, given bad input: exit 2, one message
that names the argument (its option or the value given), no traceback, and
no output file left behind.

One table: (command, argv with ``{}`` where the bad value goes, the option
named in the message, which kinds of bad value). The kinds are the class, not
a list of known cases: a missing file, a garbled one, one with the wrong
keys, zero, a negative number, NaN, and a string where a number belongs.
Commands run in-process through their ``main`` (argparse's exit 2 is a
``SystemExit``); an exception escaping ``main`` fails the test with its
traceback, which is the point.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

import feature_table  # noqa: E402
import flash  # noqa: E402
import plot_heldout  # noqa: E402
import fly  # noqa: E402
import mission as hil_mission  # noqa: E402
import scenario_table  # noqa: E402
import soak  # noqa: E402
import truth_compare  # noqa: E402
from policy_factory import make_policy  # noqa: E402

from companion import cli as companion_cli  # noqa: E402
from training import cli as training_cli  # noqa: E402

KINDS = ("missing", "garbled", "wrong_keys", "zero", "negative", "nan", "string")
FILE_KINDS = ("missing", "garbled", "wrong_keys")
NUMBER_KINDS = ("zero", "negative", "nan", "string")
POSITIVE = NUMBER_KINDS  # a count or a length: none of these is valid
NONNEG = ("negative", "nan", "string")


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    """Good files for the arguments that are not under test, and the bad ones."""
    from training.sim.maps import DepthMap

    d = tmp_path_factory.mktemp("bad_inputs")
    maps = d / "maps"
    maps.mkdir()
    depth = np.full((200, 200), 1.5, np.float32)
    depth[:10] = np.nan
    DepthMap(depth=depth, resolution_m=0.1, name="pond").save(maps / "pond.npz")
    policy = make_policy(d / "policy.onnx")
    mission = d / "lake.yaml"
    mission.write_text(
        f"link: serial://{d / 'link.pty'}:921600\norigin: {{lat: 46.0, lon: 11.0}}\ntarget: {{x: 15.0, y: 15.0}}\ndepth_limit_m: 3.0\n"
        f"area: {{width_m: 20, height_m: 20}}\npolicy: {policy}\nlog_dir: {d / 'runs'}\n"
    )
    csv = d / "survey.csv"
    csv.write_text("x,y,depth\n1,1,1.5\n5,1,1.6\n1,5,1.7\n5,5,1.8\n")
    config = d / "train.yaml"
    config.write_text(f"name: t\ntotal_timesteps: 64\nworld: {{maps_dir: {maps}}}\n")
    garbled = d / "garbled.bin"
    garbled.write_bytes(b"\xab\x01\x02not what any reader expects\xff" * 8)
    wrong = {
        "npz": d / "wrong.npz",
        "json": d / "wrong.json",
        "yaml": d / "wrong.yaml",
        "csv": d / "wrong.csv",
        "dir": d / "empty_dir",
    }
    np.savez(wrong["npz"], bathymetry=np.zeros((3, 3)))
    wrong["json"].write_text(json.dumps({"success": 1}))
    wrong["yaml"].write_text("name: t\nno_such_setting: 3\n")
    wrong["csv"].write_text("east,north,z\n1,2,3\n")
    wrong["dir"].mkdir()
    return {"dir": d, "maps": maps, "policy": policy, "mission": mission, "csv": csv, "config": config, "garbled": garbled, "wrong": wrong, "pond": maps / "pond.npz"}


def bad_value(env, kind: str, wrong: str | None) -> str:
    if kind == "wrong_keys":
        return str(env["wrong"][wrong])
    return {
        "missing": str(env["dir"] / "no_such_thing"),
        "garbled": str(env["garbled"]),
        "zero": "0",
        "negative": "-1",
        "nan": "nan",
        "string": "abc",
    }[kind]


C, T = companion_cli.main, training_cli.main
OUT = "{out}"  # an output path that must not exist afterwards
# (name, main, argv, option named, kinds, which "wrong keys" file)
TABLE = [
    ("companion check", C, ["check", "{}"], "", FILE_KINDS, "yaml"),
    ("companion run", C, ["run", "--mission", "{}"], "", FILE_KINDS, "yaml"),
    ("companion replay", C, ["replay", "{}"], "run_dir", FILE_KINDS, "dir"),
    ("companion replay --policy", C, ["replay", "--policy", "{}", "{dir}"], "--policy", FILE_KINDS, "json"),
    ("companion survey", C, ["survey", "{}", "--out", OUT], "run_dir", FILE_KINDS, "dir"),
    ("companion survey --min-confidence", C, ["survey", "--min-confidence", "{}", "{dir}", "--out", OUT], "--min-confidence", ("negative", "nan", "string"), None),
    ("companion gnss-noise", C, ["gnss-noise", "{}"], "run_dir", FILE_KINDS, "dir"),
    ("companion status --seconds", C, ["status", "--seconds", "{}"], "--seconds", POSITIVE, None),
    ("companion calibrate --seconds", C, ["calibrate", "sbes", "--seconds", "{}"], "--seconds", POSITIVE, None),
    ("companion bench-test --power", C, ["bench-test", "--power", "{}"], "--power", POSITIVE, None),
    ("companion signing --key", C, ["signing", "--key", "{}"], "--key", FILE_KINDS, "json"),
    ("companion signing --old-key", C, ["signing", "--off", "--old-key", "{}"], "--old-key", FILE_KINDS, "json"),
    ("companion bench --samples", C, ["bench", "--samples", "{}", "--policy", "{policy}"], "--samples", ("zero", "negative", "string"), None),
    ("companion bench --policy", C, ["bench", "--policy", "{}"], "--policy", FILE_KINDS, "json"),
    ("companion lake merge", C, ["lake", "merge", "{}", "--out", OUT], "", FILE_KINDS, "json"),
    ("companion lake show", C, ["lake", "show", "{}"], "", FILE_KINDS, "npz"),
    ("training evaluate --prior", T, ["evaluate", "--prior", "{}", "--policy", "{policy}", "--maps", "{maps}", "--episodes", "1", "--json", OUT], "--prior", ("zero", "negative", "string"), None),
    ("training generate-maps --train", T, ["generate-maps", "--train", "{}", "--out", OUT], "--train", NONNEG, None),
    ("training generate-maps --depth-limit", T, ["generate-maps", "--depth-limit", "{}", "--out", OUT], "--depth-limit", NUMBER_KINDS, None),
    ("training bench --n-envs", T, ["bench", "--n-envs", "{}", "--maps", "{maps}"], "--n-envs", ("zero", "negative", "string"), None),
    ("training bench --maps", T, ["bench", "--maps", "{}"], "--maps", FILE_KINDS, "dir"),
    ("training difficulty --episodes", T, ["difficulty", "--episodes", "{}", "--maps", "{maps}"], "--episodes", ("zero", "negative", "string"), None),
    ("training gp-vs-exact --trajectories", T, ["gp-vs-exact", "--trajectories", "{}", "--maps", "{maps}"], "--trajectories", ("zero", "negative", "string"), None),
    ("training import-survey", T, ["import-survey", "{}", "--out", OUT], "", FILE_KINDS, "csv"),
    ("training import-survey (a map)", T, ["import-survey", "{}", "--out", OUT], "", ("wrong_keys",), "npz"),
    ("training import-survey --resolution", T, ["import-survey", "--resolution", "{}", "{csv}", "--out", OUT], "--resolution", NUMBER_KINDS, None),
    ("training train --config", T, ["train", "--config", "{}"], "", FILE_KINDS, "yaml"),
    ("training train --total-timesteps", T, ["train", "--total-timesteps", "{}", "--config", "{config}"], "--total-timesteps", ("zero", "negative", "string"), None),
    ("training evaluate --policy", T, ["evaluate", "--policy", "{}", "--maps", "{maps}"], "--policy", FILE_KINDS, "json"),
    ("training evaluate --episodes", T, ["evaluate", "--episodes", "{}", "--policy", "{policy}", "--maps", "{maps}"], "--episodes", ("zero", "negative", "string"), None),
    ("training evaluate --maps", T, ["evaluate", "--maps", "{}", "--policy", "{policy}"], "--maps", FILE_KINDS, "dir"),
    ("training evaluate --set", T, ["evaluate", "--set", "mixer.slew_per_s={}", "--policy", "{policy}", "--maps", "{maps}", "--episodes", "1", "--json", OUT], "mixer.slew_per_s", ("negative", "nan", "string"), None),
    ("training probe-error --boats", T, ["probe-error", "--boats", "{}", "--policy", "{policy}", "--maps", "{maps}"], "--boats", ("zero", "negative", "string"), None),
    ("training break-anatomy --margin", T, ["break-anatomy", "--margin", "{}", "--policy", "{policy}", "--maps", "{maps}"], "--margin", NUMBER_KINDS, None),
    ("training export --model", T, ["export", "--model", "{}", "--out", OUT], "", FILE_KINDS, "json"),
    ("training compare", T, ["compare", "{}", "{}"], "", FILE_KINDS, "json"),
    ("training ensemble", T, ["ensemble", "{}", "--out", OUT], "", FILE_KINDS, "json"),
    ("training ensemble-select", T, ["ensemble-select", "{}", "--maps", "{maps}", "--out", OUT], "", FILE_KINDS, "json"),
    ("training ensemble-select --break-weight", T, ["ensemble-select", "--break-weight", "{}", "{policy}", "--maps", "{maps}", "--out", OUT], "--break-weight", ("negative", "nan", "string"), None),
    ("training distill --teacher", T, ["distill", "--teacher", "{}", "--out", OUT, "--val-maps", "{maps}"], "", FILE_KINDS, "json"),
    ("training distill --beta", T, ["distill", "--beta", "{}", "--teacher", "{policy}", "--out", OUT, "--val-maps", "{maps}"], "--beta", ("negative", "nan", "string"), None),
    ("training train-lstm --epochs", T, ["train-lstm", "--epochs", "{}", "--maps", "{maps}", "--out", OUT], "--epochs", ("zero", "negative", "string"), None),
    ("training finalize", T, ["finalize", "{}", "--maps", "{maps}"], "", FILE_KINDS, "dir"),
    ("training sweep --parallel", T, ["sweep", "--parallel", "{}", "--dry-run"], "--parallel", ("zero", "negative", "string"), None),
    ("training demo --boats", T, ["demo", "--boats", "{}", "--maps", "{maps}", "--out", OUT], "--boats", ("zero", "negative", "string"), None),
    ("fly.py --lake", fly.main, ["--lake", "{}", "--mission", "{mission}", "--start", "5", "5"], "", FILE_KINDS, "npz"),
    ("fly.py --mission", fly.main, ["--mission", "{}", "--lake", "{pond}", "--start", "5", "5"], "", FILE_KINDS, "yaml"),
    ("fly.py --sbes-dropout", fly.main, ["--sbes-dropout", "{}", "--mission", "{mission}", "--lake", "{pond}", "--start", "5", "5"], "--sbes-dropout", ("negative", "nan", "string"), None),
    ("fly.py --start", fly.main, ["--start", "{}", "5", "--mission", "{mission}", "--lake", "{pond}"], "--start", ("nan", "string"), None),
    ("soak.py --missions", soak.main, ["--missions", "{}"], "--missions", ("zero", "negative", "string"), None),
    ("soak.py --policy", soak.main, ["--policy", "{}"], "--policy", FILE_KINDS, "json"),
    ("soak.py --mission-s", soak.main, ["--mission-s", "{}"], "--mission-s", NUMBER_KINDS, None),
    ("scenario_table.py --episode", scenario_table.main, ["--episode", "{}"], "--episode", ("negative", "string"), None),
    ("truth_compare.py --gnss-noise", truth_compare.main, ["--gnss-noise", "{}"], "--gnss-noise", ("negative", "nan", "string"), None),
    ("mission.py --mission-s", hil_mission.main, ["--mission-s", "{}"], "--mission-s", NUMBER_KINDS, None),
    ("tools/flash.py --timeout", flash.main, ["--timeout", "{}", "--port", "/dev/null", "--check-only"], "--timeout", NUMBER_KINDS, None),
    ("tools/feature_table.py", feature_table.main, ["{}"], "", FILE_KINDS, "json"),
    ("tools/plot_heldout.py", plot_heldout.main, ["{}", "--out", OUT], "", FILE_KINDS, "dir"),
]
CASES = [pytest.param(row, kind, id=f"{row[0]}-{kind}") for row in TABLE for kind in row[4]]


def call(main, argv) -> int:
    try:
        return main(argv)
    except SystemExit as e:  # argparse
        return e.code if isinstance(e.code, int) else 2


@pytest.mark.no_replay  # nothing here flies
@pytest.mark.parametrize("row, kind", CASES)
def test_bad_input_exits_2_naming_the_argument_without_traceback_or_output(row, kind, env, tmp_path, capsys):
    name, main, template, option, _, wrong = row
    value = bad_value(env, kind, wrong)
    out = tmp_path / "out" / "result.npz"
    fills = {"out": str(out), "maps": str(env["maps"]), "policy": str(env["policy"]), "csv": str(env["csv"]), "config": str(env["config"]), "mission": str(env["mission"]), "pond": str(env["pond"]), "dir": str(env["wrong"]["dir"])}
    argv = [a.replace("{}", value).format(**fills) if "{}" in a else a.format(**fills) for a in template]
    rc = call(main, argv)
    err = capsys.readouterr().err
    assert rc == 2, f"{name} {kind}: exit {rc}\n{err}"
    assert "Traceback" not in err, err
    named = option or value
    assert named in err or value in err, f"{name} {kind}: the message does not name {named!r}:\n{err}"
    assert not out.exists() and not (out.parent.exists() and any(out.parent.iterdir())), f"{name} {kind}: left {list(out.parent.iterdir())}"


def test_every_shipped_command_is_in_the_table():
    """A new subcommand or script joins the table, or this fails."""
    import argparse

    def subcommands(parser):
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                return set(action.choices)
        return set()

    covered = {row[2][0] for row in TABLE if row[1] in (C, T)}
    no_bad_input = {"mixer-cases", "report", "calibrate", "bench-test"}  # no file or number a user gives them, or covered under another option
    assert subcommands(companion_cli.build_parser()) - covered - no_bad_input == set()
    assert subcommands(training_cli.build_parser()) - covered - no_bad_input == set()
    scripts = {p.stem for p in (ROOT / "hil_tests").glob("*.py") if not p.stem.startswith(("test_", "conftest")) and "def main(" in p.read_text()}
    tested = {row[1].__module__ for row in TABLE if row[1] not in (C, T)}
    assert scripts - tested - {"latency_table"} == set()


def test_a_lake_that_is_all_land_or_unsafe_at_the_start_is_refused_by_fly(env, tmp_path, capsys):
    from training.sim.maps import DepthMap

    land = tmp_path / "land.npz"
    DepthMap(depth=np.full((100, 100), np.nan, np.float32), resolution_m=0.1, name="land").save(land)
    assert call(fly.main, ["--lake", str(land), "--mission", str(env["mission"]), "--start", "5", "5"]) == 2
    err = capsys.readouterr().err
    assert "land" in err and "Traceback" not in err


def test_fly_never_reports_an_earlier_run_as_this_flights_result(env, tmp_path, capsys):
    """A garbled prior map used to pass the mission check; the companion then aborted
    without a run and fly printed the newest summary.json in log_dir -- an earlier
    flight's "success" -- and exited 0. Now the mission is refused (exit 2) and an
    earlier run is never read as this one's."""
    runs = tmp_path / "runs" / "20261201-120000"
    runs.mkdir(parents=True)
    (runs / "summary.json").write_text(json.dumps({"outcome": "success", "reason": "target reached"}))
    garbled = tmp_path / "prior.npz"
    garbled.write_bytes(b"\xab not a map")
    mission = tmp_path / "lake.yaml"
    mission.write_text(env["mission"].read_text().replace(f"log_dir: {env['dir'] / 'runs'}", f"log_dir: {tmp_path / 'runs'}") + f"prior_map: {garbled}\n")
    rc = call(fly.main, ["--mission", str(mission), "--lake", str(env["pond"]), "--start", "5", "5"])
    out = capsys.readouterr()
    assert rc == 2 and "prior_map" in out.err and "outcome: success" not in out.out


def test_probabilities_above_one_are_refused_where_a_fraction_belongs(env, capsys):
    assert call(fly.main, ["--sbes-dropout", "2", "--mission", str(env["mission"]), "--lake", str(env["pond"]), "--start", "5", "5"]) == 2
    assert "argument --sbes-dropout" in capsys.readouterr().err
    assert call(companion_cli.main, ["bench-test", "--power", "0.9"]) == 2
    assert "argument --power" in capsys.readouterr().err
