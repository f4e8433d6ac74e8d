#include "Vehicle.h"

#include <math.h>
#include <string.h>

namespace asv {

const ParamDef kParamDefs[kParamCount] = {
    {"LOOP_HZ", 1.0f, 50.0f, 5.0f},          // samples (and commands) per second
    {"PING_MS", 20.0f, 1000.0f, 100.0f},     // echosounder request interval
    {"SBES_PROTO", 0.0f, 1.0f, 0.0f},        // 0 Ping (BR), 1 NMEA DBT/DPT
    {"PWM_MIN", 900.0f, 1500.0f, 1100.0f},
    {"PWM_MAX", 1500.0f, 2100.0f, 1900.0f},
    {"PWM_NEUTRAL", 1400.0f, 1600.0f, 1500.0f},
    {"PWM_DEADBAND", 0.0f, 100.0f, 25.0f},
    {"STEER_GAIN", 0.0f, 3.0f, 1.0f},
    {"SLEW", 0.0f, 100.0f, 4.0f},            // thrust fraction per second, 0 = off
    {"FS_HB_MS", 100.0f, 10000.0f, 1500.0f},
    {"FS_CMD_MS", 100.0f, 5000.0f, 500.0f},
    {"FS_GNSS_MS", 200.0f, 10000.0f, 1000.0f},
    {"FS_SBES_MS", 200.0f, 10000.0f, 1000.0f},
    {"FS_STALL_N", 0.0f, 100.0f, 5.0f},      // consecutive overrun control ticks = stalled (0: off)
    {"COMPASS_OFS", -180.0f, 180.0f, 0.0f},  // declination (east +) + mounting yaw, degrees
    {"COMPASS_MS", 50.0f, 5000.0f, 500.0f},  // compass reading age limit
};

namespace {
constexpr uint16_t kForceArmMagic = 21196;  // MAVLink convention for param2 of ARM_DISARM

uint64_t hal_clock(void* ctx) { return static_cast<Hal*>(ctx)->now_us(); }
void run_io(void* v, uint64_t now) { static_cast<Vehicle*>(v)->io(now); }
void run_control(void* v, uint64_t now) { static_cast<Vehicle*>(v)->control_tick(now); }
void run_sbes(void* v, uint64_t now) { static_cast<Vehicle*>(v)->sbes_tick(now); }
void run_telemetry(void* v, uint64_t now) { static_cast<Vehicle*>(v)->telemetry_tick(now); }
void run_compass(void* v, uint64_t now) { static_cast<Vehicle*>(v)->compass_tick(now); }
void run_output(void* v, uint64_t now) { static_cast<Vehicle*>(v)->output_tick(now); }

const char* failsafe_name(uint16_t bit) {
  switch (bit) {
    case kFsNotArmed: return "not armed";
    case kFsHeartbeatLost: return "companion heartbeat lost";
    case kFsCommandStale: return "commands stale";
    case kFsGnssLost: return "GNSS fix lost";
    case kFsSbesSilent: return "echosounder silent";
    case kFsLoopStall: return "control loop stalled";
    default: return "unknown";
  }
}
}  // namespace

Vehicle::Vehicle(Hal& hal, ParamStore& store)
    : hal_(hal),
      params_(kParamDefs, kParamCount, &store),
      thrusters_(thrust_cfg_),
      fs_(fs_cfg_),
      link_(kSystemId, kComponentId),
      tasks_{{"io", 1000, 500, &run_io, this, 0, 0, 0, 0, false},
             {"control", 200000, 2000, &run_control, this, 0, 0, 0, 0, false},
             {"sbes", 100000, 200, &run_sbes, this, 0, 0, 0, 0, false},
             {"telemetry", 200000, 2000, &run_telemetry, this, 0, 0, 0, 0, false},
             {"compass", 100000, 500, &run_compass, this, 0, 0, 0, 0, false},
             {"output", kOutputPeriodUs, 500, &run_output, this, 0, 0, 0, 0, false}},
      scheduler_(tasks_, kTaskCount, &hal_clock, &hal) {}

void Vehicle::init() {
  params_.load();
  apply_params();
  hal_.set_pwm(static_cast<uint16_t>(thrust_cfg_.pwm_neutral_us), static_cast<uint16_t>(thrust_cfg_.pwm_neutral_us));
}

void Vehicle::apply_params() {
  const auto p = [this](ParamIndex i) { return params_.get(i); };
  thrust_cfg_.pwm_min_us = p(kParamPwmMin);
  thrust_cfg_.pwm_max_us = p(kParamPwmMax);
  thrust_cfg_.pwm_neutral_us = p(kParamPwmNeutral);
  thrust_cfg_.pwm_deadband_us = p(kParamPwmDeadband);
  thrust_cfg_.steering_gain = p(kParamSteerGain);
  thrust_cfg_.slew_per_s = p(kParamSlew);
  fs_cfg_.heartbeat_timeout_us = static_cast<uint32_t>(p(kParamFsHeartbeatMs) * 1000.0f);
  fs_cfg_.command_timeout_us = static_cast<uint32_t>(p(kParamFsCommandMs) * 1000.0f);
  fs_cfg_.gnss_timeout_us = static_cast<uint32_t>(p(kParamFsGnssMs) * 1000.0f);
  fs_cfg_.sbes_timeout_us = static_cast<uint32_t>(p(kParamFsSbesMs) * 1000.0f);
  fs_cfg_.loop_stall_overruns = static_cast<uint16_t>(p(kParamFsStallTicks));
  const uint32_t ping_us = static_cast<uint32_t>(p(kParamPingMs) * 1000.0f);
  sbes_schedule_.set_interval_us(ping_us);
  tasks_[1].period_us = static_cast<uint32_t>(1e6f / p(kParamLoopHz));
  tasks_[2].period_us = ping_us;
}

void Vehicle::poll() { scheduler_.poll(); }

void Vehicle::io(uint64_t now_us) {
  uint8_t buf[64];
  mavlink_message_t msg;
  // Bounded work per call: at most 8 chunks from each port.
  for (int k = 0; k < 8; ++k) {
    const size_t n = hal_.companion_read(buf, sizeof buf);
    for (size_t i = 0; i < n; ++i) {
      if (link_.feed(buf[i], &msg)) handle(msg, now_us);
    }
    if (n < sizeof buf) break;
  }
  for (int k = 0; k < 8; ++k) {
    const size_t n = hal_.gnss_read(buf, sizeof buf);
    for (size_t i = 0; i < n; ++i) {
      if (gnss_.feed(buf[i], now_us) && gnss_.fix().has_fix()) fs_.on_fix(now_us);
    }
    if (n < sizeof buf) break;
  }
  const bool nmea = params_.get(kParamSbesProtocol) >= 0.5f;
  for (int k = 0; k < 8; ++k) {
    const size_t n = hal_.sbes_read(buf, sizeof buf);
    for (size_t i = 0; i < n; ++i) {
      const bool got = nmea ? nmea_depth_.feed(buf[i], now_us) : ping_.feed(buf[i], now_us);
      if (got) {
        const uint64_t previous_us = depth_.time_us;
        depth_ = nmea ? nmea_depth_.reading() : ping_.reading();
        if (previous_us) depth_interval_us_ = static_cast<uint32_t>(depth_.time_us - previous_us);
        fs_.on_depth(now_us);
      }
    }
    if (n < sizeof buf) break;
  }
}

void Vehicle::compass_tick(uint64_t now_us) {
  uint8_t regs[CompassParser::kRegisterBytes];
  const size_t n = hal_.compass_read(regs, sizeof regs);
  if (n > 0) compass_.on_registers(regs, n, now_us, params_.get(kParamCompassOffset));
}

void Vehicle::sbes_tick(uint64_t now_us) {
  if (params_.get(kParamSbesProtocol) >= 0.5f) return;  // NMEA sounders stream on their own
  if (!sbes_schedule_.request_due(now_us)) return;
  uint8_t req[16];
  const size_t n = PingParser::build_request(PingParser::kDistanceSimple, req, sizeof req);
  hal_.sbes_write(req, n);
}

void Vehicle::drive(uint64_t now_us) {
  const uint16_t before = failsafe_;
  failsafe_ = fs_.evaluate(now_us, armed_);
  if (failsafe_ != before) report_failsafe_change(before, failsafe_);
  pwm_ = thrusters_.update(now_us, cmd_surge_, cmd_yaw_, failsafe_ == 0);
  if (test_motor_ != 0) {
    if (armed_ || now_us >= test_until_us_) {
      test_motor_ = 0;  // a motor test ends on time, and never outlives arming
    } else {
      const uint16_t neutral = static_cast<uint16_t>(thrust_cfg_.pwm_neutral_us);
      pwm_ = {test_motor_ == 1 ? test_pwm_us_ : neutral, test_motor_ == 2 ? test_pwm_us_ : neutral};
    }
  }
  hal_.set_pwm(pwm_.left_us, pwm_.right_us);
}

void Vehicle::output_tick(uint64_t now_us) {
  // Between control ticks only a slew under way, a failsafe or a motor test changes the pulses.
  if (thrusters_.settled() && test_motor_ == 0 && fs_.evaluate(now_us, armed_) == failsafe_) {
    thrusters_.hold(now_us);
    return;
  }
  drive(now_us);
}

void Vehicle::control_tick(uint64_t now_us) {
  fs_.on_tick_overrun(tasks_[1].last_overran);
  drive(now_us);

  seq_++;
  sample_time_[seq_ % kSampleHistory] = now_us;
  const bool fresh = sbes_schedule_.take_fresh(depth_, now_us);
  const GnssFix& fix = gnss_.fix();
  const CompassReading& compass = compass_.reading();
  const float heading = compass_.heading_deg(now_us, static_cast<uint32_t>(params_.get(kParamCompassMs) * 1000.0f));
  mavlink_message_t msg;
  mavlink_msg_asv_sample_pack_status(kSystemId, kComponentId, link_.tx_status(), &msg, now_us, depth_.time_us, fix.time_us, seq_, fix.lat_e7, fix.lon_e7,
                                     depth_.time_us ? depth_.depth_m : NAN, fix.speed_mps, fix.course_deg, fix.hdop, cmd_latency_us_, pwm_.left_us, pwm_.right_us,
                                     failsafe_, static_cast<uint16_t>(scheduler_.total_overruns()), depth_.confidence, fresh ? 1 : 0, fix.fix_type,
                                     fix.satellites, depth_interval_us_, heading, compass.time_us, isnan(heading) ? 0 : compass.calibration);
  send(msg);
  if (fresh) {
    mavlink_msg_distance_sensor_pack_status(kSystemId, kComponentId, link_.tx_status(), &msg, static_cast<uint32_t>(now_us / 1000), 20, 10000,
                                            static_cast<uint16_t>(depth_.depth_m * 100.0f + 0.5f), MAV_DISTANCE_SENSOR_ULTRASOUND, 0,
                                            MAV_SENSOR_ROTATION_PITCH_270, 0, 0.0f, 0.0f, nullptr, depth_.confidence);
    send(msg);
  }
}

void Vehicle::telemetry_tick(uint64_t now_us) {
  static_assert(sizeof(uint64_t) == 8, "");
  mavlink_message_t msg;
  const GnssFix& fix = gnss_.fix();
  const uint32_t boot_ms = static_cast<uint32_t>(now_us / 1000);
  const uint16_t cog_cdeg = static_cast<uint16_t>(fmodf(fix.course_deg, 360.0f) * 100.0f);
  mavlink_msg_global_position_int_pack_status(kSystemId, kComponentId, link_.tx_status(), &msg, boot_ms, fix.lat_e7, fix.lon_e7, 0, 0,
                                              static_cast<int16_t>(fix.speed_mps * cosf(fix.course_deg * 0.0174533f) * 100.0f),
                                              static_cast<int16_t>(fix.speed_mps * sinf(fix.course_deg * 0.0174533f) * 100.0f), 0, cog_cdeg);
  send(msg);
  if ((tasks_[3].runs % 5) != 0) return;  // the rest at 1 Hz
  const uint8_t state = (failsafe_ & ~(kFsNotArmed | kFsCommandStale)) ? MAV_STATE_CRITICAL : (armed_ ? MAV_STATE_ACTIVE : MAV_STATE_STANDBY);
  mavlink_msg_heartbeat_pack_status(kSystemId, kComponentId, link_.tx_status(), &msg, MAV_TYPE_SURFACE_BOAT, MAV_AUTOPILOT_GENERIC,
                                    armed_ ? MAV_MODE_FLAG_SAFETY_ARMED : 0, failsafe_, state);
  send(msg);
  mavlink_msg_sys_status_pack_status(kSystemId, kComponentId, link_.tx_status(), &msg, 0, 0, 0, 0, UINT16_MAX, -1, -1,
                                     static_cast<uint16_t>(link_.bad_crc() > UINT16_MAX ? UINT16_MAX : link_.bad_crc()),
                                     static_cast<uint16_t>(link_.rejected_unsigned() + link_.rejected_bad_signature()),
                                     static_cast<uint16_t>(scheduler_.total_overruns()), failsafe_, 0, 0, 0, 0, 0);
  send(msg);
  mavlink_msg_gps_raw_int_pack_status(kSystemId, kComponentId, link_.tx_status(), &msg, now_us, fix.fix_type, fix.lat_e7, fix.lon_e7, 0,
                                      static_cast<uint16_t>(fix.hdop * 100.0f), UINT16_MAX, static_cast<uint16_t>(fix.speed_mps * 100.0f), cog_cdeg,
                                      fix.satellites, 0, 0, 0, 0, 0, 0);
  send(msg);
}

void Vehicle::handle(const mavlink_message_t& msg, uint64_t now_us) {
  switch (msg.msgid) {
    case MAVLINK_MSG_ID_HEARTBEAT:
      if (msg.sysid != kSystemId) {
        companion_sysid_ = msg.sysid;
        fs_.on_heartbeat(now_us);
      }
      break;
    case MAVLINK_MSG_ID_ASV_COMMAND: {
      mavlink_asv_command_t c;
      mavlink_msg_asv_command_decode(&msg, &c);
      if (c.target_system != 0 && c.target_system != kSystemId) break;
      // Only commands answering one of the last samples count; later ones are stale.
      if (c.sample_seq > seq_ || seq_ - c.sample_seq >= kSampleHistory) break;
      cmd_latency_us_ = static_cast<uint32_t>(now_us - sample_time_[c.sample_seq % kSampleHistory]);
      cmd_surge_ = c.surge;
      cmd_yaw_ = c.yaw_rate;
      command_seq_ = c.sample_seq;
      fs_.on_command(now_us);
      drive(now_us);  // on arrival, not at the next control tick: the link delay is all the boat waits
      break;
    }
    case MAVLINK_MSG_ID_COMMAND_LONG:
      handle_command_long(msg);
      break;
    case MAVLINK_MSG_ID_PARAM_REQUEST_LIST:
      for (size_t i = 0; i < params_.size(); ++i) send_param(i);
      break;
    case MAVLINK_MSG_ID_PARAM_REQUEST_READ: {
      mavlink_param_request_read_t r;
      mavlink_msg_param_request_read_decode(&msg, &r);
      const int i = r.param_index >= 0 ? r.param_index : params_.find(r.param_id);
      if (i >= 0 && static_cast<size_t>(i) < params_.size()) send_param(static_cast<size_t>(i));
      break;
    }
    case MAVLINK_MSG_ID_PARAM_SET: {
      mavlink_param_set_t s;
      mavlink_msg_param_set_decode(&msg, &s);
      const int i = params_.find(s.param_id);
      if (i < 0) {
        send_statustext(MAV_SEVERITY_WARNING, "PARAM_SET: unknown parameter");
        break;
      }
      if (!params_.set(static_cast<size_t>(i), s.param_value)) send_statustext(MAV_SEVERITY_WARNING, "PARAM_SET: value out of range");
      apply_params();
      send_param(static_cast<size_t>(i));  // the value now in force, changed or not
      break;
    }
    default:
      break;
  }
}

void Vehicle::handle_command_long(const mavlink_message_t& msg) {
  mavlink_command_long_t c;
  mavlink_msg_command_long_decode(&msg, &c);
  if (c.target_system != kSystemId) return;
  uint8_t result = MAV_RESULT_UNSUPPORTED;
  if (c.command == MAV_CMD_COMPONENT_ARM_DISARM) {
    if (c.param1 > 0.5f) {
      const uint16_t blocking = fs_.evaluate(hal_.now_us(), true) & ~kFsCommandStale;
      if (blocking == 0 || static_cast<uint16_t>(c.param2) == kForceArmMagic) {
        armed_ = true;
        result = MAV_RESULT_ACCEPTED;
        send_statustext(MAV_SEVERITY_INFO, "Armed");
      } else {
        result = MAV_RESULT_DENIED;
        for (uint16_t bit = 1; bit <= kFsLoopStall; bit <<= 1) {
          if (blocking & bit) {
            char text[50] = "Arming denied: ";
            strncat(text, failsafe_name(bit), sizeof text - strlen(text) - 1);
            send_statustext(MAV_SEVERITY_WARNING, text);
          }
        }
      }
    } else {
      armed_ = false;
      cmd_surge_ = cmd_yaw_ = 0.0f;
      result = MAV_RESULT_ACCEPTED;
      send_statustext(MAV_SEVERITY_INFO, "Disarmed");
    }
  }
  if (c.command == MAV_CMD_DO_MOTOR_TEST) {
    // param1 motor (1 left, 2 right), param2 throttle type (0 percent, 1 PWM), param3 value, param4 seconds (<= 10).
    const int motor = static_cast<int>(c.param1);
    const float seconds = c.param4 > 10.0f ? 10.0f : c.param4;
    if (armed_ || (motor != 1 && motor != 2) || !(seconds > 0.0f) || !isfinite(c.param3)) {
      result = armed_ ? MAV_RESULT_TEMPORARILY_REJECTED : MAV_RESULT_DENIED;
      if (armed_) send_statustext(MAV_SEVERITY_WARNING, "Motor test refused: armed");
    } else {
      float pwm = c.param2 > 0.5f ? c.param3 : thrust_to_pwm(c.param3 / 100.0f, thrust_cfg_);
      pwm = pwm < thrust_cfg_.pwm_min_us ? thrust_cfg_.pwm_min_us : (pwm > thrust_cfg_.pwm_max_us ? thrust_cfg_.pwm_max_us : pwm);
      test_motor_ = static_cast<uint8_t>(motor);
      test_pwm_us_ = static_cast<uint16_t>(lroundf(pwm));
      test_until_us_ = hal_.now_us() + static_cast<uint64_t>(seconds * 1e6f);
      result = MAV_RESULT_ACCEPTED;
    }
  }
  mavlink_message_t ack;
  mavlink_msg_command_ack_pack_status(kSystemId, kComponentId, link_.tx_status(), &ack, c.command, result, 0, 0, msg.sysid, msg.compid);
  send(ack);
}

void Vehicle::send_param(size_t i) {
  mavlink_message_t msg;
  char id[17] = {};
  strncpy(id, params_.def(i).name, 16);
  mavlink_msg_param_value_pack_status(kSystemId, kComponentId, link_.tx_status(), &msg, id, params_.get(i), MAV_PARAM_TYPE_REAL32,
                                      static_cast<uint16_t>(params_.size()), static_cast<uint16_t>(i));
  send(msg);
}

void Vehicle::send_statustext(uint8_t severity, const char* text) {
  mavlink_message_t msg;
  char t[51] = {};
  strncpy(t, text, 50);
  mavlink_msg_statustext_pack_status(kSystemId, kComponentId, link_.tx_status(), &msg, severity, t, 0, 0);
  send(msg);
}

void Vehicle::report_failsafe_change(uint16_t before, uint16_t after) {
  for (uint16_t bit = kFsHeartbeatLost; bit <= kFsLoopStall; bit <<= 1) {  // "not armed" is not news
    if ((after & bit) && !(before & bit)) {
      char text[50] = "Failsafe: ";
      strncat(text, failsafe_name(bit), sizeof text - strlen(text) - 1);
      send_statustext(MAV_SEVERITY_CRITICAL, text);
    } else if (!(after & bit) && (before & bit)) {
      char text[50] = "Cleared: ";
      strncat(text, failsafe_name(bit), sizeof text - strlen(text) - 1);
      send_statustext(MAV_SEVERITY_INFO, text);
    }
  }
}

void Vehicle::send(const mavlink_message_t& msg) {
  uint8_t buf[MAVLINK_MAX_PACKET_LEN];
  const size_t n = Link::to_bytes(msg, buf);
  hal_.companion_write(buf, n);
}

}  // namespace asv
