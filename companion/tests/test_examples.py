from pathlib import Path

import pytest

from companion.mission import load_mission

MISSIONS = sorted((Path(__file__).resolve().parents[2] / "missions").glob("*.yaml"))


@pytest.mark.parametrize("path", MISSIONS, ids=lambda p: p.name)
def test_example_missions_validate(path):
    m = load_mission(path)
    assert m.policy.is_file()


def test_there_are_example_missions():
    assert MISSIONS
