// The BNO055 register block parser.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "Compass.h"

using namespace asv;

namespace {
// heading in 1/16 degree, roll, pitch, CALIB_STAT
std::vector<uint8_t> block(int16_t heading16, uint8_t calib = 0xFF, int16_t roll16 = 0, int16_t pitch16 = 0) {
  auto lo = [](int16_t v) { return static_cast<uint8_t>(static_cast<uint16_t>(v) & 0xFF); };
  auto hi = [](int16_t v) { return static_cast<uint8_t>(static_cast<uint16_t>(v) >> 8); };
  return {lo(heading16), hi(heading16), lo(roll16), hi(roll16), lo(pitch16), hi(pitch16), calib};
}
}  // namespace

TEST(Compass, HeadingIsSixteenthsOfADegreeWithTheOffsetWrapped) {
  CompassParser c;
  auto b = block(1370, 0xC3);  // 85.625 deg, system and magnetometer fully calibrated
  ASSERT_TRUE(c.on_registers(b.data(), b.size(), 5000, 0.0f));
  EXPECT_FLOAT_EQ(c.reading().heading_deg, 85.625f);
  EXPECT_EQ(c.reading().calibration, 3);
  EXPECT_EQ(c.reading().time_us, 5000u);
  b = block(350 * 16, 0x01);
  ASSERT_TRUE(c.on_registers(b.data(), b.size(), 6000, 15.5f));  // 350 + 15.5 -> 5.5
  EXPECT_FLOAT_EQ(c.reading().heading_deg, 5.5f);
  EXPECT_EQ(c.reading().calibration, 1);
  b = block(10 * 16);
  ASSERT_TRUE(c.on_registers(b.data(), b.size(), 7000, -20.0f));  // 10 - 20 -> 350
  EXPECT_FLOAT_EQ(c.reading().heading_deg, 350.0f);
  b = block(360 * 16);
  ASSERT_TRUE(c.on_registers(b.data(), b.size(), 8000, 0.0f));  // 360 is north
  EXPECT_FLOAT_EQ(c.reading().heading_deg, 0.0f);
}

TEST(Compass, GarbageAndShortReadsChangeNothing) {
  CompassParser c;
  auto good = block(1600, 0x03);
  ASSERT_TRUE(c.on_registers(good.data(), good.size(), 1000, 0.0f));
  const std::vector<uint8_t> ones(7, 0xFF);  // a bus with nothing on it
  EXPECT_FALSE(c.on_registers(ones.data(), ones.size(), 2000, 0.0f));
  auto beyond = block(361 * 16);
  EXPECT_FALSE(c.on_registers(beyond.data(), beyond.size(), 2000, 0.0f));
  auto negative = block(-16);
  EXPECT_FALSE(c.on_registers(negative.data(), negative.size(), 2000, 0.0f));
  EXPECT_FALSE(c.on_registers(good.data(), 6, 2000, 0.0f));
  EXPECT_FALSE(c.on_registers(nullptr, 7, 2000, 0.0f));
  EXPECT_FALSE(c.on_registers(good.data(), good.size(), 2000, NAN));
  EXPECT_EQ(c.rejected(), 6u);
  EXPECT_FLOAT_EQ(c.reading().heading_deg, 100.0f);
  EXPECT_EQ(c.reading().time_us, 1000u);
}

TEST(Compass, HeadingTurnsNaNWhenTheReadingIsOlderThanTheTimeout) {
  CompassParser c;
  EXPECT_TRUE(std::isnan(c.heading_deg(1000, 500000)));  // never read
  auto b = block(800);
  ASSERT_TRUE(c.on_registers(b.data(), b.size(), 1000000, 0.0f));
  EXPECT_FLOAT_EQ(c.heading_deg(1000000, 500000), 50.0f);
  EXPECT_FLOAT_EQ(c.heading_deg(1500000, 500000), 50.0f);
  EXPECT_TRUE(std::isnan(c.heading_deg(1500001, 500000)));
  EXPECT_TRUE(std::isnan(c.heading_deg(999999, 500000)));  // a clock that ran backwards is no evidence
}

// --- the BNO055 driver against an emulated register file --------------------------

#include "Bno055.h"

