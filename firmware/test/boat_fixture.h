// The Boat fixture: the real Vehicle against a host HAL with byte queues and a
// memory parameter store, time driven by the test (shared by the Vehicle tests).
#pragma once
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "Vehicle.h"

namespace asv_test {
using namespace asv;


// MAVLink copies all 16 bytes of a param_id: never hand it a shorter literal.
struct ParamId {
  char id[16] = {};
  explicit ParamId(const char* name) { memcpy(id, name, strnlen(name, sizeof id)); }
};

struct QueueHal : Hal {
  uint64_t t = 1000000;
  std::deque<uint8_t> to_fw, gnss, sbes;
  std::deque<std::vector<uint8_t>> compass;  // register blocks, one per read
  std::vector<uint8_t> from_fw, sbes_out;
  uint16_t pwm_left = 0, pwm_right = 0;
  float battery = NAN;
  uint64_t now_us() override { return t; }
  float battery_v() override { return battery; }
  static size_t drain(std::deque<uint8_t>& q, uint8_t* buf, size_t cap) {
    size_t n = 0;
    while (n < cap && !q.empty()) {
      buf[n++] = q.front();
      q.pop_front();
    }
    return n;
  }
  size_t companion_read(uint8_t* b, size_t c) override { return drain(to_fw, b, c); }
  void companion_write(const uint8_t* b, size_t n) override { from_fw.insert(from_fw.end(), b, b + n); }
  size_t gnss_read(uint8_t* b, size_t c) override { return drain(gnss, b, c); }
  size_t sbes_read(uint8_t* b, size_t c) override { return drain(sbes, b, c); }
  void sbes_write(const uint8_t* b, size_t n) override { sbes_out.insert(sbes_out.end(), b, b + n); }
  void set_pwm(uint16_t l, uint16_t r) override {
    pwm_left = l;
    pwm_right = r;
  }
  size_t compass_read(uint8_t* regs, size_t cap) override {
    if (compass.empty() || compass.front().size() > cap) return 0;
    const auto b = compass.front();
    compass.pop_front();
    memcpy(regs, b.data(), b.size());
    return b.size();
  }
};

struct MemoryStore : ParamStore {
  std::map<std::string, float> kv;
  bool load(const char* n, float* v) override {
    auto it = kv.find(n);
    if (it == kv.end()) return false;
    *v = it->second;
    return true;
  }
  bool save(const char* n, float v) override {
    saves++;
    if (broken) return false;
    kv[n] = v;
    return true;
  }
  bool load_key(uint8_t k[32], uint64_t* ts) override {
    if (!has_key) return false;
    memcpy(k, key, 32);
    *ts = key_ts;
    return true;
  }
  bool save_key(const uint8_t k[32], uint64_t ts) override {
    if (broken) return false;
    memcpy(key, k, 32);
    key_ts = ts;
    has_key = true;
    return true;
  }
  bool erase_key() override {
    has_key = false;
    return !broken;
  }
  bool broken = false;  // every write refused (a full or failed flash)
  int saves = 0;
  uint8_t key[32] = {};
  uint64_t key_ts = 0;
  bool has_key = false;
};

// A message's bytes into a HAL's companion queue (for a Vehicle of a test's own).
inline void to_hal(QueueHal& h, const mavlink_message_t& m) {
  uint8_t buf[MAVLINK_MAX_PACKET_LEN];
  const size_t n = Link::to_bytes(m, buf);
  h.to_fw.insert(h.to_fw.end(), buf, buf + n);
}

// A Ping distance_simple (1211) reply: mm, confidence %.
inline std::vector<uint8_t> ping_distance_simple(uint32_t mm, uint8_t confidence) {
  std::vector<uint8_t> f = {'B', 'R', 5, 0, 0xbb, 0x04, 0, 0, static_cast<uint8_t>(mm), static_cast<uint8_t>(mm >> 8), static_cast<uint8_t>(mm >> 16), 0, confidence};
  uint16_t sum = 0;
  for (uint8_t b : f) sum += b;
  f.push_back(static_cast<uint8_t>(sum));
  f.push_back(static_cast<uint8_t>(sum >> 8));
  return f;
}

// "$" + body + "*hh\r\n" with its checksum.
inline std::string nmea_line(const std::string& body) {
  uint8_t sum = 0;
  for (char c : body) sum ^= static_cast<uint8_t>(c);
  char tail[8];
  snprintf(tail, sizeof tail, "*%02X\r\n", sum);
  return "$" + body + tail;
}

class Boat : public ::testing::Test {
 protected:
  QueueHal hal;
  MemoryStore store;
  Vehicle fw{hal, store};
  Link companion{255, 191};
  std::vector<mavlink_message_t> received;

  void SetUp() override { fw.init(); }

