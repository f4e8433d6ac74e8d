// MAVLink2 framing for the companion link, on the headers mavgen generates
// from protocol/asv.xml. Owns its parse state and its sequence/signing
// state (no mavlink globals). With a signing key set, unsigned and badly
// signed messages are rejected and counted.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "Crc.h"  // before the generated headers: their crc_accumulate
#include "asv/mavlink.h"

namespace asv {

class Link {
 public:
  Link(uint8_t system_id, uint8_t component_id);

  // 32-byte key; `timestamp` in MAVLink units (10 us since 2015-01-01), e.g. from storage.
  void set_signing_key(const uint8_t key[32], uint64_t timestamp);
  void clear_signing();
  bool signing() const { return status_.signing != nullptr; }
  const uint8_t* signing_key() const { return signing_.secret_key; }
  // The signing timestamp now (it only rises): stored so a reboot never reuses one.
  uint64_t signing_timestamp() const { return signing_.timestamp; }

  // Feed one received byte; true when `out` holds a message that passed CRC (and signature, if signing).
  bool feed(uint8_t c, mavlink_message_t* out);

  // Serialise a message packed with pack_status(&status(), ...) or finish(): returns its length.
  static size_t to_bytes(const mavlink_message_t& msg, uint8_t* buf) { return mavlink_msg_to_send_buffer(buf, &msg); }
  mavlink_status_t* tx_status() { return &tx_status_; }
  uint8_t system_id() const { return system_id_; }
  uint8_t component_id() const { return component_id_; }

  uint32_t bad_crc() const { return bad_crc_; }
  uint32_t rejected_unsigned() const { return rejected_unsigned_; }
  uint32_t rejected_bad_signature() const { return rejected_bad_signature_; }
  uint32_t received() const { return received_; }

 private:
  uint8_t system_id_, component_id_;
  mavlink_status_t status_{};     // receive
  mavlink_status_t tx_status_{};  // transmit: sequence numbers, signing
  mavlink_message_t rx_buffer_{};
  mavlink_signing_t signing_{};
  mavlink_signing_streams_t streams_{};
  uint32_t bad_crc_ = 0, rejected_unsigned_ = 0, rejected_bad_signature_ = 0, received_ = 0;
};

}  // namespace asv
