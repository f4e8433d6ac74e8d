#include "Vehicle.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

namespace asv {

const ParamDef kParamDefs[kParamCount] = {
    // name, min, max, default, may change while armed
    {"LOOP_HZ", 1.0f, 50.0f, 5.0f, false},          // samples (and commands) per second
    {"PING_MS", 20.0f, 1000.0f, 100.0f, false},     // echosounder request interval
    {"SBES_PROTO", 0.0f, 1.0f, 0.0f, false},        // 0 Ping (BR), 1 NMEA DBT/DPT
    {"PWM_MIN", 900.0f, 1500.0f, 1100.0f, false},
    {"PWM_MAX", 1500.0f, 2100.0f, 1900.0f, false},
    {"PWM_NEUTRAL", 1400.0f, 1600.0f, 1500.0f, false},
    {"PWM_DEADBAND", 0.0f, 100.0f, 25.0f, false},
    {"STEER_GAIN", 0.0f, 3.0f, 1.0f, true},
    {"SLEW", 0.0f, 100.0f, 4.0f, false},            // thrust fraction per second, 0 = off
    {"FS_HB_MS", 100.0f, 10000.0f, 1500.0f, false},
    {"FS_CMD_MS", 100.0f, 5000.0f, 500.0f, false},
    {"FS_GNSS_MS", 200.0f, 10000.0f, 1000.0f, false},
    {"FS_SBES_MS", 200.0f, 10000.0f, 1000.0f, false},
    {"FS_STALL_N", 0.0f, 100.0f, 5.0f, false},      // consecutive late control ticks = stalled (0: off)
    {"COMPASS_OFS", -180.0f, 180.0f, 0.0f, true},   // declination (east +) + mounting yaw, degrees
    {"COMPASS_MS", 50.0f, 5000.0f, 500.0f, false},  // compass reading age limit
    {"FS_DISARM_MS", 0.0f, 600000.0f, 10000.0f, false},  // heartbeat lost this long while armed: disarm (0: never)
    {"COMP_SYSID", 1.0f, 255.0f, 255.0f, false},    // the companion's MAVLink system id
    {"ARM_GPS_SATS", 0.0f, 50.0f, 6.0f, false},
    {"ARM_GPS_HDOP", 0.5f, 99.99f, 2.5f, false},
    {"BATT_ARM_V", 0.0f, 60.0f, 0.0f, false},       // 0: no battery check at arming
    {"BATT_FS_V", 0.0f, 60.0f, 0.0f, false},        // 0: no battery failsafe
    {"SBES_NOBOT", 0.0f, 1.0f, 1.0f, false},        // lost bottom: 0 keep going, 1 failsafe after FS_SBES_MS
    {"SBES_SOS", 1300.0f, 1700.0f, 1480.0f, false}, // speed of sound for a Ping sounder, m/s
};

const char* param_conflict(const float* v) {
  const float neutral = v[kParamPwmNeutral], band = v[kParamPwmDeadband];
  if (!(v[kParamPwmMin] < neutral - band)) return "PWM_MIN >= NEUTRAL-DEADBAND";
  if (!(neutral + band < v[kParamPwmMax])) return "PWM_MAX <= NEUTRAL+DEADBAND";
  // Commands come once per sample: the timeout must outlast two sample periods or the boat pulses.
  if (v[kParamFsCommandMs] < 2000.0f / v[kParamLoopHz]) return "FS_CMD_MS < 2 periods (LOOP_HZ)";
  if (v[kParamSbesProtocol] < 0.5f && v[kParamFsSbesMs] < 2.0f * v[kParamPingMs]) return "FS_SBES_MS < 2 x PING_MS";
  if (v[kParamFsDisarmMs] > 0.0f && v[kParamFsDisarmMs] < v[kParamFsHeartbeatMs]) return "FS_DISARM_MS < FS_HB_MS";
  if (v[kParamBattFsV] > 0.0f && v[kParamBattArmV] > 0.0f && v[kParamBattArmV] <= v[kParamBattFsV]) return "BATT_ARM_V <= BATT_FS_V";
  return nullptr;
}

namespace {
constexpr uint16_t kForceArmMagic = 21196;  // MAVLink convention for param2 of ARM_DISARM
constexpr uint32_t kGnssWindowUs = 2000000;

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
    case kFsBatteryLow: return "battery low";
    default: return "unknown";
  }
}

