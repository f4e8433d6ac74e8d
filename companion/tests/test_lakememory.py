import numpy as np
import pytest

from companion.cli import main as companion
from companion.geo import LocalFrame
from companion.lakememory import LakeMemoryError, load_lake_map, merge_maps


def save(path, depth, res=1.0, origin=(46.0, 11.0), confidence=None):
    extra = {} if origin is None else {"origin_lat": np.float64(origin[0]), "origin_lon": np.float64(origin[1])}
    if confidence is not None:
        extra["confidence"] = np.asarray(confidence, np.float32)
    np.savez(path, depth=np.asarray(depth, np.float32), resolution_m=np.float64(res), **extra)
    return path


def test_two_surveys_merge_by_confidence_each_placed_by_its_own_corner(tmp_path):
    """A survey (confidence 0.5 everywhere, 2.0 m) and an imported one (no confidence: known
    cells count 1, 1.0 m) whose corner lies 2 m east: the overlap is their weighted mean,
    known 1 - 0.5 * 0 = 1; the rest keeps each one's own; two cells were known by both."""
    frame = LocalFrame(46.0, 11.0)
    east_lat, east_lon = (float(v) for v in frame.to_latlon(2.0, 0.0))
    a = save(tmp_path / "a.npz", np.full((2, 4), 2.0), confidence=np.full((2, 4), 0.5))
    b = save(tmp_path / "b.npz", np.full((2, 4), 1.0), origin=(east_lat, east_lon))
    lake = merge_maps([a, b])
    assert lake.depth.shape == (2, 6) and lake.resolution_m == 1.0
    np.testing.assert_allclose(lake.depth[0], [2.0, 2.0, 4 / 3, 4 / 3, 1.0, 1.0], rtol=1e-6)  # (0.5 * 2 + 1 * 1) / 1.5
    np.testing.assert_allclose(lake.confidence[0], [0.5, 0.5, 1.0, 1.0, 1.0, 1.0])
    assert lake.sources[0].tolist() == [1, 1, 2, 2, 1, 1]
    assert lake.origin == pytest.approx((46.0, 11.0))


def test_coarser_maps_join_the_finest_grid_and_unknown_cells_stay_unknown(tmp_path):
    fine = np.full((4, 4), np.nan)
    fine[0, 0] = 1.2
    a = save(tmp_path / "fine.npz", fine, res=0.5)
    b = save(tmp_path / "coarse.npz", [[np.nan, 2.5], [np.nan, np.nan]], res=1.0)
    lake = merge_maps([a, b])
    assert lake.resolution_m == 0.5 and lake.depth.shape == (4, 4)
    assert lake.depth[0, 0] == pytest.approx(1.2) and np.isfinite(lake.depth).sum() == 1 + 4  # the coarse cell covers 2 x 2 fine ones
    assert np.all(lake.depth[0:2, 2:4] == pytest.approx(2.5)) and lake.confidence[3, 0] == 0.0
    with pytest.raises(LakeMemoryError, match="not a multiple"):
        merge_maps([save(tmp_path / "c.npz", [[1.0]], res=0.3), a])
    with pytest.raises(LakeMemoryError, match="cannot be placed in one frame"):
        merge_maps([a, save(tmp_path / "nocorner.npz", [[1.0]], origin=None)])


def test_the_lake_command_merges_shows_and_the_result_is_a_prior_map(tmp_path, capsys):
    from companion.priormap import load_prior_map

    a = save(tmp_path / "a.npz", np.full((10, 10), 1.5), confidence=np.full((10, 10), 0.8))
    b = save(tmp_path / "b.npz", np.full((10, 10), 1.7), confidence=np.full((10, 10), 0.2))
    out = tmp_path / "lake.npz"
    assert companion(["lake", "merge", str(a), str(b), "--out", str(out), "--png", str(tmp_path / "cov.png")]) == 0
    assert (tmp_path / "cov.png").stat().st_size > 5000
    prior = load_prior_map(out)
    assert prior.depth[5, 5] == pytest.approx(1.54) and prior.confidence[5, 5] == pytest.approx(1 - 0.2 * 0.8)
    assert load_lake_map(out).sources.max() == 2
    assert companion(["lake", "show", str(out)]) == 0
    assert '"max_sources": 2' in capsys.readouterr().out
    assert companion(["lake", "merge", str(a)]) == 2  # no --out
    garbled = tmp_path / "g.npz"
    garbled.write_bytes(b"nope")
    assert companion(["lake", "merge", str(garbled), "--out", str(tmp_path / "x.npz")]) == 2
    assert not (tmp_path / "x.npz").exists()
