// libFuzzer: arbitrary bytes into the GNSS NMEA parser (and the sentence assembler under it).
#include <stddef.h>
#include <stdint.h>

#include "Gnss.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  asv::GnssParser p;
  for (size_t i = 0; i < size; ++i) {
    if (p.feed(data[i], i + 1)) {
      const auto& f = p.fix();
      // Invariants a consumer relies on.
      if (f.has_fix() && (f.lat_e7 > 900000000 || f.lat_e7 < -900000000 || f.lon_e7 > 1800000000 || f.lon_e7 < -1800000000)) __builtin_trap();
    }
  }
  return 0;
}