// Telemetry fields from floats that may be anything a sensor said: NaN -> 0, clamped into the type.
template <typename T>
T clamp_to(float x, float lo, float hi) {
  if (!(x == x)) return static_cast<T>(0);
  return static_cast<T>(x < lo ? lo : (x > hi ? hi : x));
}
uint16_t to_u16(float x) { return clamp_to<uint16_t>(x, 0.0f, 65535.0f); }
int16_t to_i16(float x) { return clamp_to<int16_t>(x, -32767.0f, 32767.0f); }

void append(char* text, size_t cap, const char* more) {
  const size_t n = strlen(text);
  if (n + 1 >= cap) return;
  size_t m = strlen(more);
  if (m > cap - 1 - n) m = cap - 1 - n;
  memcpy(text + n, more, m);
  text[n + m] = '\0';
}
}  // namespace

Vehicle::Vehicle(Hal& hal, ParamStore& store)
    : hal_(hal),
      store_(&store),
      params_(kParamDefs, kParamCount, &store),
      thrusters_(thrust_cfg_),
      fs_(fs_cfg_),
      link_(kSystemId, kComponentId),
      tasks_{{"io", 1000, 500, &run_io, this, 0, 0, 0, 0, false, 0, false},
             {"control", 200000, 2000, &run_control, this, 0, 0, 0, 0, false, 0, false},
             {"sbes", 100000, 200, &run_sbes, this, 0, 0, 0, 0, false, 0, false},
             {"telemetry", 200000, 2000, &run_telemetry, this, 0, 0, 0, 0, false, 0, false},
             {"compass", 100000, 500, &run_compass, this, 0, 0, 0, 0, false, 0, false},
             {"output", kOutputPeriodUs, 500, &run_output, this, 0, 0, 0, 0, false, 0, false},
             // Parameters to flash while disarmed; a write stalls the chip, so its budget is not a limit.
             {"store", 100000, 100000, &Vehicle::run_store, this, 0, 0, 0, 0, false, 0, false}},
      scheduler_(tasks_, kTaskCount, &hal_clock, &hal) {}

void Vehicle::run_store(void* v, uint64_t now) { static_cast<Vehicle*>(v)->persist_tick(now); }

void Vehicle::init(const char* reset_reason, bool store_ok) {
  reset_reason_ = reset_reason ? reset_reason : "unknown";
  store_ok_ = store_ok;
  params_.load();
  const char* conflict = param_conflict(params_.values());
  if (conflict) params_.reset_to_defaults();  // a stored set that cannot be in force together
  apply_params();
  guard_.set_neutral_us(static_cast<uint16_t>(thrust_cfg_.pwm_neutral_us));
  hal_.set_pwm(static_cast<uint16_t>(thrust_cfg_.pwm_neutral_us), static_cast<uint16_t>(thrust_cfg_.pwm_neutral_us));
  uint8_t key[32];
  uint64_t ts = 0;
  if (store_ok_ && store_->load_key(key, &ts)) link_.set_signing_key(key, ts);
  send_boot_report();
  if (conflict) {
    char text[51] = "Params reset: ";
    append(text, sizeof text, conflict);
    send_statustext(MAV_SEVERITY_WARNING, text);
  }
}

void Vehicle::send_boot_report() {
  char text[51] = "ASV firmware ";
  append(text, sizeof text, kFirmwareVersion);
  append(text, sizeof text, ", reset: ");
  append(text, sizeof text, reset_reason_);
  send_statustext(MAV_SEVERITY_NOTICE, text);
  if (!store_ok_) send_statustext(MAV_SEVERITY_ERROR, "Params: storage not mounted; defaults in force");
  if (link_.signing()) send_statustext(MAV_SEVERITY_INFO, "Signing on");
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
  fs_cfg_.loop_stall_ticks = static_cast<uint16_t>(p(kParamFsStallTicks));
  const uint32_t ping_us = static_cast<uint32_t>(p(kParamPingMs) * 1000.0f);
  const uint32_t control_us = static_cast<uint32_t>(1e6f / p(kParamLoopHz));
  sbes_schedule_.set_interval_us(ping_us);
  // A Ping reading is new for one ping interval; an NMEA sounder streams at its own rate,
  // so a reading it sent since the last sample is new for one control period.
  sbes_schedule_.set_max_age_us(p(kParamSbesProtocol) >= 0.5f ? control_us : ping_us);
  tasks_[1].period_us = control_us;
  tasks_[2].period_us = ping_us;
  guard_.set_neutral_us(static_cast<uint16_t>(thrust_cfg_.pwm_neutral_us));
  sound_speed_sent_ = false;
}

