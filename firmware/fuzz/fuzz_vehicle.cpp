// libFuzzer: the whole Vehicle fed arbitrary companion, GNSS and echosounder
// bytes (first byte picks how the input is split; compass register blocks come
// from the echosounder's share), time advancing; the PWM must stay inside its
// limits and the compass heading in [0, 360) whatever arrives.
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "Vehicle.h"

namespace {
struct FuzzHal : asv::Hal {
  const uint8_t* data[3] = {};
  size_t left[3] = {};
  uint64_t t = 1000;
  uint64_t now_us() override { return t; }
  size_t take(int k, uint8_t* buf, size_t cap) {
    size_t n = left[k] < cap ? left[k] : cap;
    n = n > 16 ? 16 : n;  // trickle, as a UART does
    memcpy(buf, data[k], n);
    data[k] += n;
    left[k] -= n;
    return n;
  }
  size_t companion_read(uint8_t* b, size_t c) override { return take(0, b, c); }
  void companion_write(const uint8_t*, size_t) override {}
  size_t gnss_read(uint8_t* b, size_t c) override { return take(1, b, c); }
  size_t sbes_read(uint8_t* b, size_t c) override { return take(2, b, c); }
  size_t compass_read(uint8_t* b, size_t c) override { return take(2, b, c < 7 ? c : 7); }
  void sbes_write(const uint8_t*, size_t) override {}
  void set_pwm(uint16_t l, uint16_t r) override {
    if (l < 900 || l > 2100 || r < 900 || r > 2100) __builtin_trap();
  }
};
struct NullStore : asv::ParamStore {
  bool load(const char*, float*) override { return false; }
  bool save(const char*, float) override { return true; }
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* d, size_t size) {
  if (size < 2) return 0;
  FuzzHal hal;
  NullStore store;
  asv::Vehicle v(hal, store);
  v.init();
  const size_t a = (d[0] * (size - 1)) / 255, b = a + (size - 1 - a) / 2;
  hal.data[0] = d + 1;
  hal.left[0] = a;
  hal.data[1] = d + 1 + a;
  hal.left[1] = b - a;
  hal.data[2] = d + 1 + b;
  hal.left[2] = size - 1 - b;
  for (int k = 0; k < 64 && (hal.left[0] || hal.left[1] || hal.left[2]); ++k) {
    hal.t += 7000;
    v.io(hal.t);
    v.sbes_tick(hal.t);
    v.control_tick(hal.t);
    v.telemetry_tick(hal.t);
    v.compass_tick(hal.t);
    const float h = v.compass().reading().heading_deg;
    if (!(h >= 0.0f && h < 360.0f)) __builtin_trap();
  }
  return 0;
}
