#include "GnssSetup.h"

namespace asv {

constexpr uint32_t GnssSetup::kBauds[GnssSetup::kBaudCount];

namespace {
size_t ubx(uint8_t cls, uint8_t id, const uint8_t* payload, uint16_t len, uint8_t* out, size_t cap) {
  const size_t total = 8u + len;
  if (cap < total) return 0;
  out[0] = 0xB5;
  out[1] = 0x62;
  out[2] = cls;
  out[3] = id;
  out[4] = static_cast<uint8_t>(len & 0xff);
  out[5] = static_cast<uint8_t>(len >> 8);
  for (uint16_t i = 0; i < len; ++i) out[6 + i] = payload[i];
  uint8_t a = 0, b = 0;  // 8-bit Fletcher over class, id, length and payload
  for (size_t i = 2; i < 6u + len; ++i) {
    a = static_cast<uint8_t>(a + out[i]);
    b = static_cast<uint8_t>(b + a);
  }
  out[6 + len] = a;
  out[7 + len] = b;
  return total;
}
void le(uint8_t* p, uint32_t v, int n) {
  for (int i = 0; i < n; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
}  // namespace

size_t GnssSetup::build_cfg_prt(uint32_t baud, uint8_t* out, size_t cap) {
  uint8_t p[20] = {};
  p[0] = 1;                 // portID: UART1
  le(p + 4, 0x000008D0, 4);  // mode: 8 bits, no parity, 1 stop bit
  le(p + 8, baud, 4);
  le(p + 12, 0x0003, 2);  // in: UBX + NMEA
  le(p + 14, 0x0002, 2);  // out: NMEA
  return ubx(0x06, 0x00, p, sizeof p, out, cap);
}

size_t GnssSetup::build_cfg_rate(uint16_t meas_ms, uint8_t* out, size_t cap) {
  uint8_t p[6] = {};
  le(p, meas_ms, 2);
  le(p + 2, 1, 2);  // one navigation solution per measurement
  le(p + 4, 1, 2);  // GPS time
  return ubx(0x06, 0x08, p, sizeof p, out, cap);
}

GnssSetup::Action GnssSetup::on_window(bool nmea, uint32_t fix_interval_us, bool armed, bool can_set_baud) {
  Action a;
  if (armed) return a;
  if (!nmea) {
    if (!can_set_baud) return a;
    baud_index_ = (baud_index_ + 1) % kBaudCount;
    a.set_baud = kBauds[baud_index_];
    if (tried_ < kBaudCount) a.note = "GNSS: no NMEA; trying another baud rate";
    if (tried_ < 255) tried_++;
    return a;
  }
  tried_ = 0;
  if (baud() != kTargetBaud && can_set_baud && !port_sent_) {
    a.send_port_config = true;
    a.set_baud = kTargetBaud;
    a.note = "GNSS: NMEA found; set to 115200 baud (UBX)";
    port_sent_ = true;
    for (size_t i = 0; i < kBaudCount; ++i)
      if (kBauds[i] == kTargetBaud) baud_index_ = i;
    return a;
  }
  if (fix_interval_us > kWantIntervalUs + kWantIntervalUs / 4 && !rate_sent_) {
    a.send_rate = true;
    a.note = "GNSS: fixes slower than 5 Hz; asked for 5 Hz (UBX)";
    rate_sent_ = true;
  }
  return a;
}

}  // namespace asv
