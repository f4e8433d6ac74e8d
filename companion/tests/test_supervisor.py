"""Each stop reason of the supervisor, on hand-made samples."""

from types import SimpleNamespace

import numpy as np

from companion.mission import Mission, Timeouts
from companion.supervisor import Supervisor


def mission(**kw):
    base = dict(
        path=None, link=None, frame=None, target_xy=(40.0, 40.0), depth_limit_m=3.0, shallow_limit_m=0.3, goal_radius_m=1.0, area_m=(50.0, 50.0),
        geofence_xy=((0, 0), (50, 0), (50, 50), (0, 50)), prior_map=None, policy=None, belief=None, timeouts=Timeouts(), on_link_loss="stop",
        log_dir=None, signing_key=None, gcs_forward=None,
    )
    base.update(kw)
    return Mission(**base)


def sample(t_s, seq=100, depth=1.5, fresh=1, fix=3, failsafe=0, depth_time_s=None):
    """depth_time_s: the firmware's time of its last reading (None: none yet, 0 on the wire)."""
    depth_us = 0 if depth_time_s is None else int(depth_time_s * 1e6)
    return SimpleNamespace(time_us=int(t_s * 1e6), seq=seq, depth_m=depth, depth_fresh=fresh, fix_type=fix, failsafe=failsafe, depth_time_us=depth_us)


def run(sup, samples, xy=(10.0, 10.0), obs=None):
    for s in samples:
        stop = sup.check_sample(s, xy, obs if obs is not None else np.zeros(4))
        if stop:
            return stop
    return None


def test_normal_samples_do_not_stop_even_when_the_firmware_booted_long_ago():
    sup = Supervisor(mission())
    assert run(sup, [sample(1000 + 0.2 * k, seq=5000 + k, fresh=k % 2) for k in range(20)]) is None


def test_depth_limits_stop_on_a_fresh_reading_only():
    assert "beyond the limit" in Supervisor(mission()).check_sample(sample(1, depth=3.2), (10, 10), np.zeros(4)).reason
    assert "too shallow" in Supervisor(mission()).check_sample(sample(1, depth=0.2), (10, 10), np.zeros(4)).reason
    assert Supervisor(mission()).check_sample(sample(1, depth=3.2, fresh=0), (10, 10), np.zeros(4)) is None


def test_silence_of_either_sensor_beyond_its_timeout_stops():
    s = run(Supervisor(mission()), [sample(10 + 0.2 * k, fresh=0) for k in range(8)])
    assert s.reason == "echosounder silent"
    s = run(Supervisor(mission()), [sample(10 + 0.2 * k, fix=3 if k < 2 else 0) for k in range(10)])
    assert s.reason == "GNSS fix lost"


def test_echosounder_silence_is_the_firmwares_reading_age_not_the_samples_the_link_lost():
    # Samples 10.0-10.4 s, then a link drop: the companion sees the next sample at 12.6 s.
    seen = [sample(10 + 0.2 * k, depth_time_s=10 + 0.2 * k - 0.1) for k in range(3)]
    # The firmware kept hearing the sounder: the reading at 12.5 s is not fresh in this sample
    # (it went out in one the companion missed), but it is 0.1 s old.
    sup = Supervisor(mission())
    assert run(sup, [*seen, sample(12.6, fresh=0, depth_time_s=12.5)]) is None
    # The sounder went quiet during the drop: its last reading is 2.2 s old.
    sup = Supervisor(mission())
    assert run(sup, [*seen, sample(12.6, fresh=0, depth_time_s=10.3)]).reason == "echosounder silent"
    # A firmware that rebooted (its clock restarted) is judged by its new clock.
    sup = Supervisor(mission())
    assert run(sup, [*seen, sample(0.6, fresh=0, depth_time_s=0.5)]) is None


def test_target_geofence_nonfinite_and_firmware_failsafe():
    assert Supervisor(mission()).check_sample(sample(1), (40.5, 39.6), np.zeros(4)).outcome == "success"
    assert "geofence" in Supervisor(mission()).check_sample(sample(1), (51.0, 10.0), np.zeros(4)).reason
    assert Supervisor(mission()).check_sample(sample(1), (10, 10), np.array([0.0, np.nan])).reason == "non-finite observation"
    assert "GNSS fix lost" in Supervisor(mission()).check_sample(sample(1, failsafe=8), (10, 10), np.zeros(4)).reason
    assert Supervisor(mission()).check_sample(sample(1, failsafe=4), (10, 10), np.zeros(4)) is None  # stale commands recover by commanding


def test_compass_lost_stops_only_a_mission_that_requires_the_compass():
    samples = [sample(10 + 0.2 * k) for k in range(10)]
    headings = [90.0 if k < 2 else None for k in range(10)]  # gone after 0.4 s

    def run_compass(sup):
        for s, h in zip(samples, headings):
            stop = sup.check_sample(s, (10.0, 10.0), np.zeros(4), h)
            if stop:
                return stop, s.time_us
        return None, None

    stop, t_us = run_compass(Supervisor(mission(heading_source="compass")))
    assert stop.reason == "compass lost (heading_source: compass)"
    assert 1.0 < (t_us - samples[1].time_us) * 1e-6 <= 1.0 + 0.2  # timeouts.compass_s after the last heading, within a sample
    assert run_compass(Supervisor(mission(heading_source="auto")))[0] is None  # auto falls back to the GNSS course
    assert run_compass(Supervisor(mission(heading_source="gnss")))[0] is None
