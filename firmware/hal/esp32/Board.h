// Board facts of the reference boat (ESP32 DevKit V1, PlatformIO board
// "esp32dev"): the one place pins, UARTs, baud rates and PWM channels live.
// docs/hardware.md's wiring table is checked against this file by a test.
#pragma once
#include <stdint.h>

namespace board {

// name, UART, RX pin, TX pin, baud
struct UartPins {
  const char* name;
  uint8_t uart;
  int8_t rx_pin;
  int8_t tx_pin;
  uint32_t baud;
};

// WIRING-TABLE-BEGIN
constexpr UartPins kCompanion = {"companion (Raspberry Pi, USB)", 0, 3, 1, 921600};
constexpr UartPins kEchosounder = {"echosounder (Ping1D or NMEA)", 1, 25, 26, 115200};
constexpr UartPins kGnss = {"GNSS receiver (NMEA)", 2, 16, 17, 115200};
constexpr int8_t kPwmLeftPin = 18;   // left thruster ESC signal
constexpr int8_t kPwmRightPin = 19;  // right thruster ESC signal
constexpr uint8_t kPwmLeftChannel = 0;
constexpr uint8_t kPwmRightChannel = 1;
constexpr uint32_t kPwmFrequencyHz = 50;
constexpr uint8_t kPwmResolutionBits = 16;
constexpr int8_t kCompassSdaPin = 21;  // BNO055 compass, I2C (the ESP32's default pins)
constexpr int8_t kCompassSclPin = 22;
constexpr uint32_t kCompassI2cHz = 400000;
// WIRING-TABLE-END

constexpr uint32_t kLoopTickUs = 1000;  // hardware timer: the scheduler runs every millisecond

}  // namespace board
