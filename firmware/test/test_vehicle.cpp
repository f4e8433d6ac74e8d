// The Vehicle (the real firmware logic) against a host HAL with byte queues, time driven by the test.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <deque>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "Vehicle.h"
#include "boat_fixture.h"

using namespace asv;
using namespace asv_test;


TEST_F(Boat, OneSamplePerControlTickWithIncreasingSeqAndFreshDepthOnce) {
  depth(2470);
  run_ms(1000);  // 5 Hz by default
  auto s = samples();
  ASSERT_GE(s.size(), 4u);
  ASSERT_LE(s.size(), 6u);
  for (size_t i = 1; i < s.size(); ++i) {
    EXPECT_EQ(s[i].seq, s[i - 1].seq + 1);
    EXPECT_EQ(s[i].time_us - s[i - 1].time_us, 200000u);
  }
  int fresh = 0;
  for (auto& x : s) fresh += x.depth_fresh;
  EXPECT_EQ(fresh, 1);  // one reading, reported new exactly once
  EXPECT_EQ(s.back().failsafe & kFsNotArmed, kFsNotArmed);
  EXPECT_EQ(hal.pwm_left, 1500);
  EXPECT_FALSE(hal.sbes_out.empty());  // pinged the sounder on its schedule
}

TEST_F(Boat, ArmingIsDeniedWithReasonsUntilCompanionAndSensorsAreThere) {
  arm(true);
  run_ms(10);
  EXPECT_EQ(ack_result(), MAV_RESULT_DENIED);
  auto t = texts();
  EXPECT_NE(std::find(t.begin(), t.end(), "Arming denied: GNSS fix lost"), t.end());
  EXPECT_NE(std::find(t.begin(), t.end(), "Arming denied: companion heartbeat lost"), t.end());
  EXPECT_FALSE(fw.armed());
  get_going();
  EXPECT_TRUE(fw.armed());
}

TEST_F(Boat, CommandDrivesThrustersOnArrivalAtTheSlewLimitAndLatencyIsMeasured) {
  get_going();
  keep_alive(1000, 0.6f);
  const uint16_t cruising = hal.pwm_left;
  EXPECT_EQ(cruising, static_cast<uint16_t>(lroundf(thrust_to_pwm(0.6f, ThrustConfig{}))));
  EXPECT_EQ(hal.pwm_left, hal.pwm_right);
  // Answer the next sample exactly 37 ms after it was produced, slower.
  const size_t before = samples().size();
  while (samples().size() == before) run_ms(1);
  const uint32_t seq = samples().back().seq;
  run_ms(36);
  command(seq, 0.2f, 0.0f);
  run_ms(1);
  // Applied on arrival (the next control tick is 163 ms away), one slew step of at most 20 ms.
  EXPECT_LT(hal.pwm_left, cruising);
  EXPECT_GE(hal.pwm_left, static_cast<uint16_t>(lroundf(thrust_to_pwm(0.6f - 4.0f * 0.021f, ThrustConfig{}))));
  // 0.4 of thrust at 4 per second: there after 100 ms, still before the next tick.
  run_ms(110);
  EXPECT_EQ(samples().back().seq, seq);
  EXPECT_EQ(hal.pwm_left, static_cast<uint16_t>(lroundf(thrust_to_pwm(0.2f, ThrustConfig{}))));
  while (samples().back().seq == seq) run_ms(1);
  EXPECT_EQ(samples().back().failsafe, 0);
  EXPECT_NEAR(samples().back().command_latency_us, 37000.0, 1000.0);
  EXPECT_EQ(fw.command_seq(), seq);
}

TEST_F(Boat, CommandsForOldSamplesAreIgnored) {
  get_going();
  keep_alive(1000, 0.5f);
  const uint16_t before = hal.pwm_left;
  const uint32_t answered = fw.command_seq();
  command(fw.sample_seq() - Vehicle::kSampleHistory, -1.0f, 0.0f);  // far too late
  run_ms(250);
  EXPECT_EQ(hal.pwm_left, before);
  EXPECT_EQ(fw.command_seq(), answered);  // a stale command is not "the last accepted"
  command(fw.sample_seq() + 1, -1.0f, 0.0f);  // a sample not sent yet
  run_ms(1);
  EXPECT_EQ(fw.command_seq(), answered);
}

// Everything alive except what `drop` names; returns the time thrust went neutral after the drop.
static uint64_t neutral_after_dropping(QueueHal& hal, std::function<void(bool hb, bool cmd)> step, bool drop_hb, bool drop_cmd, uint64_t* dropped_at) {
  *dropped_at = hal.t;
  for (int k = 0; k < 400; ++k) {
    step(!drop_hb && k % 10 == 0, !drop_cmd && k % 10 == 5);
    if (hal.pwm_left == 1500) return hal.t;
  }
  return 0;
}

