#include "Bno055.h"

namespace asv {

bool Bno055::set_fusion(I2cRegisters& bus, uint64_t now_us) {
  if (!bus.write(CompassParser::kRegOprMode, CompassParser::kModeNdof)) return false;  // 9-axis fusion, heading from the magnetometer
  state_ = State::kSwitching;
  switch_done_us_ = now_us + kModeSwitchUs;
  return true;
}

void Bno055::fail(uint64_t now_us) {
  if (++failures_ < kFailuresToLose) return;
  state_ = State::kAbsent;
  failures_ = 0;
  losses_++;
  next_probe_us_ = now_us + kProbeEveryUs;
  note_ = "Compass: BNO055 lost (no answer on I2C)";
}

size_t Bno055::read(I2cRegisters& bus, uint64_t now_us, uint8_t* regs, size_t cap) {
  if (cap < CompassParser::kRegisterBytes) return 0;
  switch (state_) {
    case State::kAbsent: {
      if (now_us < next_probe_us_) return 0;
      next_probe_us_ = now_us + kProbeEveryUs;
      uint8_t id = 0;
      if (bus.read(CompassParser::kRegChipId, &id, 1) && id == CompassParser::kChipId && set_fusion(bus, now_us)) {
        failures_ = 0;
        note_ = ever_found_ ? "Compass: BNO055 back" : "Compass: BNO055 found";
        ever_found_ = true;
      } else if (!said_absent_ && !ever_found_) {
        said_absent_ = true;
        note_ = "Compass: no BNO055 at 0x28 (heading from GNSS)";
      }
      return 0;
    }
    case State::kSwitching:
      if (now_us < switch_done_us_) return 0;
      state_ = State::kRunning;
      [[fallthrough]];
    case State::kRunning: {
      uint8_t mode = 0;
      if (!bus.read(CompassParser::kRegOprMode, &mode, 1)) {
        fail(now_us);
        return 0;
      }
      if ((mode & 0x0f) != CompassParser::kModeNdof) {
        resets_++;
        note_ = "Compass: BNO055 reset; fusion mode set again";
        if (!set_fusion(bus, now_us)) fail(now_us);
        return 0;
      }
      if (!bus.read(CompassParser::kRegEulData, regs, 6) || !bus.read(CompassParser::kRegCalibStat, regs + 6, 1)) {
        fail(now_us);
        return 0;
      }
      failures_ = 0;
      return CompassParser::kRegisterBytes;
    }
  }
  return 0;
}

}  // namespace asv
