// A linkable image of the core for an Xtensa MCU, to prove it compiles and to
// measure what it costs in flash and RAM. The HAL here is inert (no board):
// the numbers are the core's own, the ESP32 HAL and Arduino are extra.
#include "Vehicle.h"

namespace {
struct InertHal : asv::Hal {
  uint64_t t = 0;
  uint64_t now_us() override { return t += 1000; }
  size_t companion_read(uint8_t*, size_t) override { return 0; }
  void companion_write(const uint8_t* b, size_t n) override { sink ^= n ? b[0] : 0; }
  size_t gnss_read(uint8_t*, size_t) override { return 0; }
  size_t sbes_read(uint8_t*, size_t) override { return 0; }
  void sbes_write(const uint8_t* b, size_t n) override { sink ^= n ? b[0] : 0; }
  void set_pwm(uint16_t l, uint16_t r) override { sink ^= static_cast<uint8_t>(l ^ r); }
  volatile uint8_t sink = 0;
};
struct NoStore : asv::ParamStore {
  bool load(const char*, float*) override { return false; }
  bool save(const char*, float) override { return true; }
};
InertHal hal;
NoStore store;
asv::Vehicle vehicle(hal, store);
}  // namespace

// No C++ runtime on this target: the core never allocates, so these only
// satisfy references from virtual destructors and must never run.
void operator delete(void*) noexcept { __builtin_trap(); }
void operator delete(void*, unsigned int) noexcept { __builtin_trap(); }
extern "C" void __cxa_pure_virtual() { __builtin_trap(); }

int main() {
  vehicle.init();
  for (;;) vehicle.poll();
}
