#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "Sbes.h"

using asv::NmeaDepthParser;
using asv::PingParser;
using asv::SbesSchedule;

static std::vector<uint8_t> ping_frame(uint16_t id, const std::vector<uint8_t>& payload, bool corrupt = false) {
  std::vector<uint8_t> f = {'B', 'R', static_cast<uint8_t>(payload.size()), static_cast<uint8_t>(payload.size() >> 8),
                            static_cast<uint8_t>(id), static_cast<uint8_t>(id >> 8), 0, 0};
  for (uint8_t b : payload) f.push_back(b);
  uint16_t sum = 0;
  for (uint8_t b : f) sum += b;
  if (corrupt) sum ^= 1;
  f.push_back(static_cast<uint8_t>(sum));
  f.push_back(static_cast<uint8_t>(sum >> 8));
  return f;
}

static int feed(PingParser& p, const std::vector<uint8_t>& bytes, uint64_t t = 100) {
  int n = 0;
  for (uint8_t b : bytes) n += p.feed(b, t);
  return n;
}

TEST(Ping, DistanceSimpleGivesDepthAndConfidence) {
  PingParser p;
  // 2470 mm, 93 % (literal bytes: the frame a Ping1D sends)
  const std::vector<uint8_t> frame = {0x42, 0x52, 0x05, 0x00, 0xbb, 0x04, 0x00, 0x00, 0xa6, 0x09, 0x00, 0x00, 0x5d, 0x64, 0x02};
  ASSERT_EQ(feed(p, frame, 777), 1);
  EXPECT_FLOAT_EQ(p.reading().depth_m, 2.47f);
  EXPECT_EQ(p.reading().confidence, 93);
  EXPECT_EQ(p.reading().time_us, 777u);
}

TEST(Ping, DistanceMessageWithSixteenBitConfidence) {
  PingParser p;
  std::vector<uint8_t> payload = {0x10, 0x27, 0, 0, 80, 0};  // 10000 mm, 80 %
  payload.resize(24, 0);
  ASSERT_EQ(feed(p, ping_frame(1212, payload)), 1);
  EXPECT_FLOAT_EQ(p.reading().depth_m, 10.0f);
  EXPECT_EQ(p.reading().confidence, 80);
}

TEST(Ping, BadChecksumTruncationAndOversizeAreDropped) {
  PingParser p;
  EXPECT_EQ(feed(p, ping_frame(1211, {1, 2, 3, 4, 50}, true)), 0);
  EXPECT_EQ(p.checksum_errors(), 1u);
  auto good = ping_frame(1211, {0xa6, 0x09, 0, 0, 93});
  std::vector<uint8_t> cut(good.begin(), good.begin() + 9);
  EXPECT_EQ(feed(p, cut, 1000), 0);
  EXPECT_EQ(p.reading().time_us, 0u);
  std::vector<uint8_t> big(200, 7);
  EXPECT_EQ(feed(p, ping_frame(1211, big), 20000), 0);  // after a gap: the cut frame is dropped
  EXPECT_EQ(p.oversize(), 1u);
  EXPECT_EQ(feed(p, good, 40000), 1);  // and the parser resynchronises
  EXPECT_EQ(feed(p, cut, 60000) + feed(p, good, 60100), 0);  // without a gap the cut frame swallows the next: both lost
  EXPECT_EQ(feed(p, good, 80000), 1);
  EXPECT_EQ(feed(p, ping_frame(5, {1, 2})), 0);  // other messages are not depths
}

TEST(Ping, RequestFrameIsAValidGeneralRequest) {
  uint8_t buf[16];
  ASSERT_EQ(PingParser::build_request(1211, buf, sizeof buf), 12u);
  const std::vector<uint8_t> expect = ping_frame(6, {0xbb, 0x04});
  EXPECT_EQ(std::vector<uint8_t>(buf, buf + 12), expect);
  EXPECT_EQ(PingParser::build_request(1211, buf, 11), 0u);
}

static int feed_nmea(NmeaDepthParser& p, const std::string& s, uint64_t t = 50) {
  int n = 0;
  for (char c : s) n += p.feed(static_cast<uint8_t>(c), t);
  return n;
}

