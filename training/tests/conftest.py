import pytest

from lakes import strip_lake
from training.sim.maps import generate_lake, map_seeds
from training.sim.mapset import MapSet, TaskConfig


@pytest.fixture(scope="session")
def strip_maps() -> MapSet:
    return MapSet([strip_lake()], TaskConfig(goals_per_map=4))


@pytest.fixture(scope="session")
def lake_maps() -> MapSet:
    return MapSet([generate_lake(s) for s in map_seeds("train", 4)], TaskConfig(goals_per_map=8))


@pytest.fixture(scope="session")
def lake_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("maps")
    for s in map_seeds("train", 3):
        generate_lake(s).save(d / f"lake_{s}.npz")
    return d
