// Benchmark of one control period of the real Vehicle with realistic traffic:
// per tick a GGA + RMC from the GNSS, one Ping distance reading, one companion
// ASV_COMMAND and a heartbeat every 5th tick; two compass reads (10 Hz); the
// 50 Hz output frames between control ticks.
//
//   bench_tick [ticks]                  prints heap allocations after init, sizeof(Vehicle)
//   valgrind --tool=callgrind bench_tick --callgrind N     for N = 1000 and 2000:
//       (instructions(2000) - instructions(1000)) / 1000 = instructions per tick
//   (under valgrind the allocator is valgrind's, so the allocation count is skipped)
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <new>

#include "Vehicle.h"

// Count every heap allocation the program makes (malloc family via the
// linker's --wrap, C++ new via the replaceable operators).
static unsigned long g_allocs = 0;
extern "C" {
void* __real_malloc(size_t);
void* __real_calloc(size_t, size_t);
void* __real_realloc(void*, size_t);
void* __wrap_malloc(size_t n) {
  g_allocs++;
  return __real_malloc(n);
}
void* __wrap_calloc(size_t a, size_t b) {
  g_allocs++;
  return __real_calloc(a, b);
}
void* __wrap_realloc(void* p, size_t n) {
  g_allocs++;
  return __real_realloc(p, n);
}
}
void* operator new(size_t n) {
  g_allocs++;
  void* p = __real_malloc(n);
  if (!p) throw std::bad_alloc();
  return p;
}
// new takes its memory from malloc, so free is the matching release (GCC cannot see through --wrap).
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { free(p); }
void operator delete(void* p, size_t) noexcept { free(p); }

namespace {

struct FixedBuffers : asv::Hal {
  uint64_t t = 1000000;
  uint8_t to_fw[512], gnss[256], sbes[64];
  size_t to_fw_len = 0, gnss_len = 0, sbes_len = 0;
  volatile uint8_t sink = 0;
  uint64_t now_us() override { return t; }
  static size_t take(uint8_t* src, size_t* len, uint8_t* buf, size_t cap) {
    const size_t n = *len < cap ? *len : cap;
    memcpy(buf, src, n);
    memmove(src, src + n, *len - n);
    *len -= n;
    return n;
  }
  size_t companion_read(uint8_t* b, size_t c) override { return take(to_fw, &to_fw_len, b, c); }
  void companion_write(const uint8_t* b, size_t n) override { sink ^= n ? b[n - 1] : 0; }
  size_t gnss_read(uint8_t* b, size_t c) override { return take(gnss, &gnss_len, b, c); }
  size_t sbes_read(uint8_t* b, size_t c) override { return take(sbes, &sbes_len, b, c); }
  void sbes_write(const uint8_t* b, size_t n) override { sink ^= n ? b[0] : 0; }
  void set_pwm(uint16_t l, uint16_t r) override { sink ^= static_cast<uint8_t>(l + r); }
  size_t compass_read(uint8_t* regs, size_t cap) override {
    const uint8_t block[7] = {0x5a, 0x05, 0x10, 0x00, 0xf0, 0xff, 0xff};  // 85.625 deg, roll 1, pitch -1, fully calibrated
    if (cap < sizeof block) return 0;
    memcpy(regs, block, sizeof block);
    return sizeof block;
  }
};

struct NoStore : asv::ParamStore {
  bool load(const char*, float*) override { return false; }
  bool save(const char*, float) override { return true; }
};

const char kGga[] = "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n";
const char kRmc[] = "$GNRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*74\r\n";
const uint8_t kPing[] = {0x42, 0x52, 0x05, 0x00, 0xbb, 0x04, 0x00, 0x00, 0xa6, 0x09, 0x00, 0x00, 0x5d, 0x64, 0x02};

uint8_t g_cmd[64];
size_t g_cmd_len = 0;
uint8_t g_hb[64];
size_t g_hb_len = 0;

void queue_traffic(FixedBuffers& hal, asv::Link& companion, uint32_t seq, bool heartbeat) {
  memcpy(hal.gnss, kGga, sizeof kGga - 1);
  memcpy(hal.gnss + sizeof kGga - 1, kRmc, sizeof kRmc - 1);
  hal.gnss_len = sizeof kGga - 1 + sizeof kRmc - 1;
  memcpy(hal.sbes, kPing, sizeof kPing);
  hal.sbes_len = sizeof kPing;
  mavlink_message_t m;
  mavlink_msg_asv_command_pack_status(255, 191, companion.tx_status(), &m, seq, 0.5f, 0.1f, 1, 1);
  g_cmd_len = asv::Link::to_bytes(m, g_cmd);
  memcpy(hal.to_fw, g_cmd, g_cmd_len);
  hal.to_fw_len = g_cmd_len;
  if (heartbeat) {
    mavlink_msg_heartbeat_pack_status(255, 191, companion.tx_status(), &m, MAV_TYPE_ONBOARD_CONTROLLER, MAV_AUTOPILOT_INVALID, 0, 0, MAV_STATE_ACTIVE);
    g_hb_len = asv::Link::to_bytes(m, g_hb);
    memcpy(hal.to_fw + hal.to_fw_len, g_hb, g_hb_len);
    hal.to_fw_len += g_hb_len;
  }
}

}  // namespace

