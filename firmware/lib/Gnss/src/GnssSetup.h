// Bringing a GNSS receiver to what the boat needs (NMEA GGA + RMC at 115200
// baud, 5 fixes a second) when it arrives at its factory settings (a u-blox
// M8 talks 9600 baud at 1 Hz, an M9 38400): while disarmed, a receiver whose
// bytes do not parse as NMEA is tried at the other common baud rates; once
// found, a u-blox is told over UBX to switch its UART to 115200 (CFG-PRT) and
// to measure at 5 Hz (CFG-RATE), not saved to its flash (it is told again at
// every boot). A receiver that is not a u-blox ignores UBX and stays as it
// is; the arming checks then say why it is not good enough. Never while armed.
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace asv {

class GnssSetup {
 public:
  static constexpr uint32_t kTargetBaud = 115200;
  static constexpr size_t kBaudCount = 5;
  static constexpr uint32_t kBauds[kBaudCount] = {115200, 9600, 38400, 57600, 230400};
  static constexpr uint32_t kWantIntervalUs = 200000;  // 5 Hz

  struct Action {
    bool send_port_config = false;  // UBX CFG-PRT (UART1 -> kTargetBaud) at the current baud, first
    uint32_t set_baud = 0;          // then our UART to this baud (0: unchanged)
    bool send_rate = false;         // UBX CFG-RATE (measure every 200 ms)
    const char* note = nullptr;     // for a STATUSTEXT
  };

  // What to do after a window of the receiver's bytes: whether NMEA parsed in
  // it, the fix interval measured (0: none yet), whether the boat is armed and
  // whether the board can change its UART's baud rate at all.
  Action on_window(bool nmea, uint32_t fix_interval_us, bool armed, bool can_set_baud);
  uint32_t baud() const { return kBauds[baud_index_]; }

  // The UBX frames; each returns its length or 0 if cap is too small.
  static size_t build_cfg_prt(uint32_t baud, uint8_t* out, size_t cap);
  static size_t build_cfg_rate(uint16_t meas_ms, uint8_t* out, size_t cap);

 private:
  size_t baud_index_ = 0;
  bool port_sent_ = false, rate_sent_ = false;
  uint8_t tried_ = 0;  // bauds tried without NMEA in a row
};

}  // namespace asv
