"""The heading the pilot uses: the compass when it is usable, else the GNSS course estimate."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from companion.belief import BeliefConfig
from companion.pilot import COMPASS_MAX_AGE_S, MOVING_MPS, Pilot, usable_compass
from companion.policy import OnnxPolicy


def sample(t_us=10_000_000, heading=87.5, heading_time_us=9_950_000, calibration=3):
    return SimpleNamespace(time_us=t_us, heading_deg=heading, heading_time_us=heading_time_us, heading_calibration=calibration)


def test_usable_compass_needs_a_fresh_finite_calibrated_reading_and_a_mission_that_wants_it():
    assert usable_compass(sample()) == 87.5
    assert usable_compass(sample(), "compass") == 87.5
    assert usable_compass(sample(), "gnss") is None
    assert usable_compass(sample(heading=float("nan"))) is None
    assert usable_compass(sample(calibration=0)) is None  # magnetometer not calibrated
    assert usable_compass(sample(heading_time_us=0)) is None  # a firmware without a compass (or without the fields)
    assert usable_compass(sample(heading_time_us=10_000_000 - int(COMPASS_MAX_AGE_S * 1e6) - 1)) is None
    assert usable_compass(sample(heading_time_us=10_000_001)) is None  # from the future: not this boot's
    assert usable_compass(SimpleNamespace(time_us=1)) is None  # an old dialect's sample has no compass fields


def test_pilot_takes_the_compass_heading_then_dead_reckons_from_it_when_it_goes(policy_file):
    p = Pilot(OnnxPolicy(policy_file), BeliefConfig(), (50.0, 50.0), 3.0, (40.0, 40.0))
    step = p.step(0, (10.0, 10.0), 0.0, 0.0, None, compass_deg=30.0)  # bow 30 degrees east of north, at rest
    assert step.heading_source == "compass"
    assert step.heading_rad == pytest.approx(math.radians(60.0))  # map frame: 0 = east, counter-clockwise
    assert p.heading_known
    p.commit(np.array([0.0, 0.0]))
    step = p.step(200_000, (10.0, 10.0), 0.0, 0.0, None, compass_deg=None)  # compass gone, boat at rest, no yaw command
    assert step.heading_source == "dead-reckoned"
    assert step.heading_rad == pytest.approx(math.radians(60.0))  # the last compass heading, not "unknown"
    step = p.step(400_000, (10.0, 10.2), MOVING_MPS + 0.3, 0.0, None, compass_deg=None)  # moving north
    assert step.heading_source == "gnss" and step.heading_rad == pytest.approx(math.pi / 2)
    step = p.step(600_000, (10.0, 10.4), 0.5, 0.0, None, compass_deg=350.0)
    assert step.heading_source == "compass" and step.heading_rad == pytest.approx(math.radians(100.0))
