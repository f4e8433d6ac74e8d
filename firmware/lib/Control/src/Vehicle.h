// The boat's firmware logic: sensors -> one ASV_SAMPLE per control tick,
// ASV_COMMAND -> mixer -> PWM as soon as it arrives, then towards it at the
// slew limit on a 50 Hz output task (the ESC frame rate); failsafes evaluated
// at every output change, arming, parameters, and the standard messages a GCS
// needs. All time comes in as now_us.
//
// Safety rules (docs/firmware.md "Safety rules" lists them with their tests):
// failsafes latch while armed (Failsafe.h); commands must answer a sample no
// older than FS_CMD_MS, once, and after the arming; arming needs the
// companion's system id, a zero command, GNSS quality and rate, and the
// battery; parameters are checked together and the safety ones are refused
// while armed; parameters reach flash only while disarmed; an output guard
// outside the loop forces neutral if the loop stops (OutputGuard.h).
#pragma once
#include <stddef.h>
#include <math.h>
#include <stdint.h>

#include "Compass.h"
#include "Failsafe.h"
#include "Gnss.h"
#include "GnssSetup.h"
#include "Hal.h"
#include "Link.h"
#include "OutputGuard.h"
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
  kParamFsDisarmMs,     // armed without a companion heartbeat this long: disarm (0: never)
  kParamCompanionSysid,  // the only system id that may arm, command, test motors, set parameters or signing
  kParamArmGpsSats,     // arming needs at least this many satellites
  kParamArmGpsHdop,     // ... and an HDOP no larger than this
  kParamBattArmV,       // arming needs the battery above this (0: no check)
  kParamBattFsV,        // armed below this: the battery failsafe (0: off)
  kParamSbesNoBottom,   // a sounder that has lost the bottom: 0 report it and keep going, 1 failsafe after FS_SBES_MS
  kParamSbesSoundSpeed,  // m/s, sent to a Ping sounder (fresh water ~1480 at 20 C, ~1450 at 10 C)
  kParamCount
};

extern const ParamDef kParamDefs[kParamCount];

// The firmware's version, sent in the boot STATUSTEXT.
constexpr const char* kFirmwareVersion = "0.4.0";

// Why parameter values cannot be in force together (nullptr: they can). The
// text fits a STATUSTEXT after "PARAM_SET refused: ".
const char* param_conflict(const float* values);

class Vehicle {
 public:
  static constexpr uint8_t kSystemId = 1;
  static constexpr uint8_t kComponentId = 1;  // MAV_COMP_ID_AUTOPILOT1
  static constexpr size_t kSampleHistory = 16;
  static constexpr uint32_t kOutputPeriodUs = 20000;  // 50 Hz, one ESC frame
  static constexpr size_t kTaskCount = 7;
  static constexpr uint32_t kStoreRetryUs = 5000000;  // after a refused flash write
  static constexpr uint32_t kTimingEveryUs = 5000000;  // task timings to the companion

  Vehicle(Hal& hal, ParamStore& store);
  // Load parameters and apply them; call once at boot. `reset_reason`: the
  // board's word for why it booted (sent with the version); `store_ok`: false
  // if the parameter storage could not be mounted (reported; defaults in use).
  void init(const char* reset_reason = "power on", bool store_ok = true);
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
  // Live conditions in the low byte, latched ones in the high byte (Failsafe.h).
  uint16_t failsafe() const { return failsafe_; }
  uint16_t latched() const { return latched_; }
  // ASV_COMMANDs refused: too old, repeated, before the arming, or from another system.
  uint32_t commands_refused() const { return commands_refused_; }
  // The guard the board's timer checks (OutputGuard.h).
  OutputGuard& guard() { return guard_; }
  float battery_v() const { return battery_v_; }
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
  static void run_store(void* self, uint64_t now_us);
  void persist_tick(uint64_t now_us);
  // live | latched << 8 at now_us, without changing the latch.
  uint16_t failsafe_now(uint64_t now_us) const;
  // Checks an arming (or a resume) must pass; reasons go out as STATUSTEXTs. True: none failed.
  bool arming_checks(uint64_t now_us, uint8_t sysid, bool force);
  void disarm(const char* why);
  bool disarm_due(uint64_t now_us) const;
  void send_boot_report();
  bool from_companion(const mavlink_message_t& msg) const;
  void handle_setup_signing(const mavlink_message_t& msg);
  void track_gnss_health(uint64_t now_us);
  // Failsafes now, then the thrusters towards the command (or neutral) and out to the ESCs.
  void drive(uint64_t now_us);
  void handle(const mavlink_message_t& msg, uint64_t now_us);
  void handle_command_long(const mavlink_message_t& msg);
  void send_param(size_t i);
  void send_statustext(uint8_t severity, const char* text);
  void send(const mavlink_message_t& msg);
  void report_failsafe_change(uint16_t before, uint16_t after);

  Hal& hal_;
  ParamStore* store_;
  Params params_;
  ThrustConfig thrust_cfg_;
  FailsafeConfig fs_cfg_;
  Thrusters thrusters_;
  Failsafe fs_;
  GnssParser gnss_;
  GnssSetup gnss_setup_;
  PingParser ping_;
  NmeaDepthParser nmea_depth_;
  CompassParser compass_;
  SbesSchedule sbes_schedule_;
  Link link_;
  OutputGuard guard_;
  Task tasks_[kTaskCount];
  Scheduler scheduler_;

  bool armed_ = false;
  uint16_t failsafe_ = kFsNotArmed;
  uint16_t latched_ = 0;  // kFsLatching bits latched while armed
  uint32_t arm_seq_ = 0;  // the last sample before the arming: commands must answer a later one
  uint32_t commands_refused_ = 0;
  uint64_t last_command_us_ = 0;  // arrival of the last accepted command
  float battery_v_ = NAN;
  const char* reset_reason_ = "power on";
  bool store_ok_ = true;
  bool boot_reported_ = false;  // the boot text went out after the companion's first heartbeat
  uint64_t store_retry_us_ = 0;
  uint64_t next_timing_us_ = 0;
  bool store_failed_ = false;
  bool sound_speed_sent_ = false;
  // GNSS health: fix intervals and bytes vs sentences over 2 s windows.
  uint64_t last_fix_us_ = 0;
  uint32_t fix_interval_us_ = 0;  // the longest of the last few intervals
  uint32_t gnss_bytes_ = 0;
  uint32_t gnss_window_bytes_ = 0;
  uint32_t gnss_window_sentences_ = 0;
  uint64_t gnss_window_us_ = 0;
  uint8_t gnss_state_ = 0;  // 0 unknown, 1 NMEA, 2 bytes but no NMEA, 3 silent

  uint32_t seq_ = 0;
  uint64_t sample_time_[kSampleHistory] = {};  // by seq % kSampleHistory
  float cmd_surge_ = 0.0f, cmd_yaw_ = 0.0f;
  uint32_t cmd_latency_us_ = 0;
  uint32_t command_seq_ = 0;
  DepthReading depth_;
  uint32_t depth_interval_us_ = 0;
  PwmPair pwm_{1500, 1500};
  // MAV_CMD_DO_MOTOR_TEST (disarmed only): which motor (1 left, 2 right), its pulse, until when.
  uint8_t test_motor_ = 0;
  uint16_t test_pwm_us_ = 1500;
  uint64_t test_until_us_ = 0;
};

}  // namespace asv
