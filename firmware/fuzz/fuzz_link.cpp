// libFuzzer: arbitrary bytes into the MAVLink2 link, unsigned and with a signing key.
#include <stddef.h>
#include <stdint.h>

#include "Link.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const uint8_t key[32] = {1, 2, 3};
  asv::Link plain(1, 1), signed_link(1, 1);
  signed_link.set_signing_key(key, 0);
  mavlink_message_t msg;
  for (size_t i = 0; i < size; ++i) {
    if (plain.feed(data[i], &msg) && msg.len > MAVLINK_MAX_PAYLOAD_LEN) __builtin_trap();
    signed_link.feed(data[i], &msg);
  }
  return 0;
}
