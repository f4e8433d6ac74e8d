// A task table: each periodic job has a rate and a time budget; a run that
// exceeds its budget is counted as an overrun (reported in ASV_SAMPLE and
// SYS_STATUS). Separately, a run that starts more than a tenth of its period
// after its slot is late: lateness is what a stalled loop looks like from
// inside (a blocked UART write or a flash erase elsewhere in the loop), where
// a task's own duration says nothing. Time comes from an injected clock, so
// tests drive it exactly.
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace asv {

struct Task {
  const char* name;
  uint32_t period_us;
  uint32_t budget_us;
  void (*run)(void* ctx, uint64_t now_us);
  void* ctx;
  // Bookkeeping (zero-initialised).
  uint64_t next_us;
  uint32_t runs;
  uint32_t overruns;
  uint32_t max_duration_us;
  bool last_overran;
  uint32_t max_lateness_us;  // the latest start after its slot
  bool last_late;            // the last run started > period / 10 after its slot
};

class Scheduler {
 public:
  using Clock = uint64_t (*)(void* clock_ctx);
  Scheduler(Task* tasks, size_t count, Clock clock, void* clock_ctx) : tasks_(tasks), count_(count), clock_(clock), clock_ctx_(clock_ctx) {}
  // Run every task that is due; returns how many ran.
  size_t poll();
  uint32_t total_overruns() const;
  const Task& task(size_t i) const { return tasks_[i]; }
  size_t size() const { return count_; }

 private:
  Task* tasks_;
  size_t count_;
  Clock clock_;
  void* clock_ctx_;
};

}  // namespace asv
