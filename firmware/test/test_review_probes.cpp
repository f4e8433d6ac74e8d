// The safety review's probes (../shared/reviews/firmware-safety-review.md, P1-P7 and the
// Ping/NMEA rule) written against the API the earlier firmware already had, so the same
// file ran there: all seven failed on it and pass here (docs/firmware.md "Safety rules"
// has the fuller tests of each rule).
#include <gtest/gtest.h>

#include "Vehicle.h"
#include "boat_fixture.h"

using namespace asv;
using namespace asv_test;

TEST_F(Boat, Probe_P5_HeartbeatFailsafeLatches) {
  get_going();
  keep_alive(1000, 1.0f);
  keep_alive(2000, 1.0f, /*hb=*/false);
  keep_alive(1000, 1.0f);
  EXPECT_EQ(hal.pwm_left, 1500);
}
TEST_F(Boat, Probe_P1_StaleCommandRefused) {
  get_going();
  keep_alive(1000, 1.0f);
  keep_alive(3000, 1.0f, true, false);
  command(fw.sample_seq() - 15, 1.0f, 0.0f);
  run_ms(30);
  EXPECT_EQ(hal.pwm_left, 1500);
}
TEST_F(Boat, Probe_RepeatedCommandRefused) {
  get_going();
  keep_alive(1000, 1.0f);
  const uint32_t seq = fw.command_seq();
  for (int k = 0; k < 100; ++k) {
    if (k % 5 == 0) heartbeat(), gnss(), depth(2000);
    command(seq, 1.0f, 0.0f);
    run_ms(10);
  }
  EXPECT_EQ(hal.pwm_left, 1500);
}
TEST_F(Boat, Probe_P4_MotorTestType2Value0) {
  heartbeat();
  mavlink_message_t m;
  mavlink_msg_command_long_pack_status(255, 191, companion.tx_status(), &m, 1, 1, MAV_CMD_DO_MOTOR_TEST, 0, 1, 2, 0, 5, 0, 0, 0);
  to_fw(m);
  run_ms(100);
  EXPECT_EQ(hal.pwm_left, 1500);
  mavlink_msg_command_long_pack_status(255, 191, companion.tx_status(), &m, 1, 1, MAV_CMD_DO_MOTOR_TEST, 0, 1, 1, 1700, 5, 0, 0, 0);
  to_fw(m);
  run_ms(100);
  mavlink_msg_command_long_pack_status(255, 191, companion.tx_status(), &m, 1, 1, MAV_CMD_DO_MOTOR_TEST, 0, 1, 1, 0, 0, 0, 0, 0);
  to_fw(m);
  run_ms(30);
  EXPECT_EQ(hal.pwm_left, 1500);  // timeout 0 stops it
}
TEST_F(Boat, Probe_P2_CrossParams) {
  mavlink_message_t m;
  mavlink_msg_param_set_pack_status(255, 191, companion.tx_status(), &m, 1, 1, ParamId("PWM_NEUTRAL").id, 1400.0f, MAV_PARAM_TYPE_REAL32);
  to_fw(m);
  mavlink_msg_param_set_pack_status(255, 191, companion.tx_status(), &m, 1, 1, ParamId("PWM_MIN").id, 1500.0f, MAV_PARAM_TYPE_REAL32);
  to_fw(m);
  mavlink_msg_param_set_pack_status(255, 191, companion.tx_status(), &m, 1, 1, ParamId("LOOP_HZ").id, 1.0f, MAV_PARAM_TYPE_REAL32);
  to_fw(m);
  run_ms(10);
  EXPECT_FLOAT_EQ(fw.params().get(kParamPwmMin), 1100.0f);
  EXPECT_FLOAT_EQ(fw.params().get(kParamLoopHz), 5.0f);
}
TEST_F(Boat, Probe_P7_ArmingWhileAFullCommandStreams) {
  for (int k = 0; k < 10; ++k) {
    heartbeat();
    gnss();
    depth(2000);
    command(fw.sample_seq(), 1.0f, 0.0f);
    run_ms(100);
  }
  arm(true);
  run_ms(10);
  EXPECT_EQ(ack_result(), MAV_RESULT_DENIED);
}
TEST_F(Boat, Probe_PingConfidenceZeroIsNoBottom) {
  get_going();
  for (int k = 0; k < 300; ++k) {
    if (k % 10 == 0) {
      heartbeat();
      gnss();
      depth(0, 0);  // confidence 0: no bottom
    }
    if (k % 10 == 5) command(fw.sample_seq(), 1.0f, 0.0f);
    run_ms(10);
  }
  EXPECT_EQ(hal.pwm_left, 1500);  // the same as an NMEA sounder without a bottom
}
