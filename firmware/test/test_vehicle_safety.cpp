// The safety rules of the Vehicle (docs/firmware.md "Safety rules"), each
// reproduced as a reviewer found it on the earlier firmware and pinned here.
#include <gtest/gtest.h>

#include "OutputGuard.h"
#include "Vehicle.h"
#include "boat_fixture.h"

using namespace asv;
using namespace asv_test;

namespace {
const uint16_t kFull = static_cast<uint16_t>(lroundf(thrust_to_pwm(1.0f, ThrustConfig{})));

// Sensors and commands as keep_alive, but with a choice of what is sent.
struct Feed {
  bool heartbeat = true, gnss = true, depth = true, command = true;
  float surge = 1.0f;
};
}  // namespace

class Safety : public Boat {
 protected:
  void feed(int ms, Feed f) {
    for (int k = 0; k < ms / 10; ++k) {
      if (k % 10 == 0) {
        if (f.heartbeat) heartbeat();
        if (f.gnss) gnss();
        if (f.depth) depth(2000);
      }
      if (f.command && k % 10 == 5 && fw.sample_seq() > 0) command(fw.sample_seq(), f.surge, 0.0f);
      run_ms(10);
    }
  }
  void driving() {
    get_going();
    feed(1000, Feed{});
    ASSERT_EQ(hal.pwm_left, kFull);
  }
};

// --- 1. the output guard and the boot report ---------------------------------

TEST(OutputGuard, TripsOnlyAfterTheLoopIsSilentForTheTimeoutAndTellsTheLoopOnce) {
  OutputGuard g(200000);
  EXPECT_FALSE(g.check(5000000));  // the loop never ran: the board holds neutral itself
  g.loop_ran(1000000);
  EXPECT_FALSE(g.check(1200000));  // exactly the timeout: not yet
  EXPECT_TRUE(g.check(1200001));
  EXPECT_TRUE(g.check(1300000));  // keeps asking for neutral while the loop is gone
  EXPECT_EQ(g.trips(), 1u);
  uint32_t silent = 0;
  EXPECT_TRUE(g.take_trip(&silent));
  EXPECT_EQ(silent, 200001u);
  EXPECT_FALSE(g.take_trip());
  g.loop_ran(1300500);
  EXPECT_FALSE(g.check(1300600));
  // 32-bit microsecond wrap between the two sides.
  g.loop_ran(0xFFFFFF00ull);
  EXPECT_FALSE(g.check(0x100000000ull + 1000));
}

TEST_F(Safety, AHungLoopIsCaughtByTheGuardAndTheLoopComesBackDisarmedAndLatched) {
  driving();
  // The loop hangs for 300 ms: only the guard's own context runs (the board's esp_timer task).
  bool forced = false;
  for (int ms = 0; ms < 300; ++ms) {
    hal.t += 1000;
    if (fw.guard().check(hal.t)) forced = true;
  }
  EXPECT_TRUE(forced);
  EXPECT_EQ(fw.guard().neutral_us(), 1500);
  run_ms(50);  // the loop is back
  EXPECT_FALSE(fw.armed());
  EXPECT_EQ(hal.pwm_left, 1500);
  EXPECT_TRUE(said_prefix("Output guard: loop silent 20"));
  EXPECT_TRUE(said("Disarmed: output guard"));
  feed(1000, Feed{});
  EXPECT_EQ(hal.pwm_left, 1500);  // nothing drives until the companion arms again
}

