// GNSS NMEA parser: GGA (position, fix quality, satellites, HDOP), RMC
// (position, validity, speed, course) and VTG (speed, course) from the
// GP / GN / GL / GA / GB talkers. Byte-fed, checksums checked, no heap.
#pragma once
#include <stdint.h>

#include "Nmea.h"

namespace asv {

// MAVLink GPS_FIX_TYPE values.
enum GnssFixType : uint8_t { kFixNone = 0, kFixNoFix = 1, kFix2D = 2, kFix3D = 3, kFixDgps = 4, kFixRtkFloat = 5, kFixRtkFixed = 6 };

struct GnssFix {
  int32_t lat_e7 = 0;
  int32_t lon_e7 = 0;
  uint8_t fix_type = kFixNone;
  uint8_t satellites = 0;
  float hdop = 99.99f;
  float speed_mps = 0.0f;
  float course_deg = 0.0f;
  uint64_t time_us = 0;  // firmware time of the last position with a fix (0: never)
  bool has_fix() const { return fix_type >= kFix2D; }
};

class GnssParser {
 public:
  // Feed one byte received at firmware time now_us; true when the fix changed.
  bool feed(uint8_t c, uint64_t now_us);
  const GnssFix& fix() const { return fix_; }
  const NmeaSentence& sentence() const { return nmea_; }

 private:
  bool gga(uint64_t now_us);
  bool rmc(uint64_t now_us);
  bool vtg();
  NmeaSentence nmea_;
  GnssFix fix_;
};

}  // namespace asv