  void to_fw(const mavlink_message_t& m) {
    uint8_t buf[MAVLINK_MAX_PACKET_LEN];
    size_t n = Link::to_bytes(m, buf);
    hal.to_fw.insert(hal.to_fw.end(), buf, buf + n);
  }
  void heartbeat() {
    mavlink_message_t m;
    mavlink_msg_heartbeat_pack_status(255, 191, companion.tx_status(), &m, MAV_TYPE_ONBOARD_CONTROLLER, MAV_AUTOPILOT_INVALID, 0, 0, MAV_STATE_ACTIVE);
    to_fw(m);
  }
  void command(uint32_t seq, float u, float w) {
    mavlink_message_t m;
    mavlink_msg_asv_command_pack_status(255, 191, companion.tx_status(), &m, seq, u, w, 1, 1);
    to_fw(m);
  }
  void param_set(const char* name, float value, uint8_t sysid = 255) {
    mavlink_message_t m;
    Link other{sysid, 191};
    mavlink_msg_param_set_pack_status(sysid, 191, sysid == 255 ? companion.tx_status() : other.tx_status(), &m, 1, 1, ParamId(name).id, value, MAV_PARAM_TYPE_REAL32);
    to_fw(m);
  }
  void command_long(uint16_t cmd, float p1, float p2 = 0, float p3 = 0, float p4 = 0, uint8_t sysid = 255) {
    mavlink_message_t m;
    mavlink_msg_command_long_pack_status(sysid, 191, companion.tx_status(), &m, 1, 1, cmd, 0, p1, p2, p3, p4, 0, 0, 0);
    to_fw(m);
  }
  bool said(const std::string& text) {
    auto t = texts();
    return std::find(t.begin(), t.end(), text) != t.end();
  }
  bool said_prefix(const std::string& prefix) {
    for (auto& t : texts())
      if (t.rfind(prefix, 0) == 0) return true;
    return false;
  }
  void arm(bool on, float force = 0) {
    mavlink_message_t m;
    mavlink_msg_command_long_pack_status(255, 191, companion.tx_status(), &m, 1, 1, MAV_CMD_COMPONENT_ARM_DISARM, 0, on ? 1.f : 0.f, force, 0, 0, 0, 0, 0);
    to_fw(m);
  }
  void gnss() {
    const char* s = "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n";
    hal.gnss.insert(hal.gnss.end(), s, s + strlen(s));
  }
  static std::string nmea(const std::string& body) { return nmea_line(body); }
  void gnss_sentence(const std::string& body) {
    const std::string s = nmea(body);
    hal.gnss.insert(hal.gnss.end(), s.begin(), s.end());
  }
  void sbes_sentence(const std::string& body) {
    const std::string s = nmea(body);
    hal.sbes.insert(hal.sbes.end(), s.begin(), s.end());
  }
  void depth(uint32_t mm, uint8_t confidence = 90) {
    const std::vector<uint8_t> f = ping_distance_simple(mm, confidence);
    hal.sbes.insert(hal.sbes.end(), f.begin(), f.end());
  }
  // Advance time in 1 ms steps, running whatever the scheduler says is due.
  void run_ms(int ms) {
    for (int i = 0; i < ms; ++i) {
      hal.t += 1000;
      fw.poll();
    }
    collect();
  }
  void collect() {
    mavlink_message_t m;
    for (uint8_t b : hal.from_fw)
      if (companion.feed(b, &m)) received.push_back(m);
    hal.from_fw.clear();
  }
  std::vector<mavlink_asv_sample_t> samples() {
    std::vector<mavlink_asv_sample_t> out;
    for (auto& m : received)
      if (m.msgid == MAVLINK_MSG_ID_ASV_SAMPLE) {
        mavlink_asv_sample_t s;
        mavlink_msg_asv_sample_decode(&m, &s);
        out.push_back(s);
      }
    return out;
  }
  std::vector<std::string> texts() {
    std::vector<std::string> out;
    for (auto& m : received)
      if (m.msgid == MAVLINK_MSG_ID_STATUSTEXT) {
        char t[51] = {};
        mavlink_msg_statustext_get_text(&m, t);
        out.push_back(t);
      }
    return out;
  }
  int ack_result() {
    for (auto it = received.rbegin(); it != received.rend(); ++it)
      if (it->msgid == MAVLINK_MSG_ID_COMMAND_ACK) return mavlink_msg_command_ack_get_result(&*it);
    return -1;
  }
  // Companion alive, sensors streaming, armed, commanding forward.
  void get_going() {
    for (int k = 0; k < 10; ++k) {
      heartbeat();
      gnss();
      depth(2000);
      run_ms(100);
    }
    arm(true);
    run_ms(10);
    ASSERT_EQ(ack_result(), MAV_RESULT_ACCEPTED);
  }
  void keep_alive(int ms, float u, bool send_heartbeat = true, bool send_command = true) {
    for (int k = 0; k < ms / 10; ++k) {
      if (k % 10 == 0) {
        if (send_heartbeat) heartbeat();
        gnss();
        depth(2000);
      }
      if (send_command && k % 10 == 5 && fw.sample_seq() > 0) command(fw.sample_seq(), u, 0.0f);
      run_ms(10);
    }
  }
};


}  // namespace asv_test