TEST_F(Safety, BootReportsVersionAndResetReasonAgainWhenTheCompanionFirstAppears) {
  QueueHal h;
  MemoryStore st;
  Vehicle v(h, st);
  v.init("task watchdog", /*store_ok=*/false);
  Link c{255, 191};
  mavlink_message_t m;
  mavlink_msg_heartbeat_pack_status(255, 191, c.tx_status(), &m, MAV_TYPE_ONBOARD_CONTROLLER, MAV_AUTOPILOT_INVALID, 0, 0, MAV_STATE_ACTIVE);
  uint8_t buf[MAVLINK_MAX_PACKET_LEN];
  const size_t n = Link::to_bytes(m, buf);
  const size_t boot_bytes = h.from_fw.size();
  h.to_fw.insert(h.to_fw.end(), buf, buf + n);
  for (int i = 0; i < 5; ++i) {
    h.t += 1000;
    v.poll();
  }
  std::vector<std::string> t;
  std::vector<size_t> at;
  size_t pos = 0;
  for (uint8_t b : h.from_fw) {
    pos++;
    if (c.feed(b, &m) && m.msgid == MAVLINK_MSG_ID_STATUSTEXT) {
      char s[51] = {};
      mavlink_msg_statustext_get_text(&m, s);
      t.push_back(s);
      at.push_back(pos);
    }
  }
  const std::string boot = std::string("ASV firmware ") + kFirmwareVersion + ", reset: task watchdog";
  int seen = 0, after_heartbeat = 0;
  for (size_t i = 0; i < t.size(); ++i)
    if (t[i] == boot) {
      seen++;
      after_heartbeat += at[i] > boot_bytes;
    }
  EXPECT_EQ(seen, 2);  // at boot, and again for the companion that was not there yet
  EXPECT_EQ(after_heartbeat, 1);
  EXPECT_NE(std::find(t.begin(), t.end(), "Params: storage not mounted; defaults in force"), t.end());
}

// --- 2. failsafes latch ------------------------------------------------------

TEST_F(Safety, HeartbeatFailsafeLatchesUntilTheCompanionArmsAgain) {
  driving();
  Feed no_hb;
  no_hb.heartbeat = false;
  feed(2000, no_hb);  // commands keep coming, heartbeats do not
  ASSERT_EQ(hal.pwm_left, 1500);
  feed(1000, Feed{});  // heartbeat back: the reviewer saw 1500 -> 1900 here
  EXPECT_EQ(hal.pwm_left, 1500);
  EXPECT_TRUE(fw.armed());
  EXPECT_EQ(fw.failsafe() & 0xff, 0);                       // nothing live
  EXPECT_EQ(fw.latched(), kFsHeartbeatLost);                // held by the latch
  EXPECT_EQ(samples().back().failsafe, kFsHeartbeatLost << kFsLatchShift);
  EXPECT_TRUE(said("Latched: companion heartbeat lost"));
  arm(true);  // the explicit resume
  run_ms(10);
  EXPECT_EQ(ack_result(), MAV_RESULT_ACCEPTED);
  EXPECT_TRUE(said("Resumed: failsafe latch cleared"));
  feed(1000, Feed{});
  EXPECT_EQ(hal.pwm_left, kFull);
}

TEST_F(Safety, GnssAndEchosounderFailsafesLatchToo) {
  for (int which = 0; which < 2; ++which) {
    driving();
    Feed lost;
    (which == 0 ? lost.gnss : lost.depth) = false;
    feed(1500, lost);
    ASSERT_EQ(hal.pwm_left, 1500) << which;
    feed(1000, Feed{});
    EXPECT_EQ(hal.pwm_left, 1500) << which;
    EXPECT_EQ(fw.latched(), which == 0 ? kFsGnssLost : kFsSbesSilent);
    arm(false);
    run_ms(10);
    EXPECT_EQ(fw.latched(), 0);  // disarming clears it; arming starts clean
  }
}

TEST_F(Safety, AForcedArmingDoesNotStartDrivingWhenTheMissingSensorAppears) {
  for (int k = 0; k < 10; ++k) {
    heartbeat();
    depth(2000);
    run_ms(100);
  }
  arm(true, 21196);  // no GNSS: forced
  run_ms(10);
  ASSERT_EQ(ack_result(), MAV_RESULT_ACCEPTED);
  feed(1000, Feed{});  // GNSS appears, full commands
  EXPECT_EQ(hal.pwm_left, 1500);
  EXPECT_EQ(fw.latched(), kFsGnssLost);
}

TEST_F(Safety, ALongLinkLossDisarms) {
  driving();
  Feed silent;
  silent.heartbeat = silent.command = false;
  feed(9000, silent);
  EXPECT_TRUE(fw.armed());
  feed(2000, silent);  // FS_DISARM_MS = 10 s
  EXPECT_FALSE(fw.armed());
  EXPECT_TRUE(said("Disarmed: companion heartbeat lost (FS_DISARM_MS)"));
}

