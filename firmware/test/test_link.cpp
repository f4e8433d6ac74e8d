// The golden frames of protocol/vectors/asv_frames.json, packed and parsed by the firmware's Link.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "Link.h"
#include "mini_json.h"

using asv::Link;

namespace {

const mini_json::Value& vectors() {
  static const mini_json::Value v = mini_json::load(std::string(ASV_ROOT) + "/protocol/vectors/asv_frames.json");
  return v;
}

const mini_json::Value& frame(const std::string& name, bool is_signed) {
  for (const auto& f : vectors()["frames"].array)
    if (f["name"].string == name && f["signed"].boolean == is_signed) return f;
  throw std::runtime_error("no vector " + name);
}

std::vector<uint8_t> hex(const std::string& s) {
  std::vector<uint8_t> out;
  for (size_t i = 0; i + 1 < s.size(); i += 2) out.push_back(static_cast<uint8_t>(std::stoi(s.substr(i, 2), nullptr, 16)));
  return out;
}

std::vector<uint8_t> key() { return hex(vectors()["signing"]["key_hex"].string); }

uint64_t signing_timestamp() { return static_cast<uint64_t>(vectors()["signing"]["timestamp"].as_number()); }

std::vector<uint8_t> bytes_of(const mavlink_message_t& msg) {
  uint8_t buf[MAVLINK_MAX_PACKET_LEN];
  const size_t n = Link::to_bytes(msg, buf);
  return std::vector<uint8_t>(buf, buf + n);
}

mavlink_asv_command_t command_fields() {
  const auto& f = frame("ASV_COMMAND", false)["fields"];
  mavlink_asv_command_t c{};
  c.sample_seq = static_cast<uint32_t>(f["sample_seq"].as_number());
  c.surge = static_cast<float>(f["surge"].as_number());
  c.yaw_rate = static_cast<float>(f["yaw_rate"].as_number());
  c.target_system = static_cast<uint8_t>(f["target_system"].as_number());
  c.target_component = static_cast<uint8_t>(f["target_component"].as_number());
  return c;
}

int feed(Link& link, const std::vector<uint8_t>& bytes, mavlink_message_t* out) {
  int n = 0;
  for (uint8_t b : bytes) n += link.feed(b, out);
  return n;
}

}  // namespace

TEST(Link, PacksTheGoldenSampleFrameByteForByte) {
  const auto& v = frame("ASV_SAMPLE", false);
  const auto& f = v["fields"];
  mavlink_asv_sample_t s{};
  s.time_us = static_cast<uint64_t>(f["time_us"].as_number());
  s.depth_time_us = static_cast<uint64_t>(f["depth_time_us"].as_number());
  s.fix_time_us = static_cast<uint64_t>(f["fix_time_us"].as_number());
  s.seq = static_cast<uint32_t>(f["seq"].as_number());
  s.lat = static_cast<int32_t>(f["lat"].as_number());
  s.lon = static_cast<int32_t>(f["lon"].as_number());
  s.depth_m = static_cast<float>(f["depth_m"].as_number());
  s.speed_mps = static_cast<float>(f["speed_mps"].as_number());
  s.course_deg = static_cast<float>(f["course_deg"].as_number());
  s.hdop = static_cast<float>(f["hdop"].as_number());
  s.command_latency_us = static_cast<uint32_t>(f["command_latency_us"].as_number());
  s.pwm_left_us = static_cast<uint16_t>(f["pwm_left_us"].as_number());
  s.pwm_right_us = static_cast<uint16_t>(f["pwm_right_us"].as_number());
  s.failsafe = static_cast<uint16_t>(f["failsafe"].as_number());
  s.loop_overruns = static_cast<uint16_t>(f["loop_overruns"].as_number());
  s.depth_confidence = static_cast<uint8_t>(f["depth_confidence"].as_number());
  s.depth_fresh = static_cast<uint8_t>(f["depth_fresh"].as_number());
  s.fix_type = static_cast<uint8_t>(f["fix_type"].as_number());
  s.satellites = static_cast<uint8_t>(f["satellites"].as_number());
  s.depth_interval_us = static_cast<uint32_t>(f["depth_interval_us"].as_number());
  s.heading_deg = static_cast<float>(f["heading_deg"].as_number());
  s.heading_time_us = static_cast<uint64_t>(f["heading_time_us"].as_number());
  s.heading_calibration = static_cast<uint8_t>(f["heading_calibration"].as_number());
  Link link(1, 1);
  link.tx_status()->current_tx_seq = static_cast<uint8_t>(v["seq"].as_number());
  mavlink_message_t msg;
  mavlink_msg_asv_sample_encode_status(link.system_id(), link.component_id(), link.tx_status(), &msg, &s);
  EXPECT_EQ(bytes_of(msg), hex(v["hex"].string));
}

