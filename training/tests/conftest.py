import numpy as np
import pytest

from training.maps import DepthMap, generate_lake, map_seeds
from training.mapset import MapSet, TaskConfig


def strip_lake() -> DepthMap:
    """40 x 20 m: land for y < 4 m, a 1.5 m-deep safe strip for 4 <= y < 12,
    water deeper than L_d = 3 m for y >= 12. Known geometry for exact tests."""
    res = 0.1
    h, w = 200, 400
    y = (np.arange(h) + 0.5) * res
    depth = np.empty((h, w), dtype=np.float32)
    depth[:] = np.where(y < 4.0, -0.5, np.where(y < 12.0, 1.5, 5.0))[:, None]
    return DepthMap(depth=depth, resolution_m=res, name="strip")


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
