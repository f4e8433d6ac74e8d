// Failsafes: each condition is a bit of ASV_FAILSAFE (protocol/asv.xml); any
// bit set holds the thrusters at neutral. Timeouts are parameters.
//
// The low byte holds the conditions live now. The high byte holds the ones
// latched while armed (bit << kFsLatchShift): a companion heartbeat, GNSS,
// echosounder, loop-stall or battery failsafe keeps the thrusters neutral
// after its cause has gone, until the companion arms again (an ARM command
// while armed is the explicit "resume", checked like an arming). Stale
// commands are not latched: fresh commands are what ends them.
//
// Command timeout 0.5 s (ArduPilot Rover's GUID_TIMEOUT is 3 s, PX4's offboard
// loss 1 s): at 1 m/s a boat coasts ~0.5 m before the thrusters stop, and at a
// 5 Hz sample rate two lost commands in a row are still tolerated.
#pragma once
#include <stdint.h>

namespace asv {

enum FailsafeBit : uint16_t {
  kFsNotArmed = 1,
  kFsHeartbeatLost = 2,
  kFsCommandStale = 4,
  kFsGnssLost = 8,
  kFsSbesSilent = 16,
  kFsLoopStall = 32,
  kFsBatteryLow = 64,
};

constexpr uint16_t kFsLatchShift = 8;
// The conditions that latch while armed.
constexpr uint16_t kFsLatching = kFsHeartbeatLost | kFsGnssLost | kFsSbesSilent | kFsLoopStall | kFsBatteryLow;
constexpr uint16_t kFsLastBit = kFsBatteryLow;

struct FailsafeConfig {
  uint32_t heartbeat_timeout_us = 1500000;
  uint32_t command_timeout_us = 500000;
  uint32_t gnss_timeout_us = 1000000;
  uint32_t sbes_timeout_us = 1000000;
  uint16_t loop_stall_ticks = 5;  // consecutive late control ticks (0: off)
};

class Failsafe {
 public:
  explicit Failsafe(const FailsafeConfig& cfg) : cfg_(&cfg) {}
  void on_heartbeat(uint64_t now_us) { heartbeat_us_ = now_us; }
  void on_command(uint64_t now_us) { command_us_ = now_us; }
  void on_fix(uint64_t now_us) { fix_us_ = now_us; }
  void on_depth(uint64_t now_us) { depth_us_ = now_us; }
  // Whether the control tick ran late (see Scheduler's lateness); consecutive late ticks are a stalled loop.
  void on_tick_late(bool late) { consecutive_late_ = late ? consecutive_late_ + 1 : 0; }
  uint64_t heartbeat_us() const { return heartbeat_us_; }
  // The flags that hold at now_us. A source never seen counts as lost.
  uint16_t evaluate(uint64_t now_us, bool armed) const;

 private:
  static bool stale(uint64_t last_us, uint64_t now_us, uint32_t timeout_us) { return last_us == 0 || now_us - last_us > timeout_us; }
  const FailsafeConfig* cfg_;
  uint64_t heartbeat_us_ = 0, command_us_ = 0, fix_us_ = 0, depth_us_ = 0;
  uint16_t consecutive_late_ = 0;
};

}  // namespace asv
