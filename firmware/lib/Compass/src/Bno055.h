// The BNO055 driver: bring-up, health and recovery, on any bus that reads and
// writes its registers (the ESP32 HAL adapts Wire to I2cRegisters). Host-tested
// against an emulated register file; the HAL only moves bytes.
//
//   absent   -> probe CHIP_ID (0xA0) every 5 s; found: OPR_MODE <- NDOF
//   switching: 20 ms (the datasheet's 7 ms CONFIGMODE -> fusion, with margin); no reading
//   running  -> each read checks OPR_MODE first: a sensor that reset (ESD, a
//              brown-out) is back in CONFIGMODE with a heading of 0, which must
//              not pass for north; its mode is set again and no reading is
//              given. Ten failed reads in a row: absent again.
// Every change of state leaves a note for a STATUSTEXT (take_note).
// Not done: restoring a saved calibration profile (registers 0x55..0x6A); the
// magnetometer calibrates itself in a few figure-eights after each power-up.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "Compass.h"

namespace asv {

class I2cRegisters {
 public:
  virtual ~I2cRegisters() = default;
  virtual bool read(uint8_t reg, uint8_t* out, size_t n) = 0;
  virtual bool write(uint8_t reg, uint8_t value) = 0;
};

class Bno055 {
 public:
  static constexpr uint32_t kProbeEveryUs = 5000000;
  static constexpr uint32_t kModeSwitchUs = 20000;
  static constexpr uint16_t kFailuresToLose = 10;

  // One reading at now_us into regs (CompassParser's layout): kRegisterBytes, or 0
  // (absent, switching mode, or the bus did not answer).
  size_t read(I2cRegisters& bus, uint64_t now_us, uint8_t* regs, size_t cap);
  bool present() const { return state_ != State::kAbsent; }
  uint32_t resets() const { return resets_; }
  uint32_t losses() const { return losses_; }
  // What changed since the last call, for a STATUSTEXT (nullptr: nothing).
  const char* take_note() {
    const char* n = note_;
    note_ = nullptr;
    return n;
  }

 private:
  enum class State : uint8_t { kAbsent, kSwitching, kRunning };
  void fail(uint64_t now_us);
  bool set_fusion(I2cRegisters& bus, uint64_t now_us);
  State state_ = State::kAbsent;
  uint64_t next_probe_us_ = 0;
  uint64_t switch_done_us_ = 0;
  uint16_t failures_ = 0;
  uint32_t resets_ = 0, losses_ = 0;
  bool ever_found_ = false, said_absent_ = false;
  const char* note_ = nullptr;
};

}  // namespace asv
