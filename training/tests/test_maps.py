
import numpy as np
import pytest

from companion.geo import LocalFrame
from training.cli import main as cli
from training.sim.maps import TEST_SEED_BASE, DepthMap, MapFormatError, generate_lake, load_map, map_seeds
from training.sim.mapset import MapSet, TaskConfig
from training.sim.survey import SurveyError, import_survey


def test_generator_is_deterministic_and_seeds_are_disjoint():
    a, b, c = generate_lake(1000), generate_lake(1000), generate_lake(1001)
    np.testing.assert_array_equal(a.depth, b.depth)
    assert not np.array_equal(a.depth, c.depth)
    splits = [set(map_seeds(s, 200)) for s in ("train", "val", "test")]
    assert splits[0].isdisjoint(splits[1]) and splits[0].isdisjoint(splits[2]) and splits[1].isdisjoint(splits[2])
    assert min(map_seeds("test", 100)) == TEST_SEED_BASE


@pytest.mark.parametrize("seed", map_seeds("train", 3) + map_seeds("test", 2))
def test_lakes_have_shore_safe_band_and_basins_deeper_than_the_limit(seed):
    d = generate_lake(seed).depth
    assert d.shape == (500, 500)
    assert (d <= 0).mean() > 0.2  # shore and land all around
    assert ((d >= 1.0) & (d <= 2.0)).mean() > 0.05  # the safe band
    assert (d > 3.0).mean() > 0.02  # deeper than L_d
    # the border is land: a boat can only leave the lake over the shore
    assert (d[0] <= 0).all() and (d[-1] <= 0).all() and (d[:, 0] <= 0).all() and (d[:, -1] <= 0).all()


def test_map_file_round_trip_and_clear_errors(tmp_path):
    m = DepthMap(depth=np.arange(12, dtype=np.float32).reshape(3, 4), resolution_m=0.5, name="pond", origin_lat=46.1, origin_lon=11.2)
    m.save(tmp_path / "pond.npz")
    back = load_map(tmp_path / "pond.npz")
    np.testing.assert_array_equal(back.depth, m.depth)
    assert (back.resolution_m, back.name, back.origin_lat, back.origin_lon) == (0.5, "pond", 46.1, 11.2)
    np.savez(tmp_path / "bad.npz", depth=np.zeros((3, 3)))
    with pytest.raises(MapFormatError, match="resolution_m"):
        load_map(tmp_path / "bad.npz")
    (tmp_path / "junk.npz").write_text("not a zip")
    with pytest.raises(MapFormatError, match="not a .npz map .not a zip archive"):  # not numpy's "pickled data"
        load_map(tmp_path / "junk.npz")
    (tmp_path / "torn.npz").write_bytes(b"PK\x03\x04 cut short")
    with pytest.raises(MapFormatError, match="not a readable"):
        load_map(tmp_path / "torn.npz")
    np.savez(tmp_path / "flat.npz", depth=np.zeros(5), resolution_m=0.1)
    with pytest.raises(MapFormatError, match="2-D"):
        load_map(tmp_path / "flat.npz")


def test_nan_land_in_external_maps_is_treated_as_shore(strip_maps):
    from lakes import strip_lake

    m = strip_lake()
    m.depth[m.depth <= 0] = np.nan
    ms = MapSet([m], TaskConfig(goals_per_map=2))
    assert ms.depth_at(np.array([0]), np.array([[10.0, 1.0]]))[0] < 0


def test_geodesic_is_the_path_length_through_safe_water(strip_maps):
    ms = strip_maps
    for g in range(ms.goals_per_map):
        goal = ms.goals_xy[0, g]
        starts = ms.coarse_cell_centre(ms.starts_of(0, g))
        assert (np.hypot(*(starts - goal).T) >= ms.task.min_start_target_m - 1e-9).all()
        geo = ms.geodesic_at(np.zeros(len(starts), int), np.full(len(starts), g), starts)
        straight = np.hypot(*(starts - goal).T)
        # the strip is convex: geodesic ~ straight line (8-connected grid: <= 8.3 % longer)
        assert (geo >= straight - 1e-6).all() and (geo <= straight * 1.083 + 0.5).all()


def test_geodesic_goes_around_a_wall():
    from scipy.sparse.csgraph import dijkstra

    from training.sim.mapset import _grid_graph

    res = 0.1
    depth = np.full((200, 300), 1.5, dtype=np.float32)  # 30 x 20 m pond
    depth[:, :5] = depth[:, -5:] = -1
    depth[:5] = depth[-5:] = -1
    depth[:160, 145:155] = -1  # a wall from the south shore to y = 16 m
    ms = MapSet([DepthMap(depth, res)], TaskConfig(goals_per_map=1, min_start_target_m=5.0))
    safe, _ = ms.coarse_masks()
    wg = safe.shape[2]
    a, b = 6 * wg + 20, 6 * wg + 40  # (10.25, 3.25) m and (20.25, 3.25) m
    dist = dijkstra(_grid_graph(safe[0], ms.geo_cell_m), directed=False, indices=a)[b]
    # over the wall's end at y = 16 m and back: at least 2 * 12.75 m
    assert dist > 2 * 12.75 and np.isfinite(dist)


