// The boat's firmware logic: sensors -> one ASV_SAMPLE per control tick,
// ASV_COMMAND -> mixer -> PWM as soon as it arrives, then towards it at the
// slew limit on a 50 Hz output task (the ESC frame rate); failsafes evaluated
// at every output change, arming, parameters, and the standard messages a GCS
// needs. All time comes in as now_us.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "Compass.h"
#include "Failsafe.h"
#include "Gnss.h"
#include "Hal.h"
#include "Link.h"
#include "Params.h"
#include "Sbes.h"
#include "Scheduler.h"
#include "Thrust.h"

namespace asv {

enum ParamIndex : uint8_t {
  kParamLoopHz,
  kParamPingMs,
  kParamSbesProtocol,  // 0: Ping (BR), 1: NMEA depth
  kParamPwmMin,
  kParamPwmMax,
  kParamPwmNeutral,
  kParamPwmDeadband,
  kParamSteerGain,
  kParamSlew,
  kParamFsHeartbeatMs,
  kParamFsCommandMs,
  kParamFsGnssMs,
  kParamFsSbesMs,
  kParamFsStallTicks,  // consecutive overrun ticks that count as a stalled loop (0: off)
  kParamCompassOffset,  // degrees added to the compass heading: declination + mounting yaw
  kParamCompassMs,      // a compass reading older than this is no heading (NaN)
  kParamCount
};

extern const ParamDef kParamDefs[kParamCount];

class Vehicle {
 public:
  static constexpr uint8_t kSystemId = 1;
  static constexpr uint8_t kComponentId = 1;  // MAV_COMP_ID_AUTOPILOT1
  static constexpr size_t kSampleHistory = 16;
  static constexpr uint32_t kOutputPeriodUs = 20000;  // 50 Hz, one ESC frame
  static constexpr size_t kTaskCount = 6;

  Vehicle(Hal& hal, ParamStore& store);
  // Load parameters and apply them; call once at boot.
  void init();
  // Run whatever is due (the scheduler's table); call as often as possible.
  void poll();

  // The task bodies (public for tests that drive time directly).
  void io(uint64_t now_us);
  void control_tick(uint64_t now_us);
  void sbes_tick(uint64_t now_us);
  void telemetry_tick(uint64_t now_us);
  void compass_tick(uint64_t now_us);
  void output_tick(uint64_t now_us);

  bool armed() const { return armed_; }
  uint16_t failsafe() const { return failsafe_; }
  uint32_t sample_seq() const { return seq_; }
  // The sample the last accepted ASV_COMMAND answered (0: none yet).
  uint32_t command_seq() const { return command_seq_; }
  const Scheduler& scheduler() const { return scheduler_; }
  const Link& link() const { return link_; }
  const Params& params() const { return params_; }
  const CompassParser& compass() const { return compass_; }
  void set_signing_key(const uint8_t key[32], uint64_t timestamp) { link_.set_signing_key(key, timestamp); }

 private:
  void apply_params();
  // Failsafes now, then the thrusters towards the command (or neutral) and out to the ESCs.
  void drive(uint64_t now_us);
  void handle(const mavlink_message_t& msg, uint64_t now_us);
  void handle_command_long(const mavlink_message_t& msg);
  void send_param(size_t i);
  void send_statustext(uint8_t severity, const char* text);
  void send(const mavlink_message_t& msg);
  void report_failsafe_change(uint16_t before, uint16_t after);

  Hal& hal_;
  Params params_;
  ThrustConfig thrust_cfg_;
  FailsafeConfig fs_cfg_;
  Thrusters thrusters_;
  Failsafe fs_;
  GnssParser gnss_;
  PingParser ping_;
  NmeaDepthParser nmea_depth_;
  CompassParser compass_;
  SbesSchedule sbes_schedule_;
  Link link_;
  Task tasks_[kTaskCount];
  Scheduler scheduler_;

  bool armed_ = false;
  uint16_t failsafe_ = kFsNotArmed;
  uint32_t seq_ = 0;
  uint64_t sample_time_[kSampleHistory] = {};  // by seq % kSampleHistory
  float cmd_surge_ = 0.0f, cmd_yaw_ = 0.0f;
  uint32_t cmd_latency_us_ = 0;
  uint32_t command_seq_ = 0;
  DepthReading depth_;
  uint32_t depth_interval_us_ = 0;
  PwmPair pwm_{1500, 1500};
  uint8_t companion_sysid_ = 0;
  // MAV_CMD_DO_MOTOR_TEST (disarmed only): which motor (1 left, 2 right), its pulse, until when.
  uint8_t test_motor_ = 0;
  uint16_t test_pwm_us_ = 1500;
  uint64_t test_until_us_ = 0;
};

}  // namespace asv
