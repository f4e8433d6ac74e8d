#include "Compass.h"

#include <math.h>

namespace asv {

bool CompassParser::on_registers(const uint8_t* regs, size_t n, uint64_t now_us, float offset_deg) {
  if (regs == nullptr || n < kRegisterBytes) {
    ++rejected_;
    return false;
  }
  const int16_t raw = static_cast<int16_t>(static_cast<uint16_t>(regs[0]) | (static_cast<uint16_t>(regs[1]) << 8));
  // A bus without a device reads all ones: heading -1/16, refused as negative.
  if (raw < 0 || raw > 360 * 16 || !(offset_deg >= -360.0f && offset_deg <= 360.0f)) {
    ++rejected_;
    return false;
  }
  float h = static_cast<float>(raw) * (1.0f / 16.0f) + offset_deg;
  if (h < 0.0f) h += 360.0f;  // h is in [-360, 720]: two folds each way wrap it
  if (h < 0.0f) h += 360.0f;
  if (h >= 360.0f) h -= 360.0f;
  if (h >= 360.0f) h -= 360.0f;
  reading_.heading_deg = h;
  reading_.calibration = static_cast<uint8_t>(regs[6] & 0x03);
  reading_.time_us = now_us;
  return true;
}

float CompassParser::heading_deg(uint64_t now_us, uint32_t timeout_us) const {
  if (reading_.time_us == 0 || now_us < reading_.time_us || now_us - reading_.time_us > timeout_us) return NAN;
  return reading_.heading_deg;
}

}  // namespace asv