TEST(Link, ParsesTheGoldenCommandAndHeartbeat) {
  Link link(1, 1);
  mavlink_message_t msg;
  ASSERT_EQ(feed(link, hex(frame("ASV_COMMAND", false)["hex"].string), &msg), 1);
  ASSERT_EQ(msg.msgid, static_cast<uint32_t>(MAVLINK_MSG_ID_ASV_COMMAND));
  mavlink_asv_command_t c;
  mavlink_msg_asv_command_decode(&msg, &c);
  const auto expect = command_fields();
  EXPECT_EQ(c.sample_seq, expect.sample_seq);
  EXPECT_FLOAT_EQ(c.surge, expect.surge);
  EXPECT_FLOAT_EQ(c.yaw_rate, expect.yaw_rate);
  EXPECT_EQ(msg.sysid, 255);
  ASSERT_EQ(feed(link, hex(frame("HEARTBEAT", false)["hex"].string), &msg), 1);
  EXPECT_EQ(mavlink_msg_heartbeat_get_type(&msg), MAV_TYPE_SURFACE_BOAT);
}

TEST(Link, CorruptedBytesAreDroppedAndCounted) {
  Link link(1, 1);
  mavlink_message_t msg;
  auto bytes = hex(frame("ASV_COMMAND", false)["hex"].string);
  bytes[14] ^= 0x40;  // a payload bit flipped on the wire
  EXPECT_EQ(feed(link, bytes, &msg), 0);
  EXPECT_EQ(link.bad_crc(), 1u);
  EXPECT_EQ(feed(link, hex(frame("ASV_COMMAND", false)["hex"].string), &msg), 1);  // next frame is fine
}

TEST(Link, SignsLikeTheGoldenFrame) {
  const auto& v = frame("ASV_COMMAND", true);
  Link companion(255, 191);
  companion.set_signing_key(key().data(), signing_timestamp());
  companion.tx_status()->current_tx_seq = static_cast<uint8_t>(v["seq"].as_number());
  const auto c = command_fields();
  mavlink_message_t msg;
  mavlink_msg_asv_command_encode_status(255, 191, companion.tx_status(), &msg, &c);
  EXPECT_EQ(bytes_of(msg), hex(v["hex"].string));
}

TEST(Link, WithAKeySetUnsignedAndBadlySignedCommandsAreRejectedAndCounted) {
  Link firmware(1, 1);
  firmware.set_signing_key(key().data(), 0);
  mavlink_message_t msg;
  EXPECT_EQ(feed(firmware, hex(frame("ASV_COMMAND", false)["hex"].string), &msg), 0);
  EXPECT_EQ(firmware.rejected_unsigned(), 1u);
  EXPECT_EQ(feed(firmware, hex(frame("ASV_COMMAND", true)["hex"].string), &msg), 1);
  Link other(1, 1);
  std::vector<uint8_t> wrong = key();
  wrong[0] ^= 1;
  other.set_signing_key(wrong.data(), 0);
  EXPECT_EQ(feed(other, hex(frame("ASV_COMMAND", true)["hex"].string), &msg), 0);
  EXPECT_EQ(other.rejected_bad_signature(), 1u);
  // A replayed signed frame (same timestamp) is refused too.
  EXPECT_EQ(feed(firmware, hex(frame("ASV_COMMAND", true)["hex"].string), &msg), 0);
  EXPECT_EQ(firmware.rejected_bad_signature(), 1u);
}