TEST(NmeaDepth, DbtAndDptFromAnyTalker) {
  NmeaDepthParser p;
  ASSERT_EQ(feed_nmea(p, "$SDDBT,8.1,f,2.47,M,1.35,F*09\r\n"), 1);
  EXPECT_FLOAT_EQ(p.reading().depth_m, 2.47f);
  ASSERT_EQ(feed_nmea(p, "$YXDPT,3.25,0.5,100*6D\r\n"), 1);
  EXPECT_FLOAT_EQ(p.reading().depth_m, 3.25f);
  ASSERT_EQ(feed_nmea(p, "$SDDBT,10.0,f,,M,,F*37\r\n"), 1);  // feet only
  EXPECT_NEAR(p.reading().depth_m, 3.048f, 1e-5);
  EXPECT_TRUE(p.reading().bottom);
  // No depth at all: the sounder lost the bottom. A reading (the sounder is alive) without a depth.
  EXPECT_EQ(feed_nmea(p, "$IIDBT,,f,,M,,F*3F\r\n"), 1);
  EXPECT_FALSE(p.reading().bottom);
  EXPECT_TRUE(std::isnan(p.reading().depth_m));
  EXPECT_EQ(p.reading().confidence, 0);
  EXPECT_EQ(feed_nmea(p, "$SDDBT,8.1,f,2.47,M,1.35,F*08\r\n"), 0);
}

TEST(SbesSchedule, RequestsAtAFixedIntervalKeepingPhase) {
  SbesSchedule s(100000);
  EXPECT_TRUE(s.request_due(1000));
  EXPECT_FALSE(s.request_due(100999));
  EXPECT_TRUE(s.request_due(101000));
  EXPECT_TRUE(s.request_due(201500));  // late by 500 us: the next stays on the grid
  EXPECT_FALSE(s.request_due(300999));
  EXPECT_TRUE(s.request_due(301000));
}

TEST(SbesSchedule, AReadingIsFreshOnceAndNeverWhenOlderThanOnePeriod) {
  SbesSchedule s(100000);
  asv::DepthReading r;
  EXPECT_FALSE(s.take_fresh(r, 5000));  // none yet
  r.time_us = 150000;
  EXPECT_TRUE(s.take_fresh(r, 200000));
  EXPECT_FALSE(s.take_fresh(r, 250000));  // the same reading again
  r.time_us = 260000;
  EXPECT_FALSE(s.take_fresh(r, 360001));  // older than one interval
  r.time_us = 370000;
  EXPECT_TRUE(s.take_fresh(r, 400000));
}

TEST(Ping, ADistanceReplyRepeatingThePreviousPingNumberIsNoNewReading) {
  // distance (1212): u32 mm, u16 confidence, u16 transmit duration, u32 ping number, u32 scan start, u32 scan length, u32 gain
  auto distance = [](uint32_t mm, uint32_t ping_number) {
    std::vector<uint8_t> p(24, 0);
    for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(mm >> (8 * i));
    p[4] = 90;
    for (int i = 0; i < 4; ++i) p[8 + i] = static_cast<uint8_t>(ping_number >> (8 * i));
    return ping_frame(1212, p);
  };
  PingParser p;
  int fresh = 0;
  for (int k = 0; k < 5; ++k) fresh += feed(p, distance(2470, 7), 100 + 10000 * k);  // five answers, one ping (the review's P10: 5 of 5 fresh)
  EXPECT_EQ(fresh, 1);
  EXPECT_EQ(p.repeats(), 4u);
  EXPECT_EQ(feed(p, distance(2480, 8), 60000), 1);
  EXPECT_FLOAT_EQ(p.reading().depth_m, 2.48f);
}

TEST(Ping, ConfidenceZeroIsAReadingWithoutABottomAndSpeedOfSoundIsFramed) {
  PingParser p;
  ASSERT_EQ(feed(p, ping_frame(1211, {0xa6, 0x09, 0, 0, 0})), 1);
  EXPECT_FALSE(p.reading().bottom);
  EXPECT_TRUE(std::isnan(p.reading().depth_m));
  uint8_t out[16];
  ASSERT_EQ(PingParser::build_set_speed_of_sound(1480000, out, sizeof out), 14u);
  EXPECT_EQ(out[4] | (out[5] << 8), 1002);
  EXPECT_EQ(out[8] | (out[9] << 8) | (out[10] << 16) | (static_cast<uint32_t>(out[11]) << 24), 1480000u);
  uint16_t sum = 0;
  for (int i = 0; i < 12; ++i) sum += out[i];
  EXPECT_EQ(out[12] | (out[13] << 8), sum);
  EXPECT_EQ(PingParser::build_set_speed_of_sound(1480000, out, 13), 0u);
}