// --- 3. stale and repeated commands -------------------------------------------

TEST_F(Safety, ACommandAnsweringASampleOlderThanTheCommandTimeoutIsRefused) {
  driving();
  Feed none;
  none.command = false;
  feed(3000, none);  // the companion went quiet: neutral
  ASSERT_EQ(hal.pwm_left, 1500);
  const uint32_t old_seq = fw.sample_seq() - 15;  // 3.0 s old: the reviewer saw full thrust, latency 3.16 s
  command(old_seq, 1.0f, 0.0f);
  run_ms(30);
  EXPECT_EQ(hal.pwm_left, 1500);
  EXPECT_TRUE(fw.failsafe() & kFsCommandStale);
  EXPECT_NE(fw.command_seq(), old_seq);
  EXPECT_GE(fw.commands_refused(), 1u);
}

TEST_F(Safety, ARepeatedCommandIsRefusedAndDoesNotKeepTheBoatGoing) {
  driving();
  const uint32_t seq = fw.command_seq();
  const uint32_t refused = fw.commands_refused();
  for (int k = 0; k < 100; ++k) {  // the same answer again and again for a second
    if (k % 5 == 0) heartbeat(), gnss(), depth(2000);
    command(seq, 1.0f, 0.0f);
    run_ms(10);
  }
  EXPECT_EQ(hal.pwm_left, 1500);  // the command timer ran out: only new answers count
  EXPECT_GE(fw.commands_refused(), refused + 90);
  command(fw.sample_seq(), 0.0f, 0.0f);  // a stop is obeyed whatever it answers
  run_ms(1);
  EXPECT_EQ(hal.pwm_left, 1500);
}

// --- 4. motor test ------------------------------------------------------------

TEST_F(Safety, MotorTestFollowsMavlinkThrottleTypesAndCanBeStopped) {
  heartbeat();
  run_ms(10);
  // Type 2 (pilot) with value 0: the reviewer saw PWM_MIN (full reverse) for up to 10 s.
  command_long(MAV_CMD_DO_MOTOR_TEST, 1, MOTOR_TEST_THROTTLE_PILOT, 0, 5);
  run_ms(100);
  EXPECT_EQ(ack_result(), MAV_RESULT_DENIED);
  EXPECT_EQ(hal.pwm_left, 1500);
  command_long(MAV_CMD_DO_MOTOR_TEST, 1, MOTOR_TEST_THROTTLE_PWM, 1700, 5);
  run_ms(100);
  EXPECT_EQ(ack_result(), MAV_RESULT_ACCEPTED);
  EXPECT_EQ(hal.pwm_left, 1700);
  command_long(MAV_CMD_DO_MOTOR_TEST, 1, MOTOR_TEST_THROTTLE_PWM, 0, 0);  // timeout 0: stop
  run_ms(30);
  EXPECT_EQ(ack_result(), MAV_RESULT_ACCEPTED);
  EXPECT_EQ(hal.pwm_left, 1500);
  command_long(MAV_CMD_DO_MOTOR_TEST, 2, MOTOR_TEST_THROTTLE_PERCENT, -10, 5);  // percent, signed
  run_ms(30);
  EXPECT_LT(hal.pwm_right, 1475);
  EXPECT_GT(hal.pwm_right, 1400);
  arm(false);  // a disarm stops it
  run_ms(30);
  EXPECT_EQ(hal.pwm_right, 1500);
  command_long(MAV_CMD_DO_MOTOR_TEST, 2, MOTOR_TEST_THROTTLE_PWM, 1600, 8);
  run_ms(100);
  ASSERT_EQ(hal.pwm_right, 1600);
  run_ms(1600);  // no heartbeat since: the link is gone, so is the test
  EXPECT_EQ(hal.pwm_right, 1500);
  command_long(MAV_CMD_DO_MOTOR_TEST, 1, MOTOR_TEST_THROTTLE_PWM, 1600, 3);
  run_ms(30);
  EXPECT_EQ(ack_result(), MAV_RESULT_DENIED);  // and none starts without one
  EXPECT_TRUE(said("Motor test refused: no companion heartbeat"));
}

