// The BNO055 register block parser.
#include <gtest/gtest.h>

#include <cmath>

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
