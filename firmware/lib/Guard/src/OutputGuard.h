// The thrusters' guard against a hung control loop, independent of it
// (ArduPilot Rover's failsafe_check idea). The ESP32's LEDC keeps sending the
// last pulse width in hardware, so a loop that hangs would leave the thrusters
// running: the loop marks itself alive on every scheduler pass, and a check
// called from another context (the board's esp_timer task, every 10 ms) says
// when the loop has been silent for longer than the timeout; the board then
// writes neutral itself. The loop, if it ever runs again, learns of the trip
// (take_trip) and latches a loop-stall failsafe and disarms.
//
// The two sides touch only 32-bit words (single, untorn loads and stores on
// the ESP32); time is the low 32 bits of microseconds, compared by wrapping
// difference (good for 71 minutes between calls, far more than any timeout).
#pragma once
#include <stdint.h>

namespace asv {

class OutputGuard {
 public:
  static constexpr uint32_t kDefaultTimeoutUs = 200000;  // Rover: 200 ms

  explicit OutputGuard(uint32_t timeout_us = kDefaultTimeoutUs) : timeout_us_(timeout_us) {}

  // The loop: called on every scheduler pass.
  void loop_ran(uint64_t now_us) {
    last_loop_us_ = static_cast<uint32_t>(now_us);
    started_ = 1;
  }
  // The neutral pulse the board writes when the guard trips (the loop keeps it current).
  void set_neutral_us(uint16_t neutral_us) { neutral_us_ = neutral_us; }
  uint16_t neutral_us() const { return neutral_us_; }

  // The other context: true when the outputs must be forced to neutral now.
  // Trips once per silence (the board writes neutral then; writing it again
  // on every later check is harmless and what the board does).
  bool check(uint64_t now_us);

  // The loop: whether the guard tripped since the last call, and how long the
  // loop had been silent when it did.
  bool take_trip(uint32_t* silent_us = nullptr);
  uint32_t trips() const { return trips_; }

 private:
  const uint32_t timeout_us_;
  volatile uint32_t last_loop_us_ = 0;
  volatile uint32_t started_ = 0;
  volatile uint32_t tripped_ = 0;  // set by check, cleared by take_trip
  volatile uint32_t silent_us_ = 0;
  volatile uint32_t trips_ = 0;
  volatile uint16_t neutral_us_ = 1500;
};

}  // namespace asv
