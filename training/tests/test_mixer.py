import numpy as np

from training.sim.mixer import CASES_PATH, MixerConfig, load_cases, make_cases, mix, parse_number, thrust_to_pwm


def test_shared_case_table_is_current():
    assert load_cases() == make_cases(), f"{CASES_PATH} is stale: run `python -m training mixer-cases`"


def test_mixer_reproduces_every_shared_case():
    table = load_cases()
    cfg = MixerConfig(**table["config"])
    tol = table["tolerance"]
    for c in table["cases"]:
        left, right = mix(parse_number(c["u"]), parse_number(c["w"]), cfg)
        assert abs(left - c["left"]) <= tol["fraction"] and abs(right - c["right"]) <= tol["fraction"], c
        assert abs(thrust_to_pwm(left, cfg) - c["pwm_left_us"]) <= tol["pwm_us"], c
        assert abs(thrust_to_pwm(right, cfg) - c["pwm_right_us"]) <= tol["pwm_us"], c


def test_turning_and_saturation_keep_the_curvature():
    left, right = mix(1.0, 0.5)
    assert right == 1.0 and abs(left - 1 / 3) < 1e-12  # (0.5, 1.5) scaled by 1.5
    left, right = mix(0.0, 1.0)
    assert (left, right) == (-1.0, 1.0)


def test_pwm_stays_inside_limits_for_any_input_including_non_finite():
    rng = np.random.default_rng(0)
    cfg = MixerConfig()
    u = np.concatenate([rng.normal(0, 5, 100_000), [np.nan, np.inf, -np.inf, 1e308, -1e308]])
    w = np.concatenate([rng.normal(0, 5, 100_000), [0.0, np.nan, 1.0, np.inf, -np.inf]])
    left, right = mix(u, w, cfg)
    for f in (left, right):
        pwm = thrust_to_pwm(f, cfg)
        assert np.isfinite(pwm).all()
        assert (pwm >= cfg.pwm_min_us).all() and (pwm <= cfg.pwm_max_us).all()
    bad = ~(np.isfinite(u) & np.isfinite(w))
    assert (thrust_to_pwm(left[bad], cfg) == cfg.pwm_neutral_us).all()


def test_deadband_jumps_past_the_escs_dead_zone():
    cfg = MixerConfig()
    assert thrust_to_pwm(0.0, cfg) == 1500
    assert thrust_to_pwm(1e-6, cfg) > 1500 + cfg.pwm_deadband_us - 1e-3
    assert thrust_to_pwm(-1e-6, cfg) < 1500 - cfg.pwm_deadband_us + 1e-3


def test_esc_reading_inverts_the_pwm_mapping():
    from training.sim.mixer import pwm_to_thrust

    f = np.linspace(-1, 1, 201)
    np.testing.assert_allclose(pwm_to_thrust(thrust_to_pwm(f)), f, atol=1e-12)
    assert pwm_to_thrust(1510.0) == 0.0 and pwm_to_thrust(2500.0) == 1.0 and pwm_to_thrust(800.0) == -1.0