void Vehicle::poll() {
  const uint64_t now = hal_.now_us();
  guard_.loop_ran(now);
  uint32_t silent_us = 0;
  if (guard_.take_trip(&silent_us)) {
    // The board forced neutral while this loop was gone: whatever it was doing is not to be trusted.
    latched_ |= kFsLoopStall;
    char text[51];
    snprintf(text, sizeof text, "Output guard: loop silent %lu ms", static_cast<unsigned long>(silent_us / 1000));
    send_statustext(MAV_SEVERITY_CRITICAL, text);
    disarm("Disarmed: output guard");
  }
  scheduler_.poll();
}

bool Vehicle::from_companion(const mavlink_message_t& msg) const { return msg.sysid == static_cast<uint8_t>(params_.get(kParamCompanionSysid)); }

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
    gnss_bytes_ += static_cast<uint32_t>(n);
    for (size_t i = 0; i < n; ++i) {
      if (gnss_.feed(buf[i], now_us) && gnss_.fix().has_fix() && gnss_.fix().time_us == now_us) {
        fs_.on_fix(now_us);
        if (last_fix_us_ != 0 && now_us > last_fix_us_) {
          const uint32_t interval = static_cast<uint32_t>(now_us - last_fix_us_ > UINT32_MAX ? UINT32_MAX : now_us - last_fix_us_);
          // One epoch can bring GGA and RMC a few ms apart: only gaps count as the interval.
          if (interval > 20000) fix_interval_us_ = interval > fix_interval_us_ ? interval : (fix_interval_us_ * 3 + interval) / 4;
        }
        last_fix_us_ = now_us;
      }
    }
    if (n < sizeof buf) break;
  }
  const bool nmea = params_.get(kParamSbesProtocol) >= 0.5f;
  const bool stop_without_bottom = params_.get(kParamSbesNoBottom) >= 0.5f;
  for (int k = 0; k < 8; ++k) {
    const size_t n = hal_.sbes_read(buf, sizeof buf);
    for (size_t i = 0; i < n; ++i) {
      const bool got = nmea ? nmea_depth_.feed(buf[i], now_us) : ping_.feed(buf[i], now_us);
      if (got) {
        const uint64_t previous_us = depth_.time_us;
        depth_ = nmea ? nmea_depth_.reading() : ping_.reading();
        if (previous_us) depth_interval_us_ = static_cast<uint32_t>(depth_.time_us - previous_us);
        // One rule for every sounder: a reading without a bottom shows the sounder is alive;
        // whether it keeps the boat going is SBES_NOBOT's choice.
        if (depth_.bottom || !stop_without_bottom) fs_.on_depth(now_us);
      }
    }
    if (n < sizeof buf) break;
  }
  track_gnss_health(now_us);
}

void Vehicle::track_gnss_health(uint64_t now_us) {
  if (gnss_window_us_ == 0) gnss_window_us_ = now_us;
  if (now_us - gnss_window_us_ < kGnssWindowUs) return;
  const uint32_t bytes = gnss_bytes_ - gnss_window_bytes_;
  const uint32_t sentences = gnss_.sentence().sentences() - gnss_window_sentences_;
  gnss_window_bytes_ = gnss_bytes_;
  gnss_window_sentences_ = gnss_.sentence().sentences();
  gnss_window_us_ = now_us;
  const uint8_t state = sentences > 0 ? 1 : (bytes > 0 ? 2 : 3);
  const GnssSetup::Action act = gnss_setup_.on_window(state == 1, fix_interval_us_, armed_, hal_.gnss_can_set_baud());
  uint8_t frame[32];
  if (act.send_port_config) hal_.gnss_write(frame, GnssSetup::build_cfg_prt(GnssSetup::kTargetBaud, frame, sizeof frame));
  if (act.set_baud) hal_.gnss_set_baud(act.set_baud);
  if (act.send_rate) hal_.gnss_write(frame, GnssSetup::build_cfg_rate(200, frame, sizeof frame));
  if (act.set_baud) fix_interval_us_ = 0;  // measured afresh at the new rate
  if (act.note) send_statustext(MAV_SEVERITY_INFO, act.note);
  if (state != gnss_state_) {
    if (state == 2) send_statustext(MAV_SEVERITY_WARNING, "GNSS: bytes but no NMEA (baud rate? 115200 needed)");
    if (state == 3) send_statustext(MAV_SEVERITY_WARNING, "GNSS: no bytes from the receiver (wiring?)");
    if (state == 1 && gnss_state_ != 0) send_statustext(MAV_SEVERITY_INFO, "GNSS: NMEA received");
    gnss_state_ = state;
  }
}

void Vehicle::compass_tick(uint64_t now_us) {
  uint8_t regs[CompassParser::kRegisterBytes];
  const size_t n = hal_.compass_read(regs, sizeof regs);
  if (n > 0) compass_.on_registers(regs, n, now_us, params_.get(kParamCompassOffset));
  if (const char* note = hal_.take_note()) send_statustext(MAV_SEVERITY_INFO, note);
}

