"""docs/field.md tried as a new user would: every command in it runs, in the
order the page gives them, against the firmware SITL on a simulated lake.

Only what a user has and we do not is substituted: the serial port (the
SITL's pty instead of /dev/ttyUSB0), the user's own files (their mission is
the example mission with that port, their survey CSV is the one this boat
just measured), the answers typed at the prompts, and durations (a minute of
echosounder calibration becomes a few seconds). Training a policy takes hours:
those two commands go through the real argument parser only (as every
documented command does in companion/tests/test_docs_commands.py), and the
smoke tests in training/tests run them with tiny budgets.
"""

import csv
import math
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from companion.mission import load_mission
from lockstep import LockstepWorld
from sitl import RealtimeWorld, Sitl
from training.sim.mapset import MapSet

ROOT = Path(__file__).resolve().parents[1]
FIELD = ROOT / "docs" / "field.md"
TOO_LONG = ("python -m training train ", "python -m training export ")
THRUSTER_ANSWERS = "y\n" + ("n\nn\ny\n" + "n\ny\n") * 2 + "y\n" * 4


def field_commands() -> list[str]:
    """The commands docs/field.md shows: indented blocks and `inline` spans, in page order."""
    out = []
    for line in FIELD.read_text().splitlines():
        text = line.strip()
        if line.startswith("    ") and text.startswith(("companion ", "python ", "make fly ")):
            out.append(text)
            continue
        for span in re.findall(r"`([^`]+)`", line):
            # `companion survey` alone names a subcommand in prose; a command has arguments.
            if span.startswith(("companion ", "python -m ")) and len(span.split()) > 2:
                out.append(span)
    return out


def safe_start(one: MapSet, target, limit: float, shore: float, want_m: float = 8.0):
    """A point about `want_m` from the target in safe water (the user puts the boat there)."""
    for r in (want_m, 6.0, 10.0, 4.0, 12.0):
        for a in np.linspace(0, 2 * np.pi, 24, endpoint=False):
            p = (target[0] + r * math.cos(a), target[1] + r * math.sin(a))
            if all(shore + 0.2 < one.depth_at(np.array([0]), np.array([q]))[0] < limit - 0.3 for q in (p, target)):
                return p
    return None


@pytest.fixture(scope="module")
def lake(tmp_path_factory):
    """An unseen lake on which the example mission's target is in safe water."""
    from training.sim.maps import generate_lake, load_map, map_seeds

    mission = load_mission(ROOT / "missions" / "example_lake.yaml")
    d = tmp_path_factory.mktemp("lake")
    for seed in map_seeds("test", 30):
        path = d / f"lake_{seed}.npz"
        generate_lake(seed).save(path)
        one = MapSet([load_map(path)])
        start = safe_start(one, mission.target_xy, mission.depth_limit_m, mission.shallow_limit_m)
        if start is not None:
            return one, start
        path.unlink()
    pytest.skip("no generated lake has the example target in safe water")


def run(cmd: str, **kw) -> subprocess.CompletedProcess:
    args = shlex.split(cmd)
    if args[0] == "companion":
        args = [sys.executable, "-m", "companion", *args[1:]]
    elif args[0] == "python":
        if args[1].startswith(("hil_tests/", "tools/")):
            args[1] = str(ROOT / args[1])  # the project's scripts, run from the user's folder
        args = [sys.executable, *args[1:]]
    return subprocess.run(args, capture_output=True, text=True, timeout=300, cwd=kw.pop("cwd"), **kw)


