#include <gtest/gtest.h>

#include <string>

#include "Gnss.h"

using asv::GnssParser;

static int feed_all(GnssParser& p, const std::string& text, uint64_t t = 1000) {
  int n = 0;
  for (char c : text) n += p.feed(static_cast<uint8_t>(c), t);
  return n;
}

TEST(Gnss, GgaGivesPositionFixQualitySatellitesAndHdop) {
  GnssParser p;
  ASSERT_EQ(feed_all(p, "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n", 5000), 1);
  const auto& f = p.fix();
  EXPECT_EQ(f.lat_e7, 481173000);
  EXPECT_EQ(f.lon_e7, 115166666);
  EXPECT_EQ(f.fix_type, asv::kFix3D);
  EXPECT_EQ(f.satellites, 8);
  EXPECT_FLOAT_EQ(f.hdop, 0.9f);
  EXPECT_EQ(f.time_us, 5000u);
  EXPECT_TRUE(f.has_fix());
}

TEST(Gnss, RmcAndVtgGiveSpeedAndCourseFromAnyGnssTalker) {
  GnssParser p;
  ASSERT_EQ(feed_all(p, "$GNRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*74\r\n"), 1);
  EXPECT_NEAR(p.fix().speed_mps, 22.4 * 0.514444, 1e-4);
  EXPECT_FLOAT_EQ(p.fix().course_deg, 84.4f);
  ASSERT_EQ(feed_all(p, "$GLVTG,054.7,T,034.4,M,005.5,N,010.2,K*54\r\n"), 1);
  EXPECT_NEAR(p.fix().speed_mps, 5.5 * 0.514444, 1e-4);
  EXPECT_FLOAT_EQ(p.fix().course_deg, 54.7f);
}

TEST(Gnss, FixLossIsReportedAndOtherTalkersIgnored) {
  GnssParser p;
  feed_all(p, "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n");
  ASSERT_EQ(feed_all(p, "$GPGGA,123520,,,,,0,00,99.9,,M,,M,,*76\r\n"), 1);
  EXPECT_FALSE(p.fix().has_fix());
  EXPECT_EQ(p.fix().lat_e7, 481173000);  // the last known position is kept
  EXPECT_EQ(feed_all(p, "$SDDBT,8.1,f,2.47,M,1.35,F*09\r\n"), 0);
  ASSERT_EQ(feed_all(p, "$GPRMC,123521,V,,,,,,,230394,,*38\r\n"), 1);
  EXPECT_EQ(p.fix().fix_type, asv::kFixNoFix);
}

TEST(Gnss, BadChecksumChangesNothing) {
  GnssParser p;
  EXPECT_EQ(feed_all(p, "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*48\r\n"), 0);
  EXPECT_FALSE(p.fix().has_fix());
  EXPECT_EQ(p.sentence().checksum_errors(), 1u);
}