// --- 5. parameters: checked together, safety ones locked while armed -----------

TEST_F(Safety, ParametersThatCannotWorkTogetherAreRefusedNamingTheConstraint) {
  param_set("PWM_NEUTRAL", 1400);
  run_ms(5);
  param_set("PWM_MIN", 1500);  // full reverse would be a forward pulse
  run_ms(5);
  EXPECT_FLOAT_EQ(fw.params().get(kParamPwmMin), 1100.0f);
  EXPECT_TRUE(said("PARAM_SET refused: PWM_MIN >= NEUTRAL-DEADBAND"));
  param_set("LOOP_HZ", 1);  // with FS_CMD_MS 500 the boat would pulse at 50 % duty
  run_ms(5);
  EXPECT_FLOAT_EQ(fw.params().get(kParamLoopHz), 5.0f);
  EXPECT_TRUE(said("PARAM_SET refused: FS_CMD_MS < 2 periods (LOOP_HZ)"));
  param_set("PING_MS", 1000);
  run_ms(5);
  EXPECT_TRUE(said("PARAM_SET refused: FS_SBES_MS < 2 x PING_MS"));
  param_set("FS_CMD_MS", 2500);  // in the right order both go in
  run_ms(5);
  param_set("LOOP_HZ", 1);
  run_ms(5);
  EXPECT_FLOAT_EQ(fw.params().get(kParamLoopHz), 1.0f);
  // A stored set that breaks a rule (written by an older firmware) is not put in force.
  store.kv["PWM_MIN"] = 1450;
  store.kv["PWM_NEUTRAL"] = 1420;
  QueueHal h2;
  Vehicle rebooted(h2, store);
  rebooted.init();
  EXPECT_FLOAT_EQ(rebooted.params().get(kParamPwmMin), 1100.0f);
  EXPECT_FLOAT_EQ(rebooted.params().get(kParamPwmNeutral), 1500.0f);
}

TEST_F(Safety, SafetyParametersAreRefusedWhileArmedAndNothingIsWrittenToFlashUntilDisarmed) {
  driving();
  const int saves = store.saves;
  param_set("FS_HB_MS", 5000);
  param_set("STEER_GAIN", 1.5);  // not a safety parameter: in force at once
  run_ms(300);
  EXPECT_FLOAT_EQ(fw.params().get(kParamFsHeartbeatMs), 1500.0f);
  EXPECT_TRUE(said("PARAM_SET refused: armed (disarm first)"));
  EXPECT_FLOAT_EQ(fw.params().get(kParamSteerGain), 1.5f);
  feed(1000, Feed{});
  EXPECT_EQ(store.saves, saves);  // the reviewer saw a flash write inside the loop on every PARAM_SET
  arm(false);
  run_ms(300);
  EXPECT_EQ(store.kv["STEER_GAIN"], 1.5f);
  EXPECT_EQ(store.saves, saves + 1);
}

TEST_F(Safety, AStoreThatRefusesAWriteIsReportedAndTriedAgain) {
  store.broken = true;
  param_set("SLEW", 2);
  run_ms(300);
  EXPECT_FLOAT_EQ(fw.params().get(kParamSlew), 2.0f);
  EXPECT_TRUE(said("Params: not saved (storage): SLEW"));
  const int tries = store.saves;
  run_ms(2000);
  EXPECT_EQ(store.saves, tries);  // not hammering a failed flash
  store.broken = false;
  run_ms(4000);
  EXPECT_FLOAT_EQ(store.kv["SLEW"], 2.0f);
  EXPECT_TRUE(said("Params: saved again"));
}

// --- 7. a sounder that lost the bottom: one rule for both protocols -------------

