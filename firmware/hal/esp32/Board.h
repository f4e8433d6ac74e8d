// Board facts of the reference boat (ESP32 DevKit V1, PlatformIO board
// "esp32dev"): the one place pins, UARTs, baud rates and PWM channels live.
// docs/hardware.md's wiring table is checked against this file by a test.
#pragma once
#include <stddef.h>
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
constexpr int8_t kBatterySensePin = 35;  // battery through a 100k/10k divider (ADC1: works with Wi-Fi off or on)
// WIRING-TABLE-END

constexpr float kBatteryDividerRatio = 11.0f;  // (100k + 10k) / 10k: 3S-4S LiPo reads 1.0-1.5 V at the pin
constexpr float kBatteryMinPinV = 0.2f;        // below: no divider fitted (a floating or grounded pin), no voltage

// Serial driver buffers, set before begin(): the link at 921600 fills 256 B in 2.8 ms of any stall,
// and a 0 B TX buffer makes every write wait for the UART FIFO.
constexpr size_t kCompanionRxBuffer = 2048;
constexpr size_t kCompanionTxBuffer = 1024;
constexpr size_t kSensorRxBuffer = 512;
constexpr size_t kSensorTxBuffer = 256;

constexpr uint32_t kGuardPeriodUs = 10000;  // the output guard's check, in the esp_timer task
constexpr uint32_t kLoopWatchdogS = 1;      // the task watchdog on the loop task: reboots after 1 s hung

constexpr uint32_t kLoopTickMs = 1;  // the scheduler runs every FreeRTOS tick (1 kHz in Arduino-ESP32 2.0.x)

}  // namespace board
