#include "Scheduler.h"

namespace asv {

size_t Scheduler::poll() {
  size_t ran = 0;
  for (size_t i = 0; i < count_; ++i) {
    Task& t = tasks_[i];
    const uint64_t now = clock_(clock_ctx_);
    if (now < t.next_us) continue;
    const uint64_t lateness = t.next_us == 0 ? 0 : now - t.next_us;
    const uint32_t late_us = lateness > UINT32_MAX ? UINT32_MAX : static_cast<uint32_t>(lateness);
    if (late_us > t.max_lateness_us) t.max_lateness_us = late_us;
    t.last_late = late_us > t.period_us / 10;
    // Fixed rate: the next slot follows this one; after a long stall, resync.
    t.next_us = (t.next_us == 0 || now - t.next_us >= t.period_us) ? now + t.period_us : t.next_us + t.period_us;
    t.run(t.ctx, now);
    const uint64_t end = clock_(clock_ctx_);
    const uint32_t took = static_cast<uint32_t>(end - now);
    t.runs++;
    if (took > t.max_duration_us) t.max_duration_us = took;
    t.last_overran = took > t.budget_us;
    if (t.last_overran) t.overruns++;
    ran++;
  }
  return ran;
}

uint32_t Scheduler::total_overruns() const {
  uint32_t n = 0;
  for (size_t i = 0; i < count_; ++i) n += tasks_[i].overruns;
  return n;
}

}  // namespace asv
