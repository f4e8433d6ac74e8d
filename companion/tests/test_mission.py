import textwrap

import pytest

from companion.cli import main as companion
from companion.mission import MissionError, load_mission, point_in_polygon

from policy_factory import make_policy

GOOD = """
link: serial:///dev/ttyUSB0:921600
origin: {lat: 46.0, lon: 11.0}
target: {x: 30.0, y: 20.0}
depth_limit_m: 3.0
geofence: [{x: 1, y: 1}, {x: 49, y: 1}, {x: 49, y: 49}, {x: 1, y: 49}]
policy: policy.onnx
belief: {lengthscale_m: 3.0}
timeouts: {heartbeat_s: 2.0}
"""


def write(tmp_path, text, name="lake.yaml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def problems(tmp_path, text):
    with pytest.raises(MissionError) as e:
        load_mission(write(tmp_path, text))
    return e.value.problems


def test_the_belief_is_the_policys_trained_one_with_the_missions_entries_on_top(tmp_path):
    """The extrapolation baseline (not a mission entry) and the variant's
    extrapolation come from the policy; lengthscale_m from the mission."""
    make_policy(tmp_path / "policy.onnx", variant="gp", belief={"extrapolation_baseline_m": 1.0, "lengthscale_m": 2.0, "sigma_sbes_m": 0.05})
    m = load_mission(write(tmp_path, GOOD))
    assert m.belief.extrapolation_baseline_m == 1.0 and m.belief.sigma_sbes_m == 0.05  # trained
    assert m.belief.lengthscale_m == 3.0 and m.belief.extrapolation  # the mission's; gp extrapolates
    make_policy(tmp_path / "policy.onnx", variant="gp_plain", belief={"extrapolation": True})
    assert not load_mission(write(tmp_path, GOOD)).belief.extrapolation  # gp_plain never does, as in training
    make_policy(tmp_path / "policy.onnx", variant="gp")  # exported without belief settings: the defaults
    assert load_mission(write(tmp_path, GOOD)).belief.extrapolation_baseline_m == 0.0
    make_policy(tmp_path / "policy.onnx", variant="gp", belief={"extrapolation_horizon_s": 2.0})  # from a newer trainer
    assert any("extrapolation_horizon_s" in p and "update the companion" in p for p in problems(tmp_path, GOOD))


def test_a_good_mission_loads_into_typed_settings(tmp_path, policy_file):
    m = load_mission(write(tmp_path, GOOD))
    assert m.link.kind == "serial" and m.link.device == "/dev/ttyUSB0" and m.link.baud == 921600
    assert m.target_xy == (30.0, 20.0) and m.depth_limit_m == 3.0 and m.timeouts.heartbeat_s == 2.0
    assert m.policy == policy_file and m.on_link_loss == "reconnect"
    assert m.geofence_xy[2] == (49.0, 49.0)
    assert m.heading_source == "auto" and m.timeouts.compass_s == 1.0
    m = load_mission(write(tmp_path, GOOD + "heading_source: gnss\n"))
    assert m.heading_source == "gnss"


def test_target_in_lat_lon_is_projected_into_the_local_frame(tmp_path, policy_file):
    m = load_mission(write(tmp_path, GOOD.replace("target: {x: 30.0, y: 20.0}", "target: {lat: 46.0001, lon: 11.0002}")))
    assert m.target_xy[0] == pytest.approx(15.5, abs=0.2) and m.target_xy[1] == pytest.approx(11.1, abs=0.1)


@pytest.mark.parametrize(
    "change, expected",
    [
        (("depth_limit_m: 3.0", "depth_limit_m: -1"), "depth_limit_m: must be > 0"),
        (("depth_limit_m: 3.0", "depth_limit_m: deep"), "depth_limit_m: expected a number"),
        (("link: serial:///dev/ttyUSB0:921600", "link: com3"), "link: expected serial://"),
        (("policy: policy.onnx", "policy: missing.onnx"), "policy: file not found"),
        (("target: {x: 30.0, y: 20.0}", "target: {x: 30.0, y: 60.0}"), "target: (30.0, 60.0) m lies outside the area"),
        (("target: {x: 30.0, y: 20.0}", "target: {x: 48.5, y: 48.9}\ngeofence: [{x: 1, y: 1}, {x: 40, y: 1}, {x: 1, y: 40}]"), "geofence"),
        (("belief: {lengthscale_m: 3.0}", "belief: {lengthscale_m: 0}"), "belief: BeliefConfig: lengthscale_m must be > 0"),
        (("belief: {lengthscale_m: 3.0}", "belief: {lenghtscale_m: 3}"), "belief.lenghtscale_m: unknown field"),
        (("timeouts: {heartbeat_s: 2.0}", "timeouts: {heartbeat_s: 0}"), "timeouts.heartbeat_s: must be > 0"),
        (("depth_limit_m: 3.0", "depth_limit_m: 3.0\ncolour: red"), "colour: unknown field"),
        (("depth_limit_m: 3.0", "depth_limit_m: 3.0\nheading_source: magnetometer"), "heading_source: expected one of auto, compass, gnss"),
        (("origin: {lat: 46.0, lon: 11.0}", ""), "origin: required"),
    ],
)
def test_each_bad_field_is_named_with_what_is_wrong(tmp_path, policy_file, change, expected):
    old, new = change
    text = GOOD.replace(old, new)
    if "geofence: [{x: 1, y: 1}, {x: 40" in new:
        text = text.replace("geofence: [{x: 1, y: 1}, {x: 49, y: 1}, {x: 49, y: 49}, {x: 1, y: 49}]\n", "")
        expected = "target: outside the geofence"
    found = problems(tmp_path, text)
    assert any(p.startswith(expected) for p in found), found


def test_every_problem_is_reported_at_once(tmp_path, policy_file):
    found = problems(tmp_path, GOOD.replace("depth_limit_m: 3.0", "depth_limit_m: x\nwat: 1").replace("policy.onnx", "nope.onnx"))
    assert len(found) == 3


def test_policy_whose_observation_does_not_match_is_refused(tmp_path):
    make_policy(tmp_path / "policy.onnx", variant="gp", obs_size=61)
    assert any("policy: expects observations of size 61" in p for p in problems(tmp_path, GOOD))
    make_policy(tmp_path / "policy.onnx", variant="privileged")
    assert any("true depth map" in p for p in problems(tmp_path, GOOD))


def test_check_command_exits_0_or_2_with_one_line_per_problem_and_no_traceback(tmp_path, policy_file, capsys):
    good = write(tmp_path, GOOD)
    assert companion(["check", str(good)]) == 0
    assert "ok" in capsys.readouterr().out
    bad = write(tmp_path, GOOD.replace("depth_limit_m: 3.0", "depth_limit_m: -3\nfoo: 1"), "bad.yaml")
    assert companion(["check", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith(f"{bad}: ") for line in err) and "Traceback" not in "".join(err)
    broken = write(tmp_path, "link: [unclosed\n", "broken.yaml")
    assert companion(["check", str(broken)]) == 2
    assert "not valid YAML" in capsys.readouterr().err
    assert companion(["check", str(tmp_path / "absent.yaml")]) == 2


def test_point_in_polygon():
    sq = ((0, 0), (10, 0), (10, 10), (0, 10))
    assert point_in_polygon((5, 5), sq) and not point_in_polygon((11, 5), sq) and point_in_polygon((0, 5), sq)


def test_the_escape_is_on_by_default_and_a_mission_can_tune_or_turn_it_off(tmp_path, policy_file):
    from companion.escape import MISSION_DEFAULT

    assert load_mission(write(tmp_path, GOOD)).escape == MISSION_DEFAULT and MISSION_DEFAULT.enabled
    assert not load_mission(write(tmp_path, GOOD + "escape: off\n")).escape.enabled
    m = load_mission(write(tmp_path, GOOD + "escape: {stuck_s: 45, angle_deg: 60}\n"))
    assert (m.escape.stuck_s, m.escape.angle_deg, m.escape.escape_s) == (45.0, 60.0, MISSION_DEFAULT.escape_s)
    assert not load_mission(write(tmp_path, GOOD + "escape: {stuck_s: 0}\n")).escape.enabled
    bad = problems(tmp_path, GOOD + "escape: {stuck: 30, move_m: -1, angle_deg: 200}\n")
    assert any(p.startswith("escape.stuck: unknown field") for p in bad)
    assert any(p.startswith("escape.move_m: must be >= 0") for p in bad)
    assert any("angle_deg" in p for p in problems(tmp_path, GOOD + "escape: {angle_deg: 200}\n"))
    assert any(p.startswith("escape: expected a mapping") for p in problems(tmp_path, GOOD + "escape: 30\n"))


def _prior(tmp_path, name="prior.npz", **arrays):
    import numpy as np

    base = {"depth": np.full((50, 50), 1.5, np.float32), "resolution_m": np.float64(1.0), "origin_lat": np.float64(46.0), "origin_lon": np.float64(11.0)}
    base.update(arrays)
    np.savez(tmp_path / name, **{k: v for k, v in base.items() if v is not None})
    return tmp_path / name


def test_a_prior_map_the_run_could_not_use_is_refused_by_check_naming_what_is_wrong(tmp_path, policy_file, capsys):
    """Each of these passed `check` and then aborted the run (or flew to a target on land)."""
    import numpy as np

    garbled = tmp_path / "garbled.npz"
    garbled.write_bytes(b"\xab\x00not a zip archive at all")
    land = np.full((50, 50), 1.5, np.float32)
    land[18:23, 28:33] = np.nan
    land[20, 30] = -0.5  # the target's cell is land
    cases = {
        garbled: "not a readable .npz",
        _prior(tmp_path, "keys.npz", depth=None, bathymetry=np.zeros((3, 3))): "no depth",
        _prior(tmp_path, "res03.npz", resolution_m=np.float64(0.3)): "must divide the belief's cell",
        _prior(tmp_path, "resneg.npz", resolution_m=np.float64(-1.0)): "resolution_m must be one number > 0",
        _prior(tmp_path, "flat.npz", depth=np.zeros(5)): "2-D array",
        _prior(tmp_path, "elsewhere.npz", origin_lat=np.float64(46.001)): "from the mission's origin",
        _prior(tmp_path, "land.npz", depth=land): "target: (30.0, 20.0) m is on land in the prior map",
    }
    for path, expected in cases.items():
        text = GOOD + f"prior_map: {path.name}\n"
        found = problems(tmp_path, text)
        assert any(expected in p for p in found), (path.name, found)
        assert companion(["check", str(write(tmp_path, text))]) == 2
        err = capsys.readouterr().err
        assert expected.split(":")[0] in err and "Traceback" not in err
    ok = _prior(tmp_path, "ok.npz", resolution_m=np.float64(0.5), depth=np.full((100, 100), 1.4, np.float32))
    assert load_mission(write(tmp_path, GOOD + f"prior_map: {ok.name}\n")).prior_map == ok
    no_origin = _prior(tmp_path, "no_origin.npz", origin_lat=None, origin_lon=None)  # an imported survey may carry none
    assert load_mission(write(tmp_path, GOOD + f"prior_map: {no_origin.name}\n")).prior_map == no_origin


def test_a_log_dir_that_cannot_be_created_and_an_exponent_yaml_reads_as_text_are_named(tmp_path, policy_file):
    (tmp_path / "afile").write_text("x")
    found = problems(tmp_path, GOOD + "log_dir: afile/runs\n")
    assert any(p.startswith("log_dir: cannot be created") for p in found), found
    found = problems(tmp_path, GOOD.replace("depth_limit_m: 3.0", "depth_limit_m: 1e9"))
    assert any("depth_limit_m: expected a number, got '1e9'" in p and "write 1.0e+09" in p for p in found), found
    assert load_mission(write(tmp_path, GOOD + "log_dir: new/runs/here\n")).log_dir == tmp_path / "new" / "runs" / "here"