def test_import_survey_xy_csv_reconstructs_a_plane(tmp_path):
    rng = np.random.default_rng(0)
    x, y = rng.uniform(0, 20, 800), rng.uniform(0, 10, 800)
    d = 0.5 + 0.1 * x + 0.05 * y
    p = tmp_path / "s.csv"
    p.write_text("x,y,depth\n" + "\n".join(f"{a:.3f},{b:.3f},{c:.4f}" for a, b, c in zip(x, y, d)))
    m = import_survey(p, resolution_m=0.5, margin_m=2.0)
    gx = (np.arange(m.shape[1]) + 0.5) * 0.5 - 2.0 + x.min()
    gy = (np.arange(m.shape[0]) + 0.5) * 0.5 - 2.0 + y.min()
    truth = 0.5 + 0.1 * gx[None, :] + 0.05 * gy[:, None]
    inside = np.isfinite(m.depth)
    assert inside.mean() > 0.5
    assert np.abs(m.depth[inside] - truth[inside]).max() < 0.01
    assert np.isnan(m.depth[0, 0])  # the margin beyond the survey is unknown


def test_import_survey_latlon_sets_the_origin(tmp_path):
    frame = LocalFrame(46.0, 11.0)
    xs, ys = np.meshgrid(np.linspace(0, 30, 16), np.linspace(0, 20, 11))
    lat, lon = frame.to_latlon(xs.ravel(), ys.ravel())
    p = tmp_path / "ll.csv"
    p.write_text("lat,lon,depth\n" + "\n".join(f"{a:.8f},{b:.8f},1.5" for a, b in zip(lat, lon)))
    m = import_survey(p, resolution_m=0.5, margin_m=1.0)
    assert m.origin_lat == pytest.approx(46.0 - 1.0 / 111_000, abs=2e-6)
    w, h = m.extent_m
    assert w == pytest.approx(32.0, abs=0.6) and h == pytest.approx(22.0, abs=0.6)


