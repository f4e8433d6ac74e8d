import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "companion" / "tests"))  # make_policy: a small ONNX policy without torch

import pytest  # noqa: E402

REPLAY_BOUND = 1e-5
"""`companion replay` must give back the actions the boat sent, to this."""


def replay_problems(root: Path) -> list[str]:
    """Replay every run directory the companion wrote under ``root``; one line
    per run whose replayed actions differ from the logged ones by more than
    ``REPLAY_BOUND`` (a run with no samples has nothing to replay)."""
    from companion.offline import replay
    from companion.runlog import read_samples

    out = []
    for settings in sorted(root.rglob("settings.json")):
        run = settings.parent
        if not (run / "samples.csv").exists() or not read_samples(run):
            continue
        res = replay(run)
        if not res["max_action_difference"] < REPLAY_BOUND:
            out.append(f"{run}: replay differs from the flight by {res['max_action_difference']:.3g} (bound {REPLAY_BOUND:g}); see {res['replay_csv']}")
    return out


@pytest.fixture(autouse=True)
def every_flight_replays_exactly(request, tmp_path):
    """After each test, every mission it flew is replayed from its log: the log
    holds what the pilot was given (compass included), so a replay is exact."""
    yield
    if request.node.get_closest_marker("no_replay") is None:
        problems = replay_problems(tmp_path)
        assert not problems, "\n".join(problems)


def pytest_configure(config):
    config.addinivalue_line("markers", "no_replay: the test's flights are not replayed afterwards (say why beside it)")