TEST_F(Safety, LostBottomIsOneRuleForPingAndNmeaWithItsActionAParameter) {
  for (int proto = 0; proto < 2; ++proto) {
    for (int action = 0; action < 2; ++action) {
      QueueHal h;
      MemoryStore st;
      st.kv["SBES_PROTO"] = static_cast<float>(proto);
      st.kv["SBES_NOBOT"] = static_cast<float>(action);
      hal = h;  // fresh boat on the fixture's HAL
      Vehicle v(hal, st);
      v.init();
      bool stopped = false;
      for (int k = 0; k < 300; ++k) {  // 3 s: sensors alive, sounder without a bottom after 1 s
        if (k % 10 == 0) {
          heartbeat();
          gnss();
          const bool bottom = k < 100;
          if (proto == 0) depth(bottom ? 2000 : 0, bottom ? 90 : 0);
          if (proto == 1) sbes_sentence(bottom ? "SDDBT,6.6,f,2.00,M,1.09,F" : "SDDBT,,f,,M,,F");
        }
        if (k == 50) {
          mavlink_message_t m;
          mavlink_msg_command_long_pack_status(255, 191, companion.tx_status(), &m, 1, 1, MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0);
          to_fw(m);
        }
        if (k > 50 && k % 10 == 5) command(v.sample_seq(), 1.0f, 0.0f);
        for (int i = 0; i < 10; ++i) {
          hal.t += 1000;
          v.poll();
        }
        if (k > 250 && hal.pwm_left == 1500) stopped = true;
      }
      ASSERT_TRUE(v.armed()) << proto << action;
      EXPECT_EQ(stopped, action == 1) << "protocol " << proto << " SBES_NOBOT " << action;
      EXPECT_EQ((v.failsafe() & kFsSbesSilent) != 0, action == 1);
    }
  }
}

TEST_F(Safety, ASlowNmeaSounderHasEveryReadingFresh) {
  store.kv["SBES_PROTO"] = 1;
  QueueHal h;
  Vehicle v(h, store);
  v.init();
  Link c{255, 191};
  int fresh = 0;
  for (int s = 0; s < 20; ++s) {  // a 1 Hz sounder for 20 s (the reviewer saw 10 of 20 fresh)
    const std::string sent = nmea("SDDPT,2.50,0.0");
    h.sbes.insert(h.sbes.end(), sent.begin(), sent.end());
    for (int ms = 0; ms < 1000; ++ms) {
      h.t += 1000;
      v.poll();
    }
  }
  mavlink_message_t m;
  for (uint8_t b : h.from_fw)
    if (c.feed(b, &m) && m.msgid == MAVLINK_MSG_ID_ASV_SAMPLE) fresh += mavlink_msg_asv_sample_get_depth_fresh(&m);
  EXPECT_EQ(fresh, 20);
}

// --- 8. arming -----------------------------------------------------------------

TEST_F(Safety, ArmingIsRefusedWhileANonZeroCommandStreamsAndOldCommandsNeverDrive) {
  for (int k = 0; k < 10; ++k) {
    heartbeat();
    gnss();
    depth(2000);
    command(fw.sample_seq(), 1.0f, 0.0f);  // full thrust streaming before the arming
    run_ms(100);
  }
  arm(true);
  run_ms(10);
  EXPECT_EQ(ack_result(), MAV_RESULT_DENIED);
  EXPECT_TRUE(said("Arming denied: command not zero"));
  command(fw.sample_seq(), 0.0f, 0.0f);
  run_ms(10);
  const uint32_t before = fw.sample_seq();
  arm(true);
  run_ms(10);
  ASSERT_EQ(ack_result(), MAV_RESULT_ACCEPTED);
  command(before, 1.0f, 0.0f);  // answers a sample from before the arming
  run_ms(100);
  EXPECT_EQ(hal.pwm_left, 1500);  // the reviewer saw 1900 us 300 ms after arming
}

