#include "Link.h"

#include <string.h>

namespace asv {

Link::Link(uint8_t system_id, uint8_t component_id) : system_id_(system_id), component_id_(component_id) {}

void Link::set_signing_key(const uint8_t key[32], uint64_t timestamp) {
  memset(&signing_, 0, sizeof signing_);
  memset(&streams_, 0, sizeof streams_);
  memcpy(signing_.secret_key, key, 32);
  signing_.timestamp = timestamp;
  signing_.link_id = 0;
  signing_.flags = MAVLINK_SIGNING_FLAG_SIGN_OUTGOING;
  signing_.accept_unsigned_callback = nullptr;  // nothing unsigned is accepted
  status_.signing = &signing_;
  status_.signing_streams = &streams_;
  tx_status_.signing = &signing_;
  tx_status_.signing_streams = &streams_;
}

void Link::clear_signing() {
  status_.signing = nullptr;
  status_.signing_streams = nullptr;
  tx_status_.signing = nullptr;
  tx_status_.signing_streams = nullptr;
}

bool Link::feed(uint8_t c, mavlink_message_t* out) {
  mavlink_status_t r_status;
  const uint8_t res = mavlink_frame_char_buffer(&rx_buffer_, &status_, c, out, &r_status);
  switch (res) {
    case MAVLINK_FRAMING_OK:
      received_++;
      return true;
    case MAVLINK_FRAMING_BAD_CRC:
      bad_crc_++;
      return false;
    case MAVLINK_FRAMING_BAD_SIGNATURE:
      if (out->incompat_flags & MAVLINK_IFLAG_SIGNED) {
        rejected_bad_signature_++;
      } else {
        rejected_unsigned_++;
      }
      return false;
    default:
      return false;
  }
}

}  // namespace asv
