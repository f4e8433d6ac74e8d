#include <gtest/gtest.h>

#include "Failsafe.h"
#include "Scheduler.h"

using namespace asv;

TEST(Failsafe, EachConditionTriggersAfterItsTimeoutAndClearsOnRecovery) {
  FailsafeConfig cfg;
  Failsafe fs(cfg);
  EXPECT_EQ(fs.evaluate(1000, true), kFsHeartbeatLost | kFsCommandStale | kFsGnssLost | kFsSbesSilent);  // nothing seen yet
  const uint64_t t0 = 10000000;
  fs.on_heartbeat(t0);
  fs.on_command(t0);
  fs.on_fix(t0);
  fs.on_depth(t0);
  EXPECT_EQ(fs.evaluate(t0 + 1000, true), 0);
  EXPECT_EQ(fs.evaluate(t0 + 1000, false), kFsNotArmed);
  EXPECT_EQ(fs.evaluate(t0 + cfg.command_timeout_us, true), 0);  // exactly at the timeout: still fresh
  EXPECT_EQ(fs.evaluate(t0 + cfg.command_timeout_us + 1, true), kFsCommandStale);
  EXPECT_EQ(fs.evaluate(t0 + cfg.gnss_timeout_us + 1, true), kFsCommandStale | kFsGnssLost | kFsSbesSilent);
  EXPECT_EQ(fs.evaluate(t0 + cfg.heartbeat_timeout_us + 1, true), kFsCommandStale | kFsGnssLost | kFsSbesSilent | kFsHeartbeatLost);
  const uint64_t t1 = t0 + 3000000;
  fs.on_heartbeat(t1);
  fs.on_command(t1);
  fs.on_fix(t1);
  fs.on_depth(t1);
  EXPECT_EQ(fs.evaluate(t1 + 10, true), 0);
}

TEST(Failsafe, LoopStallNeedsConsecutiveOverruns) {
  FailsafeConfig cfg;
  Failsafe fs(cfg);
  fs.on_heartbeat(1);
  fs.on_command(1);
  fs.on_fix(1);
  fs.on_depth(1);
  for (int i = 0; i < cfg.loop_stall_ticks - 1; ++i) fs.on_tick_late(true);
  EXPECT_EQ(fs.evaluate(2, true), 0);
  fs.on_tick_late(true);
  EXPECT_EQ(fs.evaluate(2, true), kFsLoopStall);
  fs.on_tick_late(false);
  EXPECT_EQ(fs.evaluate(2, true), 0);
  FailsafeConfig off;
  off.loop_stall_ticks = 0;
  Failsafe never(off);
  never.on_heartbeat(1);
  never.on_command(1);
  never.on_fix(1);
  never.on_depth(1);
  for (int i = 0; i < 50; ++i) never.on_tick_late(true);
  EXPECT_EQ(never.evaluate(2, true), 0);
}

struct FakeClock {
  uint64_t now = 0;
  static uint64_t read(void* self) { return static_cast<FakeClock*>(self)->now; }
};

struct Work {
  FakeClock* clock;
  uint32_t cost_us;
  int calls = 0;
  static void run(void* self, uint64_t) {
    auto* w = static_cast<Work*>(self);
    w->calls++;
    w->clock->now += w->cost_us;  // the task "takes" this long
  }
};

TEST(Scheduler, RunsEachTaskAtItsRateAndCountsOverruns) {
  FakeClock clock;
  Work fast{&clock, 100}, slow{&clock, 3000};
  Task tasks[] = {{"control", 20000, 1000, &Work::run, &fast, 0, 0, 0, 0, false, 0, false}, {"sbes", 100000, 2000, &Work::run, &slow, 0, 0, 0, 0, false, 0, false}};
  Scheduler s(tasks, 2, &FakeClock::read, &clock);
  for (clock.now = 1; clock.now < 1000000;) {
    s.poll();
    clock.now += 500;
  }
  EXPECT_NEAR(fast.calls, 50, 1);  // 50 Hz over 1 s
  EXPECT_NEAR(slow.calls, 10, 1);  // 10 Hz
  EXPECT_EQ(s.task(0).overruns, 0u);
  EXPECT_EQ(s.task(1).overruns, static_cast<uint32_t>(slow.calls));  // 3 ms > 2 ms budget every time
  EXPECT_EQ(s.task(1).max_duration_us, 3000u);
  EXPECT_EQ(s.total_overruns(), s.task(1).overruns);
}

TEST(Scheduler, AfterAStallItResyncsInsteadOfBursting) {
  FakeClock clock{1};
  Work w{&clock, 10};
  Task tasks[] = {{"control", 20000, 1000, &Work::run, &w, 0, 0, 0, 0, false, 0, false}};
  Scheduler s(tasks, 1, &FakeClock::read, &clock);
  s.poll();
  clock.now += 500000;  // half a second stalled
  s.poll();
  s.poll();
  EXPECT_EQ(w.calls, 2);  // no catch-up burst of 25 runs
}