void Vehicle::sbes_tick(uint64_t now_us) {
  if (params_.get(kParamSbesProtocol) >= 0.5f) return;  // NMEA sounders stream on their own
  if (!sbes_schedule_.request_due(now_us)) return;
  uint8_t req[16];
  if (!sound_speed_sent_) {  // after boot and after a parameter change; the sounder keeps it
    const size_t n = PingParser::build_set_speed_of_sound(static_cast<uint32_t>(params_.get(kParamSbesSoundSpeed) * 1000.0f + 0.5f), req, sizeof req);
    hal_.sbes_write(req, n);
    sound_speed_sent_ = true;
  }
  const size_t n = PingParser::build_request(PingParser::kDistance, req, sizeof req);
  hal_.sbes_write(req, n);
}

uint16_t Vehicle::failsafe_now(uint64_t now_us) const {
  uint16_t live = fs_.evaluate(now_us, armed_);
  const float batt_fs = params_.get(kParamBattFsV);
  if (batt_fs > 0.0f && !(battery_v_ >= batt_fs)) live |= kFsBatteryLow;  // below, or not sensed at all
  const uint16_t latched = armed_ ? static_cast<uint16_t>(latched_ | (live & kFsLatching)) : 0;
  return static_cast<uint16_t>(live | (latched << kFsLatchShift));
}

void Vehicle::disarm(const char* why) {
  const bool was = armed_;
  armed_ = false;
  latched_ = 0;
  cmd_surge_ = cmd_yaw_ = 0.0f;
  test_motor_ = 0;
  if (was && why) send_statustext(MAV_SEVERITY_WARNING, why);
  if (was && link_.signing()) store_->save_key(link_.signing_key(), link_.signing_timestamp());  // keep the timestamp rising
}

bool Vehicle::disarm_due(uint64_t now_us) const {
  if (!armed_ || params_.get(kParamFsDisarmMs) <= 0.0f) return false;
  const uint64_t hb = fs_.heartbeat_us();
  return hb == 0 || now_us - hb > static_cast<uint64_t>(params_.get(kParamFsDisarmMs) * 1000.0f);
}

void Vehicle::drive(uint64_t now_us) {
  if (disarm_due(now_us)) disarm("Disarmed: companion heartbeat lost (FS_DISARM_MS)");
  const uint16_t before = failsafe_;
  failsafe_ = failsafe_now(now_us);
  latched_ = static_cast<uint16_t>(failsafe_ >> kFsLatchShift);
  if (failsafe_ != before) report_failsafe_change(before, failsafe_);
  if (test_motor_ != 0 && (failsafe_ & kFsHeartbeatLost)) test_motor_ = 0;  // a motor test ends with the link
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
  if (thrusters_.settled() && test_motor_ == 0 && failsafe_now(now_us) == failsafe_ && !disarm_due(now_us)) {
    thrusters_.hold(now_us);
    return;
  }
  drive(now_us);
}

void Vehicle::persist_tick(uint64_t now_us) {
  if (armed_ || !params_.dirty() || now_us < store_retry_us_) return;
  const int r = params_.persist_one();
  if (r <= -2) {
    store_retry_us_ = now_us + kStoreRetryUs;
    if (!store_failed_) {
      char text[51] = "Params: not saved (storage): ";
      append(text, sizeof text, params_.def(static_cast<size_t>(-2 - r)).name);
      send_statustext(MAV_SEVERITY_ERROR, text);
    }
    store_failed_ = true;
  } else if (r >= 0 && store_failed_) {
    store_failed_ = false;
    send_statustext(MAV_SEVERITY_INFO, "Params: saved again");
  }
}