TEST_F(Safety, OnlyTheCompanionsSystemIdArms) {
  for (int k = 0; k < 10; ++k) {
    heartbeat();
    gnss();
    depth(2000);
    run_ms(100);
  }
  command_long(MAV_CMD_COMPONENT_ARM_DISARM, 1, 0, 0, 0, /*sysid=*/42);
  run_ms(10);
  EXPECT_EQ(ack_result(), MAV_RESULT_DENIED);
  EXPECT_TRUE(said("Arming denied: sysid 42 is not COMP_SYSID"));
  command_long(MAV_CMD_COMPONENT_ARM_DISARM, 1, 21196, 0, 0, 42);  // not even forced
  run_ms(10);
  EXPECT_FALSE(fw.armed());
  param_set("FS_HB_MS", 5000, 42);
  run_ms(10);
  EXPECT_FLOAT_EQ(fw.params().get(kParamFsHeartbeatMs), 1500.0f);
}

TEST_F(Safety, ArmingChecksGnssQualityRateAndTheBattery) {
  param_set("BATT_ARM_V", 11.1f);
  param_set("BATT_FS_V", 10.5f);
  for (int k = 0; k < 10; ++k) {
    heartbeat();
    gnss_sentence("GPGGA,123519,4807.038,N,01131.000,E,1,04,3.1,545.4,M,46.9,M,,");  // 4 satellites, HDOP 3.1
    depth(2000);
    run_ms(100);
  }
  arm(true);
  run_ms(10);
  EXPECT_EQ(ack_result(), MAV_RESULT_DENIED);
  EXPECT_TRUE(said("Arming denied: GNSS weak: 4 sats, HDOP 3.1"));
  EXPECT_TRUE(said("Arming denied: battery not sensed (BATT_ARM_V set)"));
  hal.battery = 10.9f;
  for (int k = 0; k < 30; ++k) {
    heartbeat();
    if (k % 10 == 0) gnss();  // 1 Hz fixes: FS_GNSS_MS 1 s would flap
    depth(2000);
    run_ms(100);
  }
  arm(true);
  run_ms(10);
  EXPECT_TRUE(said_prefix("Arming denied: GNSS rate 1.0 Hz, need 2.0"));
  EXPECT_TRUE(said("Arming denied: battery 10.90 V < BATT_ARM_V"));
  hal.battery = 12.4f;
  received.clear();
  get_going();
  EXPECT_TRUE(fw.armed());
  EXPECT_NEAR(fw.battery_v(), 12.4f, 0.5f);  // low-passed
  hal.battery = 10.0f;  // sagging under load: the battery failsafe, latched
  feed(2000, Feed{});
  EXPECT_EQ(hal.pwm_left, 1500);
  EXPECT_TRUE(fw.failsafe() & kFsBatteryLow);
  EXPECT_TRUE(said("Failsafe: battery low"));
}

TEST_F(Safety, SigningIsSwitchedOnOverTheLinkStoredAndInForceAfterAReboot) {
  uint8_t key[32];
  for (int i = 0; i < 32; ++i) key[i] = static_cast<uint8_t>(7 * i + 1);
  mavlink_message_t m;
  mavlink_msg_setup_signing_pack_status(255, 191, companion.tx_status(), &m, 1, 1, key, 123456);
  to_fw(m);
  run_ms(10);
  EXPECT_TRUE(said("Signing on (key stored)"));
  EXPECT_TRUE(fw.link().signing());
  ASSERT_TRUE(store.has_key);
  EXPECT_EQ(memcmp(store.key, key, 32), 0);
  QueueHal h2;
  Vehicle rebooted(h2, store);
  rebooted.init();
  EXPECT_TRUE(rebooted.link().signing());
  Link plain{255, 191};
  mavlink_msg_command_long_pack_status(255, 191, plain.tx_status(), &m, 1, 1, MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0);
  to_hal(h2, m);
  for (int i = 0; i < 5; ++i) {
    h2.t += 1000;
    rebooted.poll();
  }
  EXPECT_GE(rebooted.link().rejected_unsigned(), 1u);
}

// --- 9. GNSS at the wrong baud rate ----------------------------------------------

TEST_F(Safety, GnssBytesThatAreNotNmeaAreReportedAndDenyArming) {
  for (int k = 0; k < 40; ++k) {
    heartbeat();
    depth(2000);
    for (int i = 0; i < 60; ++i) hal.gnss.push_back(static_cast<uint8_t>(0x80 + (i * 37) % 120));  // 9600 baud read at 115200
    run_ms(100);
  }
  EXPECT_TRUE(said("GNSS: bytes but no NMEA (baud rate? 115200 needed)"));
  arm(true);
  run_ms(10);
  EXPECT_EQ(ack_result(), MAV_RESULT_DENIED);
  EXPECT_TRUE(said("Arming denied: GNSS bytes but no NMEA (baud?)"));
}