def test_the_field_procedure_runs_as_written(tmp_path, lake):
    one, start = lake
    cmds = field_commands()
    assert len(cmds) >= 10, cmds
    example = (ROOT / "missions" / "example_lake.yaml").read_text()
    workdir = tmp_path / "user"
    (workdir / "missions").mkdir(parents=True)
    (workdir / "models").mkdir()
    policy = re.search(r"^policy: (\S+)", example, re.M).group(1)
    (workdir / "models" / Path(policy).name).symlink_to((ROOT / "missions" / policy).resolve())
    # The user's mission: the example, on the port the simulated boat's firmware is on.
    (workdir / "missions" / "your_lake.yaml").write_text(example.replace("serial:///dev/ttyUSB0:921600", f"serial://{workdir / 'boat.pty'}:921600"))
    ran, skipped = [], []
    run_dir: Path | None = None

    for cmd in cmds:
        if cmd.startswith("make fly "):
            # The rehearsal target: it runs hil_tests/fly.py with the variables as its options (make -n
            # shows it does); the rehearsal itself is then flown as the script, below.
            dry = subprocess.run(["make", "-n", *shlex.split(cmd)[1:]], cwd=ROOT, capture_output=True, text=True)
            fly_line = next(line for line in dry.stdout.splitlines() if "hil_tests/fly.py" in line)
            cmd = "python " + fly_line[fly_line.index("hil_tests/fly.py") :]
        if cmd.startswith(TOO_LONG):
            skipped.append(cmd)
            continue
        if cmd.startswith("python hil_tests/fly.py"):
            # A rehearsal in the loop: the demo mission and its lake, as `make maps` writes it.
            from training.sim.maps import generate_lake

            lake_file = re.search(r"--lake (\S+)", cmd).group(1)
            seed = int(re.search(r"lake_(\d+)\.npz", lake_file).group(1))
            generate_lake(seed).save(workdir / lake_file)
            shipped = re.search(r"^policy: (\S+)", (ROOT / "missions" / "demo.yaml").read_text(), re.M).group(1)
            (workdir / "missions" / "demo.yaml").write_text((ROOT / "missions" / "demo.yaml").read_text())
            if not (workdir / "models" / Path(shipped).name).exists():
                (workdir / "models" / Path(shipped).name).symlink_to((ROOT / "missions" / shipped).resolve())
            r = run(cmd, cwd=workdir)
            assert r.returncode in (0, 1), f"{cmd}\n{r.stdout[-3000:]}\n{r.stderr[-2000:]}"
            assert "outcome:" in r.stdout and "run directory:" in r.stdout, r.stdout
            ran.append(cmd)
            continue
        if cmd.startswith("companion run"):
            # The user's mission: the example with the simulator's port, flown on simulated time.
            mission = load_mission(workdir / "missions" / "your_lake.yaml")
            (tmp_path / "fw-run").mkdir()
            with Sitl(tmp_path / "fw-run", lockstep=True) as fw:
                world = LockstepWorld(fw, one, 0, mission.frame, start, 0.0, workdir / "boat.pty", target_xy=mission.target_xy)
                try:
                    r = run(cmd, cwd=workdir)
                finally:
                    world.close()
            assert r.returncode in (0, 1), f"{cmd}\n{r.stdout}\n{r.stderr}"  # 1: the mission ended without the target
            summaries = sorted((workdir / "runs" / "missions").glob("*/summary.json"))
            assert summaries, r.stdout + r.stderr
            run_dir = summaries[-1].parent
            ran.append(cmd)
            continue
        if "RUN_DIR" in cmd:
            assert run_dir is not None, f"{cmd}: shown before any run"
            cmd = cmd.replace("RUN_DIR", str(run_dir))
        if "survey.csv" in cmd:
            # The user's own survey: here, the depths this boat just read.
            with open(run_dir / "samples.csv") as f, open(workdir / "survey.csv", "w", newline="") as g:
                w = csv.writer(g)
                w.writerow(["x", "y", "depth"])
                for row in csv.DictReader(f):
                    if row["depth_fresh"] == "1" and math.isfinite(float(row["reading_x_m"])):
                        w.writerow([row["reading_x_m"], row["reading_y_m"], row["depth_m"]])
        stdin = None
        if "--link" in cmd:
            fw_dir = tmp_path / f"fw-{len(ran)}"
            fw_dir.mkdir()
            with Sitl(fw_dir, lockstep=False) as fw:
                link = f"serial://{fw.link_path}:921600"
                cmd = cmd.replace("serial:///dev/ttyUSB0:921600", link).replace("--link ...", f"--link {link}")
                if cmd.startswith("companion bench-test"):
                    stdin = "YES\n"
                elif cmd.startswith("companion calibrate thrusters"):
                    stdin = THRUSTER_ANSWERS
                elif cmd.startswith("companion calibrate sbes"):
                    cmd += " --seconds 4"  # the doc's minute, shortened
                lat, lon = load_mission(ROOT / "missions" / "example_lake.yaml").frame.to_latlon(*start)
                world = RealtimeWorld(fw, float(lat), float(lon), depth_m=1.6)
                try:
                    r = run(cmd, cwd=workdir, input=stdin)
                finally:
                    world.close()
        else:
            r = run(cmd, cwd=workdir)
        assert r.returncode == 0, f"{cmd}\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}"
        ran.append(cmd)

    names = {c.split()[1] if c.startswith("companion") else c.split()[3] if c.startswith("python -m") else c.split()[1] for c in ran}
    assert {"bench-test", "status", "calibrate", "check", "run", "replay", "survey", "import-survey", "hil_tests/fly.py"} <= names, names
    assert (workdir / "my_lake.npz").is_file() and (workdir / "data" / "maps" / "mine" / "lake.npz").is_file()
    assert skipped == [c for c in cmds if c.startswith(TOO_LONG)]