void Vehicle::control_tick(uint64_t now_us) {
  fs_.on_tick_late(tasks_[1].last_late);
  drive(now_us);

  seq_++;
  sample_time_[seq_ % kSampleHistory] = now_us;
  const bool fresh = sbes_schedule_.take_fresh(depth_, now_us);
  const GnssFix& fix = gnss_.fix();
  const CompassReading& compass = compass_.reading();
  const float heading = compass_.heading_deg(now_us, static_cast<uint32_t>(params_.get(kParamCompassMs) * 1000.0f));
  const float depth_m = depth_.time_us && depth_.bottom ? depth_.depth_m : NAN;
  const uint32_t overruns = scheduler_.total_overruns();
  mavlink_message_t msg;
  mavlink_msg_asv_sample_pack_status(kSystemId, kComponentId, link_.tx_status(), &msg, now_us, depth_.time_us, fix.time_us, seq_, fix.lat_e7, fix.lon_e7, depth_m,
                                     fix.speed_mps, fix.course_deg, fix.hdop, cmd_latency_us_, pwm_.left_us, pwm_.right_us, failsafe_,
                                     static_cast<uint16_t>(overruns > UINT16_MAX ? UINT16_MAX : overruns), depth_.confidence,
                                     fresh ? 1 : 0, fix.fix_type, fix.satellites, depth_interval_us_, heading, compass.time_us, isnan(heading) ? 0 : compass.calibration);
  send(msg);
  if (fresh && depth_.bottom) {
    mavlink_msg_distance_sensor_pack_status(kSystemId, kComponentId, link_.tx_status(), &msg, static_cast<uint32_t>(now_us / 1000), 20, 10000,
                                            to_u16(depth_.depth_m * 100.0f + 0.5f), MAV_DISTANCE_SENSOR_ULTRASOUND, 0, MAV_SENSOR_ROTATION_PITCH_270, 0, 0.0f,
                                            0.0f, nullptr, depth_.confidence);
    send(msg);
  }
}

void Vehicle::telemetry_tick(uint64_t now_us) {
  const float v = hal_.battery_v();
  battery_v_ = !(v == v) ? NAN : (battery_v_ == battery_v_ ? battery_v_ + 0.3f * (v - battery_v_) : v);  // ~0.7 s low-pass at 5 Hz
  mavlink_message_t msg;
  const GnssFix& fix = gnss_.fix();
  const uint32_t boot_ms = static_cast<uint32_t>(now_us / 1000);
  float course = fmodf(fix.course_deg, 360.0f);
  if (course < 0.0f) course += 360.0f;
  const uint16_t cog_cdeg = to_u16(course * 100.0f);
  mavlink_msg_global_position_int_pack_status(kSystemId, kComponentId, link_.tx_status(), &msg, boot_ms, fix.lat_e7, fix.lon_e7, 0, 0,
                                              to_i16(fix.speed_mps * cosf(fix.course_deg * 0.0174533f) * 100.0f),
                                              to_i16(fix.speed_mps * sinf(fix.course_deg * 0.0174533f) * 100.0f), 0, cog_cdeg);
  send(msg);
  if ((tasks_[3].runs % 5) != 0) return;  // the rest at 1 Hz
  const uint8_t state = (failsafe_ & ~(kFsNotArmed | kFsCommandStale)) ? MAV_STATE_CRITICAL : (armed_ ? MAV_STATE_ACTIVE : MAV_STATE_STANDBY);
  mavlink_msg_heartbeat_pack_status(kSystemId, kComponentId, link_.tx_status(), &msg, MAV_TYPE_SURFACE_BOAT, MAV_AUTOPILOT_GENERIC,
                                    armed_ ? MAV_MODE_FLAG_SAFETY_ARMED : 0, failsafe_, state);
  send(msg);
  const uint16_t battery_mv = battery_v_ == battery_v_ ? to_u16(battery_v_ * 1000.0f) : UINT16_MAX;
  mavlink_msg_sys_status_pack_status(kSystemId, kComponentId, link_.tx_status(), &msg, 0, 0, 0, 0, battery_mv, -1, -1,
                                     static_cast<uint16_t>(link_.bad_crc() > UINT16_MAX ? UINT16_MAX : link_.bad_crc()),
                                     static_cast<uint16_t>(link_.rejected_unsigned() + link_.rejected_bad_signature()),
                                     static_cast<uint16_t>(scheduler_.total_overruns() > UINT16_MAX ? UINT16_MAX : scheduler_.total_overruns()), failsafe_,
                                     static_cast<uint16_t>(commands_refused_ > UINT16_MAX ? UINT16_MAX : commands_refused_),
                                     static_cast<uint16_t>(hal_.link_tx_dropped() > UINT16_MAX ? UINT16_MAX : hal_.link_tx_dropped()), 0, 0, 0);
  send(msg);
  mavlink_msg_gps_raw_int_pack_status(kSystemId, kComponentId, link_.tx_status(), &msg, now_us, fix.fix_type, fix.lat_e7, fix.lon_e7, 0, to_u16(fix.hdop * 100.0f),
                                      UINT16_MAX, to_u16(fix.speed_mps * 100.0f), cog_cdeg, fix.satellites, 0, 0, 0, 0, 0, 0);
  send(msg);
  if (now_us < next_timing_us_) return;  // every 5 s: the tasks' longest runs and the control tick's latest start, measured on the board
  next_timing_us_ = now_us + kTimingEveryUs;
  static const char* const kTimingNames[kTaskCount] = {"t_io", "t_control", "t_sbes", "t_telem", "t_compass", "t_output", "t_store"};
  for (size_t i = 0; i <= kTaskCount; ++i) {
    const bool late = i == kTaskCount;
    const uint32_t us = late ? tasks_[1].max_lateness_us : tasks_[i].max_duration_us;
    char name[10] = {};  // MAVLink copies all 10 bytes: never hand it a shorter literal
    memcpy(name, late ? "late_ctl" : kTimingNames[i], strnlen(late ? "late_ctl" : kTimingNames[i], sizeof name));
    mavlink_msg_named_value_int_pack_status(kSystemId, kComponentId, link_.tx_status(), &msg, boot_ms, name, static_cast<int32_t>(us > INT32_MAX ? INT32_MAX : us));
    send(msg);
  }
}

