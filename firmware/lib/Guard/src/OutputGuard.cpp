#include "OutputGuard.h"

namespace asv {

bool OutputGuard::check(uint64_t now_us) {
  if (!started_) return false;  // before the loop's first pass the board holds neutral itself
  const uint32_t silent = static_cast<uint32_t>(now_us) - last_loop_us_;
  if (silent <= timeout_us_) return false;
  if (!tripped_) {
    silent_us_ = silent;
    trips_ = trips_ + 1;
    tripped_ = 1;
  }
  return true;
}

bool OutputGuard::take_trip(uint32_t* silent_us) {
  if (!tripped_) return false;
  if (silent_us) *silent_us = silent_us_;
  tripped_ = 0;
  return true;
}

}  // namespace asv