TEST_F(Boat, HeartbeatLossStopsThrustersWithinOneOutputFrameOfTheTimeout) {
  get_going();
  keep_alive(1000, 1.0f);
  ASSERT_GT(hal.pwm_left, 1500);
  heartbeat();
  run_ms(1);
  uint64_t last_hb;
  const uint64_t neutral = neutral_after_dropping(
      hal,
      [this](bool, bool cmd) {
        gnss();
        depth(2000);
        if (cmd) command(fw.sample_seq(), 1.0f, 0.0f);
        run_ms(10);
      },
      true, false, &last_hb);
  ASSERT_NE(neutral, 0u);
  const uint64_t timeout = 1500000, frame = Vehicle::kOutputPeriodUs;
  EXPECT_GT(neutral - last_hb, timeout - 2000);
  EXPECT_LE(neutral - last_hb, timeout + frame + 10000);  // checked at 50 Hz, not at the 5 Hz control tick
  run_ms(200);  // the next sample says why
  auto t = texts();
  EXPECT_NE(std::find(t.begin(), t.end(), "Failsafe: companion heartbeat lost"), t.end());
  EXPECT_TRUE(samples().back().failsafe & kFsHeartbeatLost);
  EXPECT_FALSE(samples().back().failsafe & kFsCommandStale);
}

TEST_F(Boat, StaleCommandsStopThrustersAndFreshOnesResume) {
  get_going();
  keep_alive(1000, 1.0f);
  ASSERT_GT(hal.pwm_left, 1500);
  const uint64_t stop = hal.t;
  uint64_t neutral_at = 0;
  for (int k = 0; k < 200 && !neutral_at; ++k) {
    keep_alive(10, 1.0f, true, /*send_command=*/false);
    if (hal.pwm_left == 1500) neutral_at = hal.t;
  }
  ASSERT_NE(neutral_at, 0u);
  // the last command arrived <= 100 ms before `stop`; timeout 0.5 s; checked every 20 ms output frame
  EXPECT_LE(neutral_at - stop, 500000u + Vehicle::kOutputPeriodUs + 10000u);
  keep_alive(1000, 1.0f);
  EXPECT_GT(hal.pwm_left, 1500);
  auto t = texts();
  EXPECT_NE(std::find(t.begin(), t.end(), "Cleared: commands stale"), t.end());
}

TEST_F(Boat, SensorLossIsAFailsafeWithItsReason) {
  get_going();
  keep_alive(1000, 1.0f);
  for (int k = 0; k < 150; ++k) {  // 1.5 s without GNSS or echosounder
    if (k % 10 == 0) heartbeat();
    if (k % 10 == 5) command(fw.sample_seq(), 1.0f, 0.0f);
    run_ms(10);
  }
  EXPECT_EQ(hal.pwm_left, 1500);
  EXPECT_EQ(fw.failsafe() & (kFsGnssLost | kFsSbesSilent), kFsGnssLost | kFsSbesSilent);
}

TEST_F(Boat, ParametersAreServedSetWithinRangeAndPersisted) {
  mavlink_message_t m;
  mavlink_msg_param_request_list_pack_status(255, 191, companion.tx_status(), &m, 1, 1);
  to_fw(m);
  run_ms(5);
  int values = 0;
  for (auto& r : received) values += r.msgid == MAVLINK_MSG_ID_PARAM_VALUE;
  EXPECT_EQ(values, kParamCount);
  mavlink_msg_param_set_pack_status(255, 191, companion.tx_status(), &m, 1, 1, ParamId("FS_CMD_MS").id, 450.0f, MAV_PARAM_TYPE_REAL32);
  to_fw(m);
  mavlink_msg_param_set_pack_status(255, 191, companion.tx_status(), &m, 1, 1, ParamId("LOOP_HZ").id, 500.0f, MAV_PARAM_TYPE_REAL32);
  to_fw(m);
  run_ms(5);
  EXPECT_FLOAT_EQ(fw.params().get(kParamFsCommandMs), 450.0f);  // in force at once
  run_ms(300);  // stored by the store task (disarmed)
  EXPECT_FLOAT_EQ(store.kv["FS_CMD_MS"], 450.0f);
  EXPECT_EQ(store.kv.count("LOOP_HZ"), 0u);  // out of range: refused
  EXPECT_FLOAT_EQ(fw.params().get(kParamLoopHz), 5.0f);
  QueueHal hal2;
  Vehicle rebooted(hal2, store);
  rebooted.init();
  EXPECT_FLOAT_EQ(rebooted.params().get(kParamFsCommandMs), 450.0f);
}