void Vehicle::handle(const mavlink_message_t& msg, uint64_t now_us) {
  switch (msg.msgid) {
    case MAVLINK_MSG_ID_HEARTBEAT:
      if (from_companion(msg)) {
        fs_.on_heartbeat(now_us);
        if (!boot_reported_) {  // the companion may have started after the boot text went out
          boot_reported_ = true;
          send_boot_report();
        }
      }
      break;
    case MAVLINK_MSG_ID_ASV_COMMAND: {
      mavlink_asv_command_t c;
      mavlink_msg_asv_command_decode(&msg, &c);
      if (c.target_system != 0 && c.target_system != kSystemId) break;
      const bool known = c.sample_seq <= seq_ && seq_ - c.sample_seq < kSampleHistory && c.sample_seq > 0;
      const bool stop = c.surge == 0.0f && c.yaw_rate == 0.0f;
      if (stop && from_companion(msg)) {  // a stop is always obeyed; it does not count as a fresh command
        cmd_surge_ = cmd_yaw_ = 0.0f;
        drive(now_us);
        break;
      }
      const uint64_t age = known ? now_us - sample_time_[c.sample_seq % kSampleHistory] : UINT64_MAX;
      // Refused: another sender, a sample this firmware did not send (lately), one older than the
      // command timeout, one already answered, or one from before the arming.
      if (!from_companion(msg) || !known || age > fs_cfg_.command_timeout_us || c.sample_seq <= command_seq_ || (armed_ && c.sample_seq <= arm_seq_)) {
        commands_refused_++;
        break;
      }
      cmd_latency_us_ = static_cast<uint32_t>(age);
      cmd_surge_ = c.surge;
      cmd_yaw_ = c.yaw_rate;
      command_seq_ = c.sample_seq;
      last_command_us_ = now_us;
      fs_.on_command(now_us);
      drive(now_us);  // on arrival, not at the next control tick: the link delay is all the boat waits
      break;
    }
    case MAVLINK_MSG_ID_COMMAND_LONG:
      handle_command_long(msg);
      break;
    case MAVLINK_MSG_ID_SETUP_SIGNING:
      handle_setup_signing(msg);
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
      if (s.target_system != kSystemId) break;
      const int i = params_.find(s.param_id);
      if (i < 0) {
        send_statustext(MAV_SEVERITY_WARNING, "PARAM_SET: unknown parameter");
        break;
      }
      const size_t k = static_cast<size_t>(i);
      float candidate[Params::kMax];
      memcpy(candidate, params_.values(), sizeof(float) * params_.size());
      candidate[k] = s.param_value;
      const char* conflict = nullptr;
      if (!from_companion(msg)) {
        send_statustext(MAV_SEVERITY_WARNING, "PARAM_SET refused: not from COMP_SYSID");
      } else if (armed_ && !params_.def(k).while_armed && s.param_value != params_.get(k)) {
        send_statustext(MAV_SEVERITY_WARNING, "PARAM_SET refused: armed (disarm first)");
      } else if (!params_.in_range(k, s.param_value)) {
        send_statustext(MAV_SEVERITY_WARNING, "PARAM_SET: value out of range");
      } else if ((conflict = param_conflict(candidate)) != nullptr) {
        char text[51] = "PARAM_SET refused: ";
        append(text, sizeof text, conflict);
        send_statustext(MAV_SEVERITY_WARNING, text);
      } else if (params_.set(k, s.param_value)) {
        apply_params();
      }
      send_param(k);  // the value now in force, changed or not
      break;
    }
    default:
      break;
  }
}

