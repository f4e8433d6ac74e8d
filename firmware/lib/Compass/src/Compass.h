// Compass: a Bosch BNO055 absolute-orientation sensor in its NDOF fusion mode
// on I2C. The HAL reads the register block (Hal::compass_read); this parses
// it, so the core never touches the bus:
//   bytes 0-5: EUL_DATA, registers 0x1A..0x1F: heading, roll, pitch as int16
//              little-endian in 1/16 degree; heading 0 = magnetic north,
//              increasing clockwise, 0..360;
//   byte 6:    CALIB_STAT, register 0x35: bits 1-0 the magnetometer's
//              calibration (0 none .. 3 full), bits 7-6 the fusion system's.
// The heading reported on is the sensor's plus an offset (COMPASS_OFS: the
// magnetic declination of the lake plus the sensor's mounting yaw), wrapped to
// [0, 360). No heap. The Vehicle reads it at 10 Hz (the fusion runs at 100 Hz).
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace asv {

struct CompassReading {
  float heading_deg = 0.0f;  // true heading of the bow (offset applied), [0, 360)
  uint8_t calibration = 0;   // magnetometer calibration 0..3
  uint64_t time_us = 0;      // firmware time of the reading (0: never)
};

class CompassParser {
 public:
  static constexpr size_t kRegisterBytes = 7;
  static constexpr uint8_t kI2cAddress = 0x28;  // COM3 low (0x29 with it high)
  static constexpr uint8_t kRegChipId = 0x00, kChipId = 0xA0, kRegEulData = 0x1A, kRegCalibStat = 0x35, kRegOprMode = 0x3D, kModeNdof = 0x0C;

  // One register block read at now_us; false (and nothing changes) if it is
  // short or cannot be a fused reading (a heading beyond 360 degrees, the
  // all-ones pattern of a bus without a device).
  bool on_registers(const uint8_t* regs, size_t n, uint64_t now_us, float offset_deg);
  const CompassReading& reading() const { return reading_; }
  // The heading if the last reading is younger than timeout_us, else NaN.
  float heading_deg(uint64_t now_us, uint32_t timeout_us) const;
  uint32_t rejected() const { return rejected_; }

 private:
  CompassReading reading_;
  uint32_t rejected_ = 0;
};

}  // namespace asv