// One control period's work: parse what arrived, ping the sounder, run the
// control tick (failsafes, mixer, PWM, ASV_SAMPLE), the telemetry, two
// compass reads and the ten 50 Hz output frames (failsafes, slew, PWM).
extern "C" __attribute__((noinline)) void one_tick(asv::Vehicle& v, uint64_t now) {
  v.io(now);
  v.sbes_tick(now);
  v.control_tick(now);
  v.telemetry_tick(now);
  v.compass_tick(now);
  v.compass_tick(now + 100000);
  for (uint64_t k = 1; k < 200000 / asv::Vehicle::kOutputPeriodUs; ++k) v.output_tick(now + k * asv::Vehicle::kOutputPeriodUs);
}

int main(int argc, char** argv) {
  const bool under_callgrind = argc > 1 && strcmp(argv[1], "--callgrind") == 0;
  const int ticks = argc > 1 + under_callgrind ? atoi(argv[1 + under_callgrind]) : 1000;
  if (!under_callgrind) {  // the counter must see allocations, or "0 after init" would mean nothing
    void* volatile probe = malloc(16);  // volatile: an unused malloc/free pair is otherwise elided
    void* volatile probe2 = ::operator new(16);
    const bool counting = g_allocs == 2;
    free(probe);
    ::operator delete(probe2);
    if (!counting) {
      fprintf(stderr, "allocation counter is not wired (saw %lu of 2)\n", g_allocs);
      return 1;
    }
  }
  FixedBuffers hal;
  NoStore store;
  asv::Vehicle v(hal, store);
  asv::Link companion(255, 191);
  v.init();
  // Arm, so the mixer and PWM path run as on the water.
  mavlink_message_t m;
  queue_traffic(hal, companion, 0, true);
  v.io(hal.t);
  mavlink_msg_command_long_pack_status(255, 191, companion.tx_status(), &m, 1, 1, MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0);
  hal.to_fw_len = asv::Link::to_bytes(m, hal.to_fw);
  v.io(hal.t);
  const unsigned long allocs_at_init = g_allocs;
  for (int i = 0; i < ticks; ++i) {
    hal.t += 200000;
    queue_traffic(hal, companion, v.sample_seq(), i % 5 == 0);
    one_tick(v, hal.t);
  }
  printf("ticks %d\narmed %d\nfailsafe 0x%x\nsizeof_vehicle_bytes %zu\n", ticks, v.armed() ? 1 : 0, v.failsafe(), sizeof(asv::Vehicle));
  if (!under_callgrind) printf("heap_allocations_after_init %lu\n", g_allocs - allocs_at_init);
  return 0;
}