bool Vehicle::arming_checks(uint64_t now_us, uint8_t sysid, bool force) {
  char reason[51];
  bool ok = true;
  const auto deny = [&](const char* why) {
    ok = false;
    char text[51] = "Arming denied: ";
    append(text, sizeof text, why);
    send_statustext(MAV_SEVERITY_WARNING, text);
  };
  if (sysid != static_cast<uint8_t>(params_.get(kParamCompanionSysid))) {
    snprintf(reason, sizeof reason, "sysid %u is not COMP_SYSID", static_cast<unsigned>(sysid));
    deny(reason);
    return false;  // no override: only the companion arms
  }
  // A command still in force that is not zero would drive the boat the moment it is armed.
  // (A resume needs none: it zeroes the command and waits for one answering a later sample.)
  if (!armed_ && last_command_us_ != 0 && now_us - last_command_us_ <= fs_cfg_.command_timeout_us && (cmd_surge_ != 0.0f || cmd_yaw_ != 0.0f)) {
    deny("command not zero");
  }
  if (force) return ok;
  const uint16_t blocking = fs_.evaluate(now_us, true) & ~kFsCommandStale;
  for (uint16_t bit = 1; bit <= kFsLastBit; bit <<= 1) {
    if (blocking & bit) deny(failsafe_name(bit));
  }
  const GnssFix& fix = gnss_.fix();
  if (gnss_state_ == 2) deny("GNSS bytes but no NMEA (baud?)");
  if (fix.has_fix()) {
    if (fix.satellites < params_.get(kParamArmGpsSats) || !(fix.hdop <= params_.get(kParamArmGpsHdop))) {
      snprintf(reason, sizeof reason, "GNSS weak: %u sats, HDOP %.1f", static_cast<unsigned>(fix.satellites), static_cast<double>(fix.hdop));
      deny(reason);
    }
    // At FS_GNSS_MS the failsafe must not flap: fixes at least twice per timeout.
    if (fix_interval_us_ > 0 && fix_interval_us_ * 2.0f > fs_cfg_.gnss_timeout_us) {
      snprintf(reason, sizeof reason, "GNSS rate %.1f Hz, need %.1f", 1e6 / fix_interval_us_, 2e6 / fs_cfg_.gnss_timeout_us);
      deny(reason);
    }
  }
  const float batt_arm = params_.get(kParamBattArmV);
  if (batt_arm > 0.0f && !(battery_v_ >= batt_arm)) {
    if (battery_v_ == battery_v_) {
      snprintf(reason, sizeof reason, "battery %.2f V < BATT_ARM_V", static_cast<double>(battery_v_));
      deny(reason);
    } else {
      deny("battery not sensed (BATT_ARM_V set)");
    }
  }
  return ok;
}