// --- quality: telemetry from any sensor value, lateness --------------------------

TEST_F(Safety, TelemetryClampsWhatTheSensorsSay) {
  gnss_sentence("GPRMC,123519,A,4807.038,N,01131.000,E,99999.0,-45.0,230394,003.1,W");  // course -45, 99999 kn
  run_ms(1100);
  mavlink_global_position_int_t g{};
  for (auto& m : received)
    if (m.msgid == MAVLINK_MSG_ID_GLOBAL_POSITION_INT) mavlink_msg_global_position_int_decode(&m, &g);
  EXPECT_EQ(g.hdg, 31500);  // -45 deg is 315
  EXPECT_EQ(g.vx, 32767);
  EXPECT_EQ(g.vy, -32767);
}

TEST(Scheduler, LatenessIsMeasuredFromTheSlotNotTheTaskDuration) {
  struct Clock {
    uint64_t now = 1;
    static uint64_t read(void* c) { return static_cast<Clock*>(c)->now; }
  } clock;
  Task tasks[] = {{"control", 200000, 2000, [](void*, uint64_t) {}, nullptr, 0, 0, 0, 0, false, 0, false}};
  Scheduler s(tasks, 1, &Clock::read, &clock);
  s.poll();
  clock.now = 200001 + 5000;  // 5 ms late: under a tenth of the period
  s.poll();
  EXPECT_FALSE(s.task(0).last_late);
  clock.now = 400001 + 30000;  // 30 ms late (a flash erase elsewhere in the loop)
  s.poll();
  EXPECT_TRUE(s.task(0).last_late);
  EXPECT_EQ(s.task(0).max_lateness_us, 30000u);
  EXPECT_EQ(s.task(0).overruns, 0u);  // the task itself took no time
}

TEST_F(Safety, TheBoardSendsItsTaskTimingsEveryFiveSeconds) {
  run_ms(10000);
  std::map<std::string, int> seen;
  for (auto& m : received)
    if (m.msgid == MAVLINK_MSG_ID_NAMED_VALUE_INT) {
      char name[11] = {};
      mavlink_msg_named_value_int_get_name(&m, name);
      seen[name]++;
    }
  for (const char* n : {"t_io", "t_control", "t_sbes", "t_telem", "t_compass", "t_output", "t_store", "late_ctl"}) EXPECT_EQ(seen[n], 2) << n;
}

// A u-blox at its factory settings (9600 baud, 1 Hz) on a board that can change its UART's baud rate.
namespace {
struct UbloxHal : QueueHal {
  uint32_t uart_baud = 115200;  // the ESP32's side
  uint32_t rx_baud = 9600;      // the receiver's
  uint32_t rate_ms = 1000;
  uint64_t next_epoch = 0;
  std::vector<uint8_t> to_gnss;
  std::vector<uint32_t> bauds_tried;
  bool gnss_can_set_baud() const override { return true; }
  bool gnss_set_baud(uint32_t b) override {
    uart_baud = b;
    bauds_tried.push_back(b);
    return true;
  }
  void gnss_write(const uint8_t* b, size_t n) override {
    if (uart_baud != rx_baud) return;  // garbled at the wrong rate
    to_gnss.assign(b, b + n);
    if (n >= 8 && b[0] == 0xB5 && b[1] == 0x62 && b[2] == 0x06) {
      uint8_t ca = 0, cb = 0;
      for (size_t i = 2; i < n - 2; ++i) {
        ca = static_cast<uint8_t>(ca + b[i]);
        cb = static_cast<uint8_t>(cb + ca);
      }
      if (ca != b[n - 2] || cb != b[n - 1]) return;  // a u-blox drops a bad checksum
      if (b[3] == 0x00) rx_baud = b[14] | (b[15] << 8) | (b[16] << 16) | (static_cast<uint32_t>(b[17]) << 24);  // CFG-PRT
      if (b[3] == 0x08) rate_ms = b[6] | (b[7] << 8);                                                         // CFG-RATE
    }
  }
  void tick() {  // call every ms
    if (t < next_epoch) return;
    next_epoch = t + rate_ms * 1000ull;
    const std::string s = nmea_line("GPGGA,123519,4807.038,N,01131.000,E,1,09,0.8,545.4,M,46.9,M,,") + nmea_line("GPRMC,123519,A,4807.038,N,01131.000,E,0.0,0.0,230394,,");
    for (char c : s) gnss.push_back(uart_baud == rx_baud ? static_cast<uint8_t>(c) : static_cast<uint8_t>(0x80 | (c * 7)));
  }
};
}  // namespace

