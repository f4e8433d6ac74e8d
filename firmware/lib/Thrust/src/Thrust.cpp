#include "Thrust.h"

#include <math.h>

namespace asv {

namespace {
float clamp1(float v) { return v > 1.0f ? 1.0f : (v < -1.0f ? -1.0f : v); }
float fmax2(float a, float b) { return a > b ? a : b; }
}  // namespace

void mix(float u, float w, const ThrustConfig& cfg, float* left, float* right) {
  if (!isfinite(u) || !isfinite(w)) {
    *left = 0.0f;
    *right = 0.0f;
    return;
  }
  const float t = clamp1(u);
  const float s = cfg.steering_gain * clamp1(w);
  float l = t - s;
  float r = t + s;
  const float scale = fmax2(1.0f, fmax2(fabsf(l), fabsf(r)));
  *left = l / scale;
  *right = r / scale;
}

float thrust_to_pwm(float fraction, const ThrustConfig& cfg) {
  if (!isfinite(fraction) || fraction == 0.0f) return cfg.pwm_neutral_us;
  const float f = clamp1(fraction);
  float pwm;
  if (f > 0.0f) {
    pwm = cfg.pwm_neutral_us + cfg.pwm_deadband_us + f * (cfg.pwm_max_us - cfg.pwm_neutral_us - cfg.pwm_deadband_us);
  } else {
    pwm = cfg.pwm_neutral_us - cfg.pwm_deadband_us + f * (cfg.pwm_neutral_us - cfg.pwm_deadband_us - cfg.pwm_min_us);
  }
  if (pwm > cfg.pwm_max_us) pwm = cfg.pwm_max_us;
  if (pwm < cfg.pwm_min_us) pwm = cfg.pwm_min_us;
  return pwm;
}

float Thrusters::slew(float current, float target, float dt_s) const {
  if (cfg_->slew_per_s <= 0.0f) return target;
  const float step = cfg_->slew_per_s * dt_s;
  if (target > current + step) return current + step;
  if (target < current - step) return current - step;
  return target;
}

PwmPair Thrusters::update(uint64_t now_us, float u, float w, bool drive) {
  const float dt_s = last_us_ == 0 || now_us <= last_us_ ? 0.0f : static_cast<float>(now_us - last_us_) * 1e-6f;
  last_us_ = now_us;
  if (!drive) {
    left_ = right_ = 0.0f;
    settled_ = true;
  } else {
    float l, r;
    mix(u, w, *cfg_, &l, &r);
    left_ = slew(left_, l, dt_s);
    right_ = slew(right_, r, dt_s);
    settled_ = left_ == l && right_ == r;
  }
  // Round half away from zero: the PWM peripheral takes whole microseconds.
  return PwmPair{static_cast<uint16_t>(lroundf(thrust_to_pwm(left_, *cfg_))), static_cast<uint16_t>(lroundf(thrust_to_pwm(right_, *cfg_)))};
}

}  // namespace asv