void Vehicle::handle_command_long(const mavlink_message_t& msg) {
  mavlink_command_long_t c;
  mavlink_msg_command_long_decode(&msg, &c);
  if (c.target_system != kSystemId) return;
  const uint64_t now = hal_.now_us();
  uint8_t result = MAV_RESULT_UNSUPPORTED;
  if (c.command == MAV_CMD_COMPONENT_ARM_DISARM) {
    if (c.param1 > 0.5f) {
      const bool force = static_cast<uint16_t>(c.param2) == kForceArmMagic;
      if (arming_checks(now, msg.sysid, force)) {
        const bool resume = armed_;
        armed_ = true;
        test_motor_ = 0;
        cmd_surge_ = cmd_yaw_ = 0.0f;  // nothing drives until a command for a sample after this one
        arm_seq_ = seq_;
        command_seq_ = seq_ > command_seq_ ? seq_ : command_seq_;
        // A resume clears the latch; whatever is still live (a forced arming) latches again at once.
        latched_ = 0;
        drive(now);
        result = MAV_RESULT_ACCEPTED;
        send_statustext(MAV_SEVERITY_INFO, resume ? "Resumed: failsafe latch cleared" : (force ? "Armed (forced)" : "Armed"));
      } else {
        result = MAV_RESULT_DENIED;
      }
    } else {
      disarm(nullptr);  // anyone may stop the boat
      drive(now);
      result = MAV_RESULT_ACCEPTED;
      send_statustext(MAV_SEVERITY_INFO, "Disarmed");
    }
  }
  if (c.command == MAV_CMD_DO_MOTOR_TEST) {
    // MAVLink: param1 motor (1 left, 2 right), param2 MOTOR_TEST_THROTTLE_TYPE (0 percent, 1 PWM;
    // 2 pilot and 3 compass calibration do not apply to this boat), param3 value, param4 seconds
    // (<= 10; 0 stops a running test).
    const int motor = static_cast<int>(c.param1);
    const int type = static_cast<int>(c.param2);
    const bool stop = c.param4 == 0.0f;
    if (stop) {
      test_motor_ = 0;
      drive(now);
      result = MAV_RESULT_ACCEPTED;
    } else if (armed_) {
      result = MAV_RESULT_TEMPORARILY_REJECTED;
      send_statustext(MAV_SEVERITY_WARNING, "Motor test refused: armed");
    } else if (!from_companion(msg) || (fs_.evaluate(now, false) & kFsHeartbeatLost)) {
      result = MAV_RESULT_DENIED;
      send_statustext(MAV_SEVERITY_WARNING, "Motor test refused: no companion heartbeat");
    } else if ((motor != 1 && motor != 2) || (type != MOTOR_TEST_THROTTLE_PERCENT && type != MOTOR_TEST_THROTTLE_PWM) || !(c.param4 > 0.0f) ||
               !isfinite(c.param3) || !isfinite(c.param4) || (type == MOTOR_TEST_THROTTLE_PERCENT && (c.param3 < -100.0f || c.param3 > 100.0f)) ||
               (type == MOTOR_TEST_THROTTLE_PWM && (c.param3 < thrust_cfg_.pwm_min_us || c.param3 > thrust_cfg_.pwm_max_us))) {
      result = MAV_RESULT_DENIED;
      send_statustext(MAV_SEVERITY_WARNING, "Motor test refused: motor, type or value");
    } else {
      const float seconds = c.param4 > 10.0f ? 10.0f : c.param4;
      // Percent is of full thrust, signed (negative: reverse), through the same mixer curve as commands.
      const float pwm = type == MOTOR_TEST_THROTTLE_PWM ? c.param3 : thrust_to_pwm(c.param3 / 100.0f, thrust_cfg_);
      test_motor_ = static_cast<uint8_t>(motor);
      test_pwm_us_ = static_cast<uint16_t>(lroundf(pwm));
      test_until_us_ = now + static_cast<uint64_t>(seconds * 1e6f);
      drive(now);
      result = MAV_RESULT_ACCEPTED;
    }
  }
  mavlink_message_t ack;
  mavlink_msg_command_ack_pack_status(kSystemId, kComponentId, link_.tx_status(), &ack, c.command, result, 0, 0, msg.sysid, msg.compid);
  send(ack);
}

void Vehicle::handle_setup_signing(const mavlink_message_t& msg) {
  mavlink_setup_signing_t s;
  mavlink_msg_setup_signing_decode(&msg, &s);
  if (s.target_system != kSystemId) return;
  // From the companion, disarmed, and (once signing is on) signed: Link drops unsigned messages then.
  if (!from_companion(msg) || armed_) {
    send_statustext(MAV_SEVERITY_WARNING, armed_ ? "Signing setup refused: armed" : "Signing setup refused: not from COMP_SYSID");
    return;
  }
  bool zero = true;
  for (uint8_t b : s.secret_key) zero = zero && b == 0;
  if (zero) {  // MAVLink's convention: an all-zero key switches signing off
    link_.clear_signing();
    const bool erased = store_->erase_key();
    send_statustext(erased ? MAV_SEVERITY_INFO : MAV_SEVERITY_ERROR, erased ? "Signing off" : "Signing off (not stored: storage)");
    return;
  }
  link_.set_signing_key(s.secret_key, s.initial_timestamp);
  const bool stored = store_->save_key(s.secret_key, s.initial_timestamp);
  send_statustext(stored ? MAV_SEVERITY_INFO : MAV_SEVERITY_ERROR, stored ? "Signing on (key stored)" : "Signing on until reboot (key not stored)");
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
  for (uint16_t bit = kFsHeartbeatLost; bit <= kFsLastBit; bit <<= 1) {  // "not armed" is not news
    const uint16_t latch = static_cast<uint16_t>(bit << kFsLatchShift);
    char text[51];
    if ((after & bit) && !(before & bit)) {
      snprintf(text, sizeof text, "Failsafe: %s", failsafe_name(bit));
      send_statustext(MAV_SEVERITY_CRITICAL, text);
    } else if (!(after & bit) && (before & bit)) {
      snprintf(text, sizeof text, (after & latch) ? "Latched: %s" : "Cleared: %s", failsafe_name(bit));
      send_statustext((after & latch) ? MAV_SEVERITY_WARNING : MAV_SEVERITY_INFO, text);
    }
  }
}

void Vehicle::send(const mavlink_message_t& msg) {
  uint8_t buf[MAVLINK_MAX_PACKET_LEN];
  const size_t n = Link::to_bytes(msg, buf);
  hal_.companion_write(buf, n);
}

}  // namespace asv