TEST_F(Safety, AFactoryUbloxIsFoundAtItsBaudRateAndSetTo115200AndFiveHertz) {
  UbloxHal h;
  MemoryStore st;
  Vehicle v(h, st);
  v.init();
  Link c{255, 191};
  for (int ms = 0; ms < 20000; ++ms) {
    h.t += 1000;
    h.tick();
    v.poll();
  }
  ASSERT_GE(h.bauds_tried.size(), 2u);
  EXPECT_EQ(h.bauds_tried[0], 9600u);  // 115200 first (nothing parsed), then 9600
  EXPECT_EQ(h.uart_baud, 115200u);
  EXPECT_EQ(h.rx_baud, 115200u);  // the receiver took CFG-PRT
  EXPECT_EQ(h.rate_ms, 200u);     // and CFG-RATE
  std::vector<std::string> t;
  mavlink_message_t m;
  for (uint8_t b : h.from_fw)
    if (c.feed(b, &m) && m.msgid == MAVLINK_MSG_ID_STATUSTEXT) {
      char s[51] = {};
      mavlink_msg_statustext_get_text(&m, s);
      t.push_back(s);
    }
  EXPECT_NE(std::find(t.begin(), t.end(), "GNSS: NMEA found; set to 115200 baud (UBX)"), t.end());
  EXPECT_NE(std::find(t.begin(), t.end(), "GNSS: fixes slower than 5 Hz; asked for 5 Hz (UBX)"), t.end());
  // Now good enough to arm on: heartbeat and sounder alive, 5 Hz fixes.
  for (int ms = 0; ms < 2000; ++ms) {
    if (ms % 100 == 0) {
      mavlink_msg_heartbeat_pack_status(255, 191, c.tx_status(), &m, MAV_TYPE_ONBOARD_CONTROLLER, MAV_AUTOPILOT_INVALID, 0, 0, MAV_STATE_ACTIVE);
      to_hal(h, m);
      const std::vector<uint8_t> f = ping_distance_simple(2000, 90);
      h.sbes.insert(h.sbes.end(), f.begin(), f.end());
    }
    h.t += 1000;
    h.tick();
    v.poll();
  }
  mavlink_msg_command_long_pack_status(255, 191, c.tx_status(), &m, 1, 1, MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0);
  to_hal(h, m);
  for (int ms = 0; ms < 10; ++ms) {
    h.t += 1000;
    v.poll();
  }
  EXPECT_TRUE(v.armed());
}

TEST(GnssSetup, UbxFramesCarryTheirChecksums) {
  uint8_t f[32];
  ASSERT_EQ(GnssSetup::build_cfg_rate(200, f, sizeof f), 14u);
  const uint8_t rate[14] = {0xB5, 0x62, 0x06, 0x08, 0x06, 0x00, 0xC8, 0x00, 0x01, 0x00, 0x01, 0x00, 0xDE, 0x6A};  // u-center's CFG-RATE 200 ms
  EXPECT_EQ(memcmp(f, rate, sizeof rate), 0);
  ASSERT_EQ(GnssSetup::build_cfg_prt(115200, f, sizeof f), 28u);
  EXPECT_EQ(f[14] | (f[15] << 8) | (f[16] << 16), 115200);
  EXPECT_EQ(GnssSetup::build_cfg_prt(115200, f, 27), 0u);
}