def test_import_survey_errors_name_the_line(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("x,y,depth\n1,2,3\n4,five,6\n")
    with pytest.raises(SurveyError, match="line 3"):
        import_survey(p)
    p.write_text("east,north,z\n1,2,3\n")
    with pytest.raises(SurveyError, match="header"):
        import_survey(p)
    assert cli(["import-survey", str(p), "--out", str(tmp_path / "o.npz")]) == 2


def test_generate_maps_cli_writes_npz_and_png(tmp_path):
    assert cli(["generate-maps", "--out", str(tmp_path), "--train", "2", "--val", "0", "--test", "1"]) == 0
    train = sorted((tmp_path / "train").glob("*.npz"))
    test = sorted((tmp_path / "test").glob("*.npz"))
    assert len(train) == 2 and len(test) == 1
    assert all(p.with_suffix(".png").stat().st_size > 10_000 for p in train + test)
    assert load_map(train[0]).resolution_m == pytest.approx(0.1)


def test_generate_maps_set_changes_the_lakes_and_keeps_what_made_them(tmp_path):
    import yaml

    from training.sim.maps import LakeConfig, generate_lake, lake_config_with, map_seeds

    gentle = ["--set", "holes=[0,0]", "--set", "islands=[0, 0]", "--set", "max_depth_m=[3.3,4.0]"]
    assert cli(["generate-maps", "--out", str(tmp_path), "--train", "0", "--val", "0", "--test", "2", "--no-png", *gentle]) == 0
    kept = yaml.safe_load((tmp_path / "lake_config.yaml").read_text())
    assert kept["holes"] == [0, 0] and kept["max_depth_m"] == [3.3, 4.0] and kept["bays"] == list(LakeConfig().bays)
    for path, seed in zip(sorted((tmp_path / "test").glob("*.npz")), map_seeds("test", 2)):
        depth = load_map(path).depth
        default = generate_lake(seed).depth
        assert np.nanmax(depth) < np.nanmax(default)  # no holes, a shallower basin
        assert np.nanmax(depth) < 4.0 + 0.6  # the basin's range plus the noise
        # the kept fields make the same lake again
        assert np.array_equal(generate_lake(seed, lake_config_with(kept)).depth, depth)


@pytest.mark.parametrize(
    "bad, says",
    [
        ("hills=[0,1]", "not a lake-generator field"),
        ("holes=[2,1]", "low <= high"),
        ("holes=[0.5,1]", "whole numbers"),
        ("max_depth_m=4", "[low, high]"),
        ("size_m=-3", "a number > 0"),
        ("holes", "KEY=VALUE"),
    ],
)
def test_generate_maps_set_refuses_bad_fields_and_writes_nothing(tmp_path, capsys, bad, says):
    out = tmp_path / "maps"
    assert cli(["generate-maps", "--out", str(out), "--train", "1", "--val", "0", "--test", "0", "--no-png", "--set", bad]) == 2
    assert says in capsys.readouterr().err
    assert not out.exists()


def test_local_frame_round_trip_and_scale():
    f = LocalFrame(46.0, 11.0)
    x, y = f.to_xy(46.0 + 1e-3, 11.0 + 1e-3)
    assert y == pytest.approx(111.1, rel=0.002) and x == pytest.approx(77.3, rel=0.01)
    lat, lon = f.to_latlon(x, y)
    assert lat == pytest.approx(46.001, abs=1e-12) and lon == pytest.approx(11.001, abs=1e-12)
    with pytest.raises(ValueError):
        LocalFrame(95.0, 0.0)


def _build_after(barrier, directory, out):
    from training.sim.mapset import MapSet

    barrier.wait()
    try:
        MapSet.from_dir(directory)
        out.put("ok")
    except Exception as e:  # noqa: BLE001 -- reported to the parent
        out.put(repr(e))


def test_parallel_runs_fill_one_geodesic_cache_without_tripping_each_other(tmp_path, lake_dir):
    import multiprocessing as mp
    import shutil

    from training.sim.mapset import MapSet

    d = tmp_path / "maps"
    shutil.copytree(lake_dir, d, ignore=shutil.ignore_patterns(".cache"))
    ctx = mp.get_context("fork")
    barrier, out = ctx.Barrier(4), ctx.Queue()
    procs = [ctx.Process(target=_build_after, args=(barrier, d, out)) for _ in range(4)]
    for p in procs:
        p.start()
    results = [out.get(timeout=120) for _ in procs]
    for p in procs:
        p.join()
    assert results == ["ok"] * 4
    assert len(list((d / ".cache").glob("geodesic_*.npz"))) == 1 and not list((d / ".cache").glob(".tmp_*"))
    MapSet.from_dir(d)  # and the cache reads back


def test_bilinear_lookup_kernel_equals_the_numpy_reference():
    from training.sim.mapset import bilinear_stack, bilinear_stack_numpy

    rng = np.random.default_rng(2)
    grids = rng.uniform(-1, 5, (5, 30, 40)).astype(np.float32)
    for shape in ((64, 2), (64, 4, 2), (1, 2)):
        xy = rng.uniform(-3, 45, shape)  # some points off the grid
        index = rng.integers(0, 5, shape[0])
        for outside in (-1.0, None):
            got, want = bilinear_stack(grids, index, xy, 1.0, outside), bilinear_stack_numpy(grids, index, xy, 1.0, outside)
            assert got.shape == want.shape == shape[:-1]
            np.testing.assert_array_equal(got, want)


def test_import_survey_reads_a_map_that_companion_survey_wrote(tmp_path):
    """docs/field.md: `import-survey` takes `companion survey`'s maps (it read them as
    text and failed on the first byte); the known cells come back, in the same place."""
    depth = np.full((20, 30), np.nan, np.float32)
    depth[5:15, 4:26] = np.linspace(1.0, 2.5, 22, dtype=np.float32)[None, :]  # a slope toward +x
    DepthMap(depth=depth, resolution_m=1.0, name="surveyed", origin_lat=46.0, origin_lon=11.0).save(tmp_path / "survey.npz")
    m = import_survey(tmp_path / "survey.npz", resolution_m=0.5, margin_m=0.0)
    assert m.resolution_m == 0.5 and np.isfinite(m.depth).sum() > 500
    assert m.origin_lat == pytest.approx(46.0 + 5.5 / 111_132, abs=2e-7)  # the first known cell's centre, north of the corner
    known = m.depth[np.isfinite(m.depth)]
    assert known.min() == pytest.approx(1.0, abs=0.05) and known.max() == pytest.approx(2.5, abs=0.05)
    assert cli(["import-survey", str(tmp_path / "survey.npz"), "--out", str(tmp_path / "again.npz"), "--resolution", "0.5"]) == 0
    DepthMap(depth=depth, resolution_m=1.0, name="no corner").save(tmp_path / "local.npz")
    assert import_survey(tmp_path / "local.npz", resolution_m=1.0, margin_m=0.0).origin_lat is None


def test_import_survey_refuses_a_stray_point_that_would_need_an_endless_grid(tmp_path):
    p = tmp_path / "stray.csv"
    p.write_text("x,y,depth\n1,2,3\n4,5,6\n7,1,2\n1e308,5,2\n")
    with pytest.raises(SurveyError, match="too large a grid"):
        import_survey(p)
    assert cli(["import-survey", str(p), "--out", str(tmp_path / "o.npz")]) == 2
    assert not (tmp_path / "o.npz").exists()
    with pytest.raises(SurveyError, match="--resolution"):
        import_survey(p, resolution_m=float("nan"))
