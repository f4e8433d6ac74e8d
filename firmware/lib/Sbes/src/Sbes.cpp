#include "Sbes.h"

#include <math.h>

namespace asv {

namespace {
uint32_t le32(const uint8_t* p) { return p[0] | (p[1] << 8) | (p[2] << 16) | (static_cast<uint32_t>(p[3]) << 24); }
uint16_t le16(const uint8_t* p) { return static_cast<uint16_t>(p[0] | (p[1] << 8)); }
size_t ping_message(uint16_t id, const uint8_t* payload, uint16_t len, uint8_t* out, size_t cap);
}  // namespace

bool PingParser::feed(uint8_t c, uint64_t now_us) {
  if (state_ != State::kB && now_us - last_byte_us_ > kFrameGapUs) state_ = State::kB;  // cut frame: resync
  last_byte_us_ = now_us;
  switch (state_) {
    case State::kB:
      if (c == 'B') {
        sum_ = c;
        state_ = State::kR;
      }
      return false;
    case State::kR:
      if (c == 'R') {
        sum_ += c;
        header_len_ = 0;
        state_ = State::kHeader;
      } else {
        state_ = (c == 'B') ? State::kR : State::kB;
        sum_ = 'B';
      }
      return false;
    case State::kHeader:
      header_[header_len_++] = c;
      sum_ += c;
      if (header_len_ == 6) {
        payload_len_ = le16(&header_[0]);
        message_id_ = le16(&header_[2]);
        payload_pos_ = 0;
        if (payload_len_ > kMaxPayload) {
          oversize_++;
          state_ = State::kB;
        } else {
          state_ = payload_len_ ? State::kPayload : State::kCk1;
        }
      }
      return false;
    case State::kPayload:
      payload_[payload_pos_++] = c;
      sum_ += c;
      if (payload_pos_ == payload_len_) state_ = State::kCk1;
      return false;
    case State::kCk1:
      ck_low_ = c;
      state_ = State::kCk2;
      return false;
    case State::kCk2:
      state_ = State::kB;
      if (static_cast<uint16_t>(ck_low_ | (c << 8)) != sum_) {
        checksum_errors_++;
        return false;
      }
      return finish(now_us);
  }
  return false;
}

bool PingParser::finish(uint64_t now_us) {
  if (message_id_ == kDistanceSimple && payload_len_ >= 5) {
    reading_.depth_m = static_cast<float>(le32(payload_)) * 0.001f;
    reading_.confidence = payload_[4] > 100 ? 100 : payload_[4];
  } else if (message_id_ == kDistance && payload_len_ >= 6) {
    if (payload_len_ >= 12) {
      // A reply to a request that came before the sounder pinged again repeats its last ping.
      const uint32_t ping_number = le32(payload_ + 8);
      if (have_ping_number_ && ping_number == last_ping_number_) {
        repeats_++;
        return false;
      }
      last_ping_number_ = ping_number;
      have_ping_number_ = true;
    }
    reading_.depth_m = static_cast<float>(le32(payload_)) * 0.001f;
    const uint16_t conf = le16(payload_ + 4);
    reading_.confidence = conf > 100 ? 100 : static_cast<uint8_t>(conf);
  } else {
    return false;
  }
  reading_.bottom = reading_.confidence > 0;  // Ping: confidence 0 is "no bottom found"
  if (!reading_.bottom) reading_.depth_m = NAN;
  reading_.time_us = now_us;
  return true;
}

namespace {
// A Ping message to the sounder: 'B' 'R', payload length, id, src 0, dst 0, payload, byte sum.
size_t ping_message(uint16_t id, const uint8_t* payload, uint16_t len, uint8_t* out, size_t cap) {
  const size_t total = 8u + len + 2u;
  if (cap < total) return 0;
  const uint8_t header[8] = {'B', 'R', static_cast<uint8_t>(len & 0xff), static_cast<uint8_t>(len >> 8), static_cast<uint8_t>(id & 0xff), static_cast<uint8_t>(id >> 8), 0, 0};
  uint16_t sum = 0;
  for (size_t i = 0; i < total - 2; ++i) {
    out[i] = i < 8 ? header[i] : payload[i - 8];
    sum += out[i];
  }
  out[total - 2] = static_cast<uint8_t>(sum & 0xff);
  out[total - 1] = static_cast<uint8_t>(sum >> 8);
  return total;
}
}  // namespace

size_t PingParser::build_set_speed_of_sound(uint32_t mm_per_s, uint8_t* out, size_t cap) {
  const uint8_t p[4] = {static_cast<uint8_t>(mm_per_s), static_cast<uint8_t>(mm_per_s >> 8), static_cast<uint8_t>(mm_per_s >> 16), static_cast<uint8_t>(mm_per_s >> 24)};
  return ping_message(kSetSpeedOfSound, p, sizeof p, out, cap);
}

size_t PingParser::build_request(uint16_t message_id, uint8_t* out, size_t cap) {
  const uint8_t p[2] = {static_cast<uint8_t>(message_id & 0xff), static_cast<uint8_t>(message_id >> 8)};
  return ping_message(kGeneralRequest, p, sizeof p, out, cap);
}

bool NmeaDepthParser::feed(uint8_t c, uint64_t now_us) {
  if (!nmea_.feed(c)) return false;
  float depth = 0.0f;
  bool bottom = true;
  if (nmea_.is("DBT")) {
    if (!parse_float(nmea_.field(2), &depth)) {  // metres missing: use feet, then fathoms
      float feet, fathoms;
      if (parse_float(nmea_.field(0), &feet)) {
        depth = feet * 0.3048f;
      } else if (parse_float(nmea_.field(4), &fathoms)) {
        depth = fathoms * 1.8288f;
      } else {
        bottom = false;  // every depth field empty: the sounder has lost the bottom
      }
    }
  } else if (nmea_.is("DPT")) {
    if (!parse_float(nmea_.field(0), &depth)) bottom = false;
  } else {
    return false;
  }
  if (bottom && depth < 0.0f) return false;
  reading_.bottom = bottom;
  reading_.depth_m = bottom ? depth : NAN;
  reading_.confidence = bottom ? 100 : 0;
  reading_.time_us = now_us;
  return true;
}

bool SbesSchedule::request_due(uint64_t now_us) {
  if (now_us < next_us_) return false;
  // Keep the phase: the next request is one interval after the one due now.
  next_us_ = (next_us_ == 0 || now_us - next_us_ > interval_us_) ? now_us + interval_us_ : next_us_ + interval_us_;
  return true;
}

bool SbesSchedule::take_fresh(const DepthReading& r, uint64_t now_us) {
  if (r.time_us == 0 || r.time_us <= last_taken_us_ || r.time_us > now_us) return false;
  if (now_us - r.time_us > max_age_us_) return false;
  last_taken_us_ = r.time_us;
  return true;
}

}  // namespace asv
