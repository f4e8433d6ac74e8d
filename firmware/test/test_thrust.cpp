#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "Thrust.h"
#include "mini_json.h"

using asv::ThrustConfig;

static ThrustConfig config_from(const mini_json::Value& c) {
  ThrustConfig cfg;
  cfg.steering_gain = static_cast<float>(c["steering_gain"].as_number());
  cfg.pwm_neutral_us = static_cast<float>(c["pwm_neutral_us"].as_number());
  cfg.pwm_min_us = static_cast<float>(c["pwm_min_us"].as_number());
  cfg.pwm_max_us = static_cast<float>(c["pwm_max_us"].as_number());
  cfg.pwm_deadband_us = static_cast<float>(c["pwm_deadband_us"].as_number());
  return cfg;
}

TEST(Mixer, ReproducesEverySharedCaseOfTheSimulator) {
  const auto table = mini_json::load(std::string(ASV_ROOT) + "/protocol/vectors/mixer_cases.json");
  const ThrustConfig cfg = config_from(table["config"]);
  const double tol_f = table["tolerance"]["fraction"].as_number();
  const double tol_pwm = table["tolerance"]["pwm_us"].as_number();
  ASSERT_GT(table["cases"].array.size(), 80u);
  for (const auto& c : table["cases"].array) {
    float left, right;
    asv::mix(static_cast<float>(c["u"].as_number()), static_cast<float>(c["w"].as_number()), cfg, &left, &right);
    // float32 here, float64 in the simulator: allow float rounding on top of the table's tolerance
    EXPECT_NEAR(left, c["left"].as_number(), tol_f + 1e-6) << "u=" << c["u"].as_number() << " w=" << c["w"].as_number();
    EXPECT_NEAR(right, c["right"].as_number(), tol_f + 1e-6);
    EXPECT_NEAR(asv::thrust_to_pwm(left, cfg), c["pwm_left_us"].as_number(), tol_pwm);
    EXPECT_NEAR(asv::thrust_to_pwm(right, cfg), c["pwm_right_us"].as_number(), tol_pwm);
  }
}

TEST(Mixer, PwmStaysInsideLimitsForAnyInputIncludingNanAndInfinity) {
  ThrustConfig cfg;
  asv::Thrusters thr(cfg);
  std::mt19937 rng(1);
  std::normal_distribution<float> wide(0.0f, 5.0f);
  const float specials[] = {NAN, INFINITY, -INFINITY, 1e30f, -1e30f, 0.0f, -0.0f, std::numeric_limits<float>::denorm_min()};
  uint64_t t = 0;
  for (int i = 0; i < 200000; ++i) {
    float u = wide(rng), w = wide(rng);
    if (i % 7 == 0) u = specials[(i / 7) % 8];
    if (i % 11 == 0) w = specials[(i / 11) % 8];
    t += 20000;
    const auto pwm = thr.update(t, u, w, (i % 13) != 0);
    ASSERT_GE(pwm.left_us, 1100);
    ASSERT_LE(pwm.left_us, 1900);
    ASSERT_GE(pwm.right_us, 1100);
    ASSERT_LE(pwm.right_us, 1900);
    ASSERT_TRUE(std::isfinite(thr.left()) && std::isfinite(thr.right()));
  }
}

TEST(Thrusters, NotDrivingIsNeutralAtOnce) {
  ThrustConfig cfg;
  asv::Thrusters thr(cfg);
  for (uint64_t t = 20000; t < 2000000; t += 20000) thr.update(t, 1.0f, 0.0f, true);
  const auto on = thr.update(2000000, 1.0f, 0.0f, true);
  EXPECT_EQ(on.left_us, 1900);
  const auto off = thr.update(2020000, 1.0f, 0.0f, false);
  EXPECT_EQ(off.left_us, 1500);
  EXPECT_EQ(off.right_us, 1500);
}

TEST(Thrusters, SlewRateLimitsHowFastThrustRises) {
  ThrustConfig cfg;
  cfg.slew_per_s = 2.0f;  // full thrust after 0.5 s
  asv::Thrusters thr(cfg);
  thr.update(1000000, 0.0f, 0.0f, true);
  thr.update(1100000, 1.0f, 0.0f, true);
  EXPECT_NEAR(thr.left(), 0.2f, 1e-5);
  for (uint64_t t = 1200000; t <= 1600000; t += 100000) thr.update(t, 1.0f, 0.0f, true);
  EXPECT_FLOAT_EQ(thr.left(), 1.0f);
}
