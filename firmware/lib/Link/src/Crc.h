// MAVLink's frame checksum (CRC-16/MCRF4XX, the X.25 CRC) from a 512-byte
// table instead of the bit arithmetic in mavgen's checksum.h: about half the
// instructions per byte, and every frame the firmware sends or receives goes
// through it (a quarter of a control period's work). The generated headers
// take this definition through their HAVE_CRC_ACCUMULATE hook; include this
// before any of them (Link.h does). The golden frames check it byte for byte.
#pragma once
#include <stdint.h>

namespace asv {
namespace crc_detail {
struct Table {
  uint16_t v[256];
};
constexpr Table make_table() {
  Table t{};
  for (int i = 0; i < 256; ++i) {
    uint16_t c = static_cast<uint16_t>(i);
    for (int k = 0; k < 8; ++k) c = static_cast<uint16_t>((c & 1) ? (c >> 1) ^ 0x8408 : (c >> 1));  // 0x1021 reflected
    t.v[i] = c;
  }
  return t;
}
inline constexpr Table kTable = make_table();
}  // namespace crc_detail
}  // namespace asv

#define HAVE_CRC_ACCUMULATE
static inline void crc_accumulate(uint8_t data, uint16_t* crcAccum) {
  *crcAccum = static_cast<uint16_t>((*crcAccum >> 8) ^ asv::crc_detail::kTable.v[(*crcAccum ^ data) & 0xFF]);
}
