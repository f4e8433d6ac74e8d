#include "Gnss.h"

namespace asv {

namespace {
constexpr float kKnotToMps = 0.514444f;

bool gnss_talker(const char* t) {
  return t[0] == 'G' && (t[1] == 'P' || t[1] == 'N' || t[1] == 'L' || t[1] == 'A' || t[1] == 'B');
}

uint8_t fix_type_from_gga_quality(int64_t q) {
  switch (q) {
    case 1: return kFix3D;
    case 2: return kFixDgps;
    case 4: return kFixRtkFixed;
    case 5: return kFixRtkFloat;
    default: return kFixNoFix;  // 0 invalid, 6 dead reckoning, 7 manual, 8 simulation
  }
}
}  // namespace

bool GnssParser::feed(uint8_t c, uint64_t now_us) {
  if (!nmea_.feed(c) || !gnss_talker(nmea_.talker())) return false;
  if (nmea_.is("GGA")) return gga(now_us);
  if (nmea_.is("RMC")) return rmc(now_us);
  if (nmea_.is("VTG")) return vtg();
  return false;
}

bool GnssParser::gga(uint64_t now_us) {
  int64_t quality;
  if (!parse_decimal(nmea_.field(5), 0, &quality)) return false;
  const uint8_t type = fix_type_from_gga_quality(quality);
  int32_t lat, lon;
  const bool pos = parse_latlon_e7(nmea_.field(1), nmea_.field(2), &lat) && parse_latlon_e7(nmea_.field(3), nmea_.field(4), &lon);
  if (type >= kFix2D && !pos) return false;  // a fix without a position is malformed
  int64_t sats;
  fix_.satellites = parse_decimal(nmea_.field(6), 0, &sats) && sats >= 0 && sats < 256 ? static_cast<uint8_t>(sats) : 0;
  float hdop;
  fix_.hdop = parse_float(nmea_.field(7), &hdop) ? hdop : 99.99f;
  fix_.fix_type = type;
  if (type >= kFix2D) {
    fix_.lat_e7 = lat;
    fix_.lon_e7 = lon;
    fix_.time_us = now_us;
  }
  return true;
}

bool GnssParser::rmc(uint64_t now_us) {
  const char status = nmea_.field(1)[0];
  if (status != 'A') {
    if (status == 'V') {
      fix_.fix_type = kFixNoFix;
      return true;
    }
    return false;
  }
  int32_t lat, lon;
  if (!parse_latlon_e7(nmea_.field(2), nmea_.field(3), &lat) || !parse_latlon_e7(nmea_.field(4), nmea_.field(5), &lon)) return false;
  fix_.lat_e7 = lat;
  fix_.lon_e7 = lon;
  if (fix_.fix_type < kFix2D) fix_.fix_type = kFix2D;  // RMC "A" without GGA: at least 2D
  fix_.time_us = now_us;
  float knots, course;
  if (parse_float(nmea_.field(6), &knots)) fix_.speed_mps = knots * kKnotToMps;
  if (parse_float(nmea_.field(7), &course)) fix_.course_deg = course;
  return true;
}

bool GnssParser::vtg() {
  float course, knots;
  const bool has_speed = parse_float(nmea_.field(4), &knots);
  if (!has_speed) return false;
  fix_.speed_mps = knots * kKnotToMps;
  if (parse_float(nmea_.field(0), &course)) fix_.course_deg = course;
  return true;
}

}  // namespace asv
