// Differential-thrust mixer and ESC output: the same math as the simulator's
// training/training/mixer.py, checked against protocol/vectors/mixer_cases.json.
#pragma once
#include <stdint.h>

namespace asv {

struct ThrustConfig {
  float steering_gain = 1.0f;   // left = u - g w, right = u + g w
  float pwm_neutral_us = 1500.0f;
  float pwm_min_us = 1100.0f;
  float pwm_max_us = 1900.0f;
  float pwm_deadband_us = 25.0f;  // non-zero thrust starts past the ESC's dead zone
  float slew_per_s = 4.0f;        // max change of a thrust fraction per second (0: no limit)
};

// Thrust fractions (left, right) in [-1, 1]; both scaled back together when one
// exceeds 1 (keeps the turn's curvature). Non-finite input -> both neutral.
void mix(float u, float w, const ThrustConfig& cfg, float* left, float* right);
// Fraction in [-1, 1] -> pulse width, always inside [pwm_min_us, pwm_max_us]; non-finite -> neutral.
float thrust_to_pwm(float fraction, const ThrustConfig& cfg);

struct PwmPair {
  uint16_t left_us;
  uint16_t right_us;
};

// Applies the slew limit between ticks and neutral when not allowed to drive.
class Thrusters {
 public:
  explicit Thrusters(const ThrustConfig& cfg) : cfg_(&cfg) {}
  // `drive`: armed and no failsafe. Otherwise the output is neutral at once.
  PwmPair update(uint64_t now_us, float u, float w, bool drive);
  // The last update reached what it was asked for: until the inputs change, another gives the same pulses.
  bool settled() const { return settled_; }
  // Time passes with nothing to move (the slew of the next change counts from here).
  void hold(uint64_t now_us) { last_us_ = now_us; }
  float left() const { return left_; }
  float right() const { return right_; }

 private:
  float slew(float current, float target, float dt_s) const;
  const ThrustConfig* cfg_;
  float left_ = 0.0f;
  float right_ = 0.0f;
  uint64_t last_us_ = 0;
  bool settled_ = false;
};

}  // namespace asv
