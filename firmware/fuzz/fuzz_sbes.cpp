// libFuzzer: arbitrary bytes into the Ping (BR) and NMEA depth parsers; byte
// values also drive the clock so the inter-byte gap logic is exercised.
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "Sbes.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  asv::PingParser ping;
  asv::NmeaDepthParser nmea;
  asv::SbesSchedule schedule(100000);
  uint64_t t = 1;
  for (size_t i = 0; i < size; ++i) {
    t += (data[i] & 0x0f) * 700;
    if (ping.feed(data[i], t)) {
      // A reading has a depth >= 0, or no bottom and no depth (NaN, confidence 0).
      const auto& r = ping.reading();
      if ((r.bottom ? !(r.depth_m >= 0.0f) : !isnan(r.depth_m)) || r.confidence > 100 || (!r.bottom && r.confidence != 0)) __builtin_trap();
      schedule.take_fresh(ping.reading(), t);
    }
    if (nmea.feed(data[i], t) && (nmea.reading().bottom ? !(nmea.reading().depth_m >= 0.0f) : !isnan(nmea.reading().depth_m))) __builtin_trap();
  }
  return 0;
}
