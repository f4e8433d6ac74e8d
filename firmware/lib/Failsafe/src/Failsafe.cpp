#include "Failsafe.h"

namespace asv {

uint16_t Failsafe::evaluate(uint64_t now_us, bool armed) const {
  uint16_t flags = 0;
  if (!armed) flags |= kFsNotArmed;
  if (stale(heartbeat_us_, now_us, cfg_->heartbeat_timeout_us)) flags |= kFsHeartbeatLost;
  if (stale(command_us_, now_us, cfg_->command_timeout_us)) flags |= kFsCommandStale;
  if (stale(fix_us_, now_us, cfg_->gnss_timeout_us)) flags |= kFsGnssLost;
  if (stale(depth_us_, now_us, cfg_->sbes_timeout_us)) flags |= kFsSbesSilent;
  if (cfg_->loop_stall_ticks > 0 && consecutive_late_ >= cfg_->loop_stall_ticks) flags |= kFsLoopStall;
  return flags;
}

}  // namespace asv
