// Single-beam echosounder drivers.
//
// Blue Robotics Ping protocol: 'B' 'R', u16 payload length, u16 message id,
// u8 src, u8 dst, payload, u16 checksum = sum of all preceding bytes
// (little-endian). distance_simple (1211): u32 mm, u8 confidence %;
// distance (1212): u32 mm, u16 confidence %, ...
// NMEA 0183: $--DBT,<ft>,f,<m>,M,<fathoms>,F*hh and $--DPT,<m>,<offset>[,<range>]*hh,
// any talker, checksum checked.
//
// The firmware asks a Ping sounder for one reading per ping interval
// (general_request for 1212, distance), so readings arrive on the firmware's
// schedule; a reply that repeats the previous ping_number (the sounder had not
// pinged again yet) is no new reading.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "Nmea.h"

namespace asv {

// A reading without a bottom (an NMEA sentence with empty depth fields, a Ping
// reading at confidence 0) is still a reading: the sounder is alive. It has
// bottom = false and no depth; what the boat does then is one rule for both
// protocols (the Vehicle's SBES_NOBOT).
struct DepthReading {
  float depth_m = 0.0f;
  uint8_t confidence = 0;  // %
  uint64_t time_us = 0;    // firmware time the reading was received (0: none yet)
  bool bottom = true;      // false: the sounder reported no bottom (depth_m is NaN)
};

class PingParser {
 public:
  static constexpr uint16_t kDistanceSimple = 1211;
  static constexpr uint16_t kDistance = 1212;
  static constexpr uint16_t kGeneralRequest = 6;
  static constexpr uint16_t kSetSpeedOfSound = 1002;
  static constexpr size_t kMaxPayload = 64;
  // A frame's bytes arrive back to back; a longer silence means the frame was cut.
  static constexpr uint32_t kFrameGapUs = 5000;

  // Feed one byte; true when a distance message completed (see reading()).
  bool feed(uint8_t c, uint64_t now_us);
  const DepthReading& reading() const { return reading_; }
  uint32_t checksum_errors() const { return checksum_errors_; }
  uint32_t oversize() const { return oversize_; }
  // distance (1212) replies that repeated the previous ping's number: not new readings.
  uint32_t repeats() const { return repeats_; }

  // A general_request asking for `message_id`; returns its length (12) or 0 if cap is too small.
  static size_t build_request(uint16_t message_id, uint8_t* out, size_t cap);
  // set_speed_of_sound (1002, u32 mm/s); returns its length (14) or 0 if cap is too small.
  static size_t build_set_speed_of_sound(uint32_t mm_per_s, uint8_t* out, size_t cap);

 private:
  bool finish(uint64_t now_us);
  enum class State : uint8_t { kB, kR, kHeader, kPayload, kCk1, kCk2 };
  State state_ = State::kB;
  uint8_t header_[6] = {};
  size_t header_len_ = 0;
  uint8_t payload_[kMaxPayload] = {};
  uint16_t payload_len_ = 0;
  uint16_t payload_pos_ = 0;
  uint16_t message_id_ = 0;
  uint16_t sum_ = 0;
  uint8_t ck_low_ = 0;
  uint64_t last_byte_us_ = 0;
  DepthReading reading_;
  uint32_t checksum_errors_ = 0;
  uint32_t oversize_ = 0;
  uint32_t repeats_ = 0;
  uint32_t last_ping_number_ = 0;
  bool have_ping_number_ = false;
};

class NmeaDepthParser {
 public:
  bool feed(uint8_t c, uint64_t now_us);
  const DepthReading& reading() const { return reading_; }
  const NmeaSentence& sentence() const { return nmea_; }

 private:
  NmeaSentence nmea_;
  DepthReading reading_;
};

// Fixed-interval ping requests and the "never report a stale reading as new" rule.
class SbesSchedule {
 public:
  explicit SbesSchedule(uint32_t ping_interval_us = 100000) : interval_us_(ping_interval_us), max_age_us_(ping_interval_us) {}
  void set_interval_us(uint32_t us) { interval_us_ = us; }
  // How old a reading may be and still be new to a sample: a Ping's ping
  // interval; an NMEA sounder's readings come at its own rate, so there one
  // control period.
  void set_max_age_us(uint32_t us) { max_age_us_ = us; }
  uint32_t interval_us() const { return interval_us_; }
  // True when a request is due at now_us (and schedules the next one).
  bool request_due(uint64_t now_us);
  // Whether `r` is a new reading for a sample taken at now_us: received since
  // the previous sample that took one, and no older than the maximum age.
  // Marks it taken, so the same reading is never fresh twice.
  bool take_fresh(const DepthReading& r, uint64_t now_us);

 private:
  uint32_t interval_us_;
  uint32_t max_age_us_;
  uint64_t next_us_ = 0;
  uint64_t last_taken_us_ = 0;
};

}  // namespace asv
