// NMEA 0183 sentence assembly: byte-fed, checksum checked, fields split in place.
// No heap; one sentence buffer per parser.
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace asv {

class NmeaSentence {
 public:
  static constexpr size_t kMaxLength = 96;  // NMEA says 82; some sounders run long
  static constexpr size_t kMaxFields = 24;

  // Feed one byte; returns true when a complete sentence with a valid
  // checksum is ready (then use talker(), type(), field(i)).
  bool feed(uint8_t c);

  const char* talker() const { return talker_; }  // "GP", "GN", "SD", ...
  const char* type() const { return type_; }      // "GGA", "DBT", ...
  bool is(const char* type3) const;               // sentence type equals
  size_t field_count() const { return field_count_; }
  // Field i (0 = the first after the address); "" if absent.
  const char* field(size_t i) const { return i < field_count_ ? fields_[i] : ""; }

  uint32_t checksum_errors() const { return checksum_errors_; }
  uint32_t overflows() const { return overflows_; }
  uint32_t sentences() const { return sentences_; }

 private:
  enum class State : uint8_t { kIdle, kBody, kCk1, kCk2 };
  bool finish();
  State state_ = State::kIdle;
  char buf_[kMaxLength + 1] = {};
  size_t len_ = 0;
  uint8_t sum_ = 0;
  uint8_t given_ = 0;
  char talker_[3] = {};
  char type_[4] = {};
  const char* fields_[kMaxFields] = {};
  size_t field_count_ = 0;
  uint32_t checksum_errors_ = 0;
  uint32_t overflows_ = 0;
  uint32_t sentences_ = 0;
};

// Fixed-point decimal: "12.345" with decimals=2 -> 1234 (truncated).
// Returns false for empty, malformed or out-of-range text.
bool parse_decimal(const char* s, int decimals, int64_t* out);
// Float from a decimal field (via parse_decimal, 6 decimals); false if empty or malformed.
bool parse_float(const char* s, float* out);
// NMEA ddmm.mmmm / dddmm.mmmm plus hemisphere "N"/"S"/"E"/"W" -> degrees * 1e7.
bool parse_latlon_e7(const char* value, const char* hemisphere, int32_t* out);

}  // namespace asv