TEST_F(Boat, LoopRateParameterChangesTheSampleRate) {
  mavlink_message_t m;
  mavlink_msg_param_set_pack_status(255, 191, companion.tx_status(), &m, 1, 1, ParamId("LOOP_HZ").id, 10.0f, MAV_PARAM_TYPE_REAL32);
  to_fw(m);
  run_ms(300);
  received.clear();
  run_ms(1000);
  EXPECT_NEAR(static_cast<int>(samples().size()), 10, 1);
}

TEST_F(Boat, WithSigningOnUnsignedCommandsAreIgnored) {
  uint8_t key[32];
  for (int i = 0; i < 32; ++i) key[i] = static_cast<uint8_t>(i);
  fw.set_signing_key(key, 0);
  arm(true);  // unsigned
  run_ms(10);
  EXPECT_EQ(ack_result(), -1);
  EXPECT_GE(fw.link().rejected_unsigned(), 1u);
  companion.set_signing_key(key, 1000);
  arm(true);
  run_ms(10);
  EXPECT_EQ(ack_result(), MAV_RESULT_DENIED);  // heard (signed), denied for the missing sensors
}

TEST_F(Boat, MotorTestSpinsOneThrusterWhileDisarmedAndStopsOnTime) {
  mavlink_message_t m;
  heartbeat();  // a motor test needs the companion's heartbeat
  run_ms(10);
  mavlink_msg_command_long_pack_status(255, 191, companion.tx_status(), &m, 1, 1, MAV_CMD_DO_MOTOR_TEST, 0, 2, 0, 10, 1.0f, 0, 0, 0);
  to_fw(m);
  run_ms(300);
  EXPECT_EQ(ack_result(), MAV_RESULT_ACCEPTED);
  EXPECT_EQ(hal.pwm_left, 1500);
  EXPECT_GT(hal.pwm_right, 1525);  // 10 %: past the dead band
  EXPECT_LT(hal.pwm_right, 1600);
  heartbeat();
  run_ms(1000);
  EXPECT_EQ(hal.pwm_right, 1500);  // ended after 1 s
  get_going();  // armed: motor tests are refused
  mavlink_msg_command_long_pack_status(255, 191, companion.tx_status(), &m, 1, 1, MAV_CMD_DO_MOTOR_TEST, 0, 1, 1, 1700, 1.0f, 0, 0, 0);
  to_fw(m);
  run_ms(10);
  EXPECT_EQ(ack_result(), MAV_RESULT_TEMPORARILY_REJECTED);
}

TEST_F(Boat, SamplesCarryTheCompassHeadingWithTheOffsetAndNaNOnceItGoesQuiet) {
  run_ms(1000);
  for (auto& x : samples()) {  // no compass on the bus: no heading
    EXPECT_TRUE(std::isnan(x.heading_deg));
    EXPECT_EQ(x.heading_time_us, 0u);
    EXPECT_EQ(x.heading_calibration, 0);
  }
  mavlink_message_t m;
  ParamId ofs("COMPASS_OFS");
  mavlink_msg_param_set_pack_status(255, 191, companion.tx_status(), &m, 1, 1, ofs.id, 3.5f, MAV_PARAM_TYPE_REAL32);
  to_fw(m);
  run_ms(10);
  received.clear();
  for (int k = 0; k < 10; ++k) hal.compass.push_back({0x90, 0x01, 0, 0, 0, 0, 0xC2});  // 25.0 deg, magnetometer 2
  run_ms(1000);  // 10 reads at 10 Hz
  auto s = samples();
  ASSERT_GE(s.size(), 4u);
  for (size_t i = 1; i < s.size(); ++i) {
    EXPECT_FLOAT_EQ(s[i].heading_deg, 28.5f);
    EXPECT_EQ(s[i].heading_calibration, 2);
    EXPECT_GT(s[i].heading_time_us, 0u);
    EXPECT_LE(s[i].time_us - s[i].heading_time_us, 100000u);  // read at 10 Hz
  }
  EXPECT_TRUE(hal.compass.empty());
  const uint64_t last = fw.compass().reading().time_us;  // the tenth read may come after the last sample
  received.clear();
  run_ms(1000);  // compass silent: stale after COMPASS_MS (500 ms)
  s = samples();
  ASSERT_GE(s.size(), 4u);
  for (auto& x : s) {
    EXPECT_EQ(x.heading_time_us, last);
    if (x.time_us - last > 500000) {
      EXPECT_TRUE(std::isnan(x.heading_deg));
      EXPECT_EQ(x.heading_calibration, 0);
    } else {
      EXPECT_FLOAT_EQ(x.heading_deg, 28.5f);
    }
  }
  EXPECT_TRUE(std::isnan(s.back().heading_deg));
}
