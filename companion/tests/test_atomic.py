import pytest

from companion.atomic import atomic_path, write_text_atomic


def test_a_write_that_fails_half_way_leaves_the_previous_file_and_no_temporary(tmp_path):
    target = tmp_path / "results" / "eval.json"
    write_text_atomic(target, "old\n")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half of a new res")
            raise RuntimeError("stopped")
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in target.parent.iterdir()) == ["eval.json"]


def test_a_complete_write_replaces_the_file_and_numpy_keeps_the_name(tmp_path):
    import numpy as np

    target = tmp_path / "map.npz"
    with atomic_path(target, suffix=".npz") as tmp:
        np.savez(tmp, depth=np.ones((2, 2)))
    assert np.load(target)["depth"].sum() == 4 and [p.name for p in tmp_path.iterdir()] == ["map.npz"]
