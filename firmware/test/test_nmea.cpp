#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "Nmea.h"

using asv::NmeaSentence;

static bool feed_all(NmeaSentence& s, const std::string& text) {
  bool done = false;
  for (char c : text) done = s.feed(static_cast<uint8_t>(c)) || done;
  return done;
}

TEST(Nmea, ParsesAValidSentenceAndSplitsFields) {
  NmeaSentence s;
  ASSERT_TRUE(feed_all(s, "$SDDBT,8.1,f,2.47,M,1.35,F*09\r\n"));
  EXPECT_STREQ(s.talker(), "SD");
  EXPECT_TRUE(s.is("DBT"));
  EXPECT_EQ(s.field_count(), 6u);
  EXPECT_STREQ(s.field(2), "2.47");
  EXPECT_STREQ(s.field(9), "");
}

TEST(Nmea, RejectsBadChecksumTruncationAndOverflow) {
  NmeaSentence s;
  EXPECT_FALSE(feed_all(s, "$SDDBT,8.1,f,2.47,M,1.35,F*0A\r\n"));
  EXPECT_EQ(s.checksum_errors(), 1u);
  EXPECT_FALSE(feed_all(s, "$SDDBT,8.1,f,2.4"));  // cut off, then a new sentence starts
  EXPECT_TRUE(feed_all(s, "$SDDBT,8.1,f,2.47,M,1.35,F*09\r\n"));
  EXPECT_FALSE(feed_all(s, "$SDDBT,8.1,f\r\n"));  // no checksum
  std::string huge = "$GPGGA," + std::string(200, '1') + "*00\r\n";
  EXPECT_FALSE(feed_all(s, huge));
  EXPECT_EQ(s.overflows(), 1u);
  EXPECT_TRUE(feed_all(s, "$SDDBT,8.1,f,2.47,M,1.35,F*09\r\n"));  // recovers
}

TEST(Nmea, LowercaseChecksumHexIsAccepted) {
  NmeaSentence s;
  EXPECT_TRUE(feed_all(s, "$YXDPT,3.25,0.5,100*6d\r\n"));
  EXPECT_TRUE(s.is("DPT"));
}

TEST(Nmea, ParseDecimalTruncatesAndRejectsJunk) {
  int64_t v = 0;
  ASSERT_TRUE(asv::parse_decimal("1.006", 2, &v));
  EXPECT_EQ(v, 100);  // truncated, like ArduPilot's parse_decimal_100 truncates extra digits
  ASSERT_TRUE(asv::parse_decimal("-12.5", 3, &v));
  EXPECT_EQ(v, -12500);
  ASSERT_TRUE(asv::parse_decimal("7", 2, &v));
  EXPECT_EQ(v, 700);
  EXPECT_FALSE(asv::parse_decimal("", 2, &v));
  EXPECT_FALSE(asv::parse_decimal("1.2.3", 2, &v));
  EXPECT_FALSE(asv::parse_decimal("1e5", 2, &v));
  EXPECT_FALSE(asv::parse_decimal("99999999999999999999", 2, &v));
}

TEST(Nmea, LatLonToDegreesE7) {
  int32_t v = 0;
  ASSERT_TRUE(asv::parse_latlon_e7("4807.038", "N", &v));
  EXPECT_EQ(v, 481173000);  // 48 + 7.038/60
  ASSERT_TRUE(asv::parse_latlon_e7("01131.000", "W", &v));
  EXPECT_EQ(v, -115166666);
  EXPECT_FALSE(asv::parse_latlon_e7("4867.000", "N", &v));  // 67 minutes
  EXPECT_FALSE(asv::parse_latlon_e7("4807.038", "X", &v));
  EXPECT_FALSE(asv::parse_latlon_e7("9107.000", "N", &v));
}
