#include "Nmea.h"

namespace asv {

namespace {
int hex_value(uint8_t c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}
}  // namespace

bool NmeaSentence::is(const char* type3) const {
  return type_[0] == type3[0] && type_[1] == type3[1] && type_[2] == type3[2] && type3[3] == '\0';
}

bool NmeaSentence::feed(uint8_t c) {
  if (c == '$') {  // a new sentence always restarts, whatever came before
    state_ = State::kBody;
    len_ = 0;
    sum_ = 0;
    return false;
  }
  switch (state_) {
    case State::kIdle:
      return false;
    case State::kBody:
      if (c == '*') {
        state_ = State::kCk1;
        return false;
      }
      if (c == '\r' || c == '\n' || c < 0x20 || c > 0x7e) {  // no checksum: refuse
        state_ = State::kIdle;
        checksum_errors_++;
        return false;
      }
      if (len_ >= kMaxLength) {
        state_ = State::kIdle;
        overflows_++;
        return false;
      }
      buf_[len_++] = static_cast<char>(c);
      sum_ ^= c;
      return false;
    case State::kCk1: {
      int v = hex_value(c);
      if (v < 0) {
        state_ = State::kIdle;
        checksum_errors_++;
        return false;
      }
      given_ = static_cast<uint8_t>(v << 4);
      state_ = State::kCk2;
      return false;
    }
    case State::kCk2: {
      state_ = State::kIdle;
      int v = hex_value(c);
      if (v < 0 || static_cast<uint8_t>(given_ | v) != sum_) {
        checksum_errors_++;
        return false;
      }
      return finish();
    }
  }
  return false;
}

bool NmeaSentence::finish() {
  buf_[len_] = '\0';
  // Address: 2-letter talker + 3-letter type, then fields.
  if (len_ < 5 || buf_[0] == 'P') return false;  // too short, or proprietary
  talker_[0] = buf_[0];
  talker_[1] = buf_[1];
  talker_[2] = '\0';
  type_[0] = buf_[2];
  type_[1] = buf_[3];
  type_[2] = buf_[4];
  type_[3] = '\0';
  field_count_ = 0;
  if (len_ > 5 && buf_[5] != ',') return false;
  for (size_t i = 5; i < len_ && field_count_ < kMaxFields; ++i) {
    if (buf_[i] == ',') {
      buf_[i] = '\0';
      fields_[field_count_++] = &buf_[i + 1];
    }
  }
  sentences_++;
  return true;
}

bool parse_decimal(const char* s, int decimals, int64_t* out) {
  if (s == nullptr || *s == '\0' || decimals < 0 || decimals > 9) return false;
  bool negative = false;
  if (*s == '-' || *s == '+') {
    negative = (*s == '-');
    ++s;
  }
  int64_t value = 0;
  int digits = 0;
  int frac = -1;  // digits seen after the point, -1 before it
  for (; *s != '\0'; ++s) {
    if (*s == '.') {
      if (frac >= 0) return false;
      frac = 0;
      continue;
    }
    if (*s < '0' || *s > '9') return false;
    if (frac >= decimals) continue;  // truncate extra decimals
    if (value > (INT64_MAX - 9) / 10) return false;
    value = value * 10 + (*s - '0');
    ++digits;
    if (frac >= 0) ++frac;
  }
  if (digits == 0) return false;
  for (int k = (frac < 0 ? 0 : frac); k < decimals; ++k) {
    if (value > INT64_MAX / 10) return false;
    value *= 10;
  }
  *out = negative ? -value : value;
  return true;
}

bool parse_float(const char* s, float* out) {
  int64_t v;
  if (!parse_decimal(s, 6, &v)) return false;
  *out = static_cast<float>(static_cast<double>(v) / 1e6);
  return true;
}

bool parse_latlon_e7(const char* value, const char* hemisphere, int32_t* out) {
  int64_t v;  // ddmm.mmmmmmm * 1e7
  if (!parse_decimal(value, 7, &v) || v < 0) return false;
  const int64_t deg = v / 1000000000LL;  // (ddmm / 100) at 1e7 scale
  const int64_t minutes_e7 = v - deg * 1000000000LL;
  if (minutes_e7 >= 600000000LL || deg > 180) return false;
  int64_t e7 = deg * 10000000LL + minutes_e7 / 60;
  const char h = hemisphere ? hemisphere[0] : '\0';
  if (h == 'S' || h == 'W') {
    e7 = -e7;
  } else if (h != 'N' && h != 'E') {
    return false;
  }
  if ((h == 'N' || h == 'S') && (e7 > 900000000LL || e7 < -900000000LL)) return false;
  *out = static_cast<int32_t>(e7);
  return true;
}

}  // namespace asv