namespace {
// The registers the driver touches, as the chip behaves: CONFIGMODE after a reset, NDOF once written.
struct Bno055Chip : I2cRegisters {
  bool on_bus = true;
  uint8_t mode = 0x00;  // CONFIGMODE
  uint8_t eul[6] = {0x5a, 0x05, 0, 0, 0, 0};  // 85.625 deg
  uint8_t calib = 0xC3;
  int reads = 0;
  bool read(uint8_t reg, uint8_t* out, size_t n) override {
    reads++;
    if (!on_bus) return false;
    if (reg == CompassParser::kRegChipId && n == 1) *out = CompassParser::kChipId;
    else if (reg == CompassParser::kRegOprMode && n == 1) *out = mode;
    else if (reg == CompassParser::kRegEulData && n == 6) memcpy(out, mode == 0 ? std::vector<uint8_t>(6, 0).data() : eul, 6);  // CONFIGMODE: no fusion, zeros
    else if (reg == CompassParser::kRegCalibStat && n == 1) *out = calib;
    else return false;
    return true;
  }
  bool write(uint8_t reg, uint8_t value) override {
    if (!on_bus) return false;
    if (reg == CompassParser::kRegOprMode) mode = value;
    return true;
  }
};
}  // namespace

TEST(Bno055, ProbesSetsFusionWaitsForTheSwitchAndReads) {
  Bno055Chip chip;
  Bno055 d;
  uint8_t regs[7];
  EXPECT_EQ(d.read(chip, 1000000, regs, sizeof regs), 0u);  // probe + mode write
  EXPECT_EQ(chip.mode, CompassParser::kModeNdof);
  EXPECT_STREQ(d.take_note(), "Compass: BNO055 found");
  EXPECT_EQ(d.read(chip, 1010000, regs, sizeof regs), 0u);  // 10 ms: still switching
  ASSERT_EQ(d.read(chip, 1025000, regs, sizeof regs), 7u);
  EXPECT_EQ(regs[0], 0x5a);
  EXPECT_EQ(regs[6], 0xC3);
  EXPECT_EQ(d.take_note(), nullptr);
}

TEST(Bno055, ASensorThatResetIsNotReadAsNorthAndItsModeIsSetAgain) {
  Bno055Chip chip;
  Bno055 d;
  uint8_t regs[7];
  d.read(chip, 1000000, regs, sizeof regs);
  ASSERT_EQ(d.read(chip, 1100000, regs, sizeof regs), 7u);
  d.take_note();
  chip.mode = 0;  // brown-out of the sensor: CONFIGMODE, EUL reads 0 (the boot-only driver took that as 0 deg)
  EXPECT_EQ(d.read(chip, 1200000, regs, sizeof regs), 0u);
  EXPECT_EQ(d.resets(), 1u);
  EXPECT_STREQ(d.take_note(), "Compass: BNO055 reset; fusion mode set again");
  EXPECT_EQ(chip.mode, CompassParser::kModeNdof);
  EXPECT_EQ(d.read(chip, 1210000, regs, sizeof regs), 0u);  // the switch time again
  EXPECT_EQ(d.read(chip, 1300000, regs, sizeof regs), 7u);
  EXPECT_EQ(regs[0], 0x5a);
}

TEST(Bno055, TenFailedReadsMeanAbsentThenItIsProbedAgainEveryFiveSeconds) {
  Bno055Chip chip;
  chip.on_bus = false;  // not plugged in at boot
  Bno055 d;
  uint8_t regs[7];
  EXPECT_EQ(d.read(chip, 1000000, regs, sizeof regs), 0u);
  EXPECT_STREQ(d.take_note(), "Compass: no BNO055 at 0x28 (heading from GNSS)");
  const int reads = chip.reads;
  for (uint64_t t = 1100000; t < 5900000; t += 100000) d.read(chip, t, regs, sizeof regs);
  EXPECT_EQ(chip.reads, reads);  // not hammering an empty bus at 10 Hz
  chip.on_bus = true;  // plugged in
  d.read(chip, 6000000, regs, sizeof regs);
  EXPECT_TRUE(d.present());
  EXPECT_STREQ(d.take_note(), "Compass: BNO055 found");
  EXPECT_EQ(d.read(chip, 6100000, regs, sizeof regs), 7u);
  chip.on_bus = false;  // cable pulled mid-run
  for (int k = 0; k < 10; ++k) EXPECT_EQ(d.read(chip, 6200000 + 100000 * k, regs, sizeof regs), 0u);
  EXPECT_FALSE(d.present());
  EXPECT_EQ(d.losses(), 1u);
  EXPECT_STREQ(d.take_note(), "Compass: BNO055 lost (no answer on I2C)");
  chip.on_bus = true;
  d.read(chip, 7200000, regs, sizeof regs);
  EXPECT_FALSE(d.present());  // the next probe is 5 s after the loss
  d.read(chip, 12200000, regs, sizeof regs);
  EXPECT_TRUE(d.present());
  EXPECT_STREQ(d.take_note(), "Compass: BNO055 back");
}
