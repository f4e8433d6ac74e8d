// The one hardware seam. The ESP32 HAL (firmware/hal/esp32) and the POSIX
// SITL HAL (firmware/sitl) implement it; the core never sees a board.
#pragma once
#include <math.h>
#include <stddef.h>
#include <stdint.h>

namespace asv {

class Hal {
 public:
  virtual ~Hal() = default;
  virtual uint64_t now_us() = 0;
  // Non-blocking reads return how many bytes were read (0: none waiting).
  virtual size_t companion_read(uint8_t* buf, size_t cap) = 0;
  virtual void companion_write(const uint8_t* buf, size_t len) = 0;
  virtual size_t gnss_read(uint8_t* buf, size_t cap) = 0;
  // To the GNSS receiver (its configuration); and its UART's baud rate (false:
  // this board cannot change it, so no baud rates are tried).
  virtual void gnss_write(const uint8_t* buf, size_t len) {
    (void)buf;
    (void)len;
  }
  virtual bool gnss_set_baud(uint32_t baud) {
    (void)baud;
    return false;
  }
  // Whether gnss_set_baud works here (asked before trying baud rates).
  virtual bool gnss_can_set_baud() const { return false; }
  virtual size_t sbes_read(uint8_t* buf, size_t cap) = 0;
  virtual void sbes_write(const uint8_t* buf, size_t len) = 0;
  virtual void set_pwm(uint16_t left_us, uint16_t right_us) = 0;
  // The compass's register block (CompassParser's layout) into regs; 0 when
  // the boat has no compass or the bus did not answer.
  virtual size_t compass_read(uint8_t* regs, size_t cap) {
    (void)regs;
    (void)cap;
    return 0;
  }
  // The battery's voltage (NaN: no sense divider fitted).
  virtual float battery_v() { return NAN; }
  // A change on the board worth telling the companion (a sensor found, lost
  // or reset), once, as a STATUSTEXT; nullptr: none.
  virtual const char* take_note() { return nullptr; }
  // Bytes to the companion dropped because the UART's buffer was full (a write never waits).
  virtual uint32_t link_tx_dropped() const { return 0; }
};

}  // namespace asv
