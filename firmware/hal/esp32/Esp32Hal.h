// The ESP32 HAL: UARTs with sized driver buffers and non-blocking writes, LEDC
// PWM at 50 Hz, the 1 kHz FreeRTOS tick, the output guard's timer and the loop
// watchdog, the BNO055 compass on I2C (register reads only; CompassParser
// interprets them), the battery divider on an ADC pin, and the parameter file
// and signing key on LittleFS (JSON via ArduinoJson). Thin on purpose: all
// logic is in the core, tested on the host; this file is compiled on every
// `make test` against firmware/esp32_api (the Arduino-ESP32 2.0.17 API).
#pragma once
#include <Arduino.h>

#include "Board.h"
#include "Bno055.h"
#include "Hal.h"
#include "OutputGuard.h"
#include "Params.h"

namespace asv {
namespace esp32 {

class Esp32Hal : public Hal {
 public:
  void begin();
  // The output guard, checked every board::kGuardPeriodUs from the esp_timer
  // task (priority 22, independent of the loop task); and the task watchdog on
  // the loop task (a hung loop reboots). Call after the slow parts of setup().
  void start_guard(OutputGuard* guard);
  void start_watchdog();
  // Block until the next 1 ms tick (vTaskDelayUntil: the loop keeps its phase).
  void wait_tick();
  uint64_t now_us() override;
  size_t companion_read(uint8_t* buf, size_t cap) override { return read(companion_, buf, cap); }
  void companion_write(const uint8_t* buf, size_t len) override { write(companion_, buf, len); }
  size_t gnss_read(uint8_t* buf, size_t cap) override { return read(gnss_, buf, cap); }
  void gnss_write(const uint8_t* buf, size_t len) override { write(gnss_, buf, len); }
  bool gnss_set_baud(uint32_t baud) override;
  bool gnss_can_set_baud() const override { return true; }
  size_t sbes_read(uint8_t* buf, size_t cap) override { return read(sbes_, buf, cap); }
  void sbes_write(const uint8_t* buf, size_t len) override { write(sbes_, buf, len); }
  void set_pwm(uint16_t left_us, uint16_t right_us) override;
  size_t compass_read(uint8_t* regs, size_t cap) override;
  float battery_v() override;
  const char* take_note() override { return compass_.take_note(); }
  // Bytes a full TX buffer made us drop (a write never blocks the loop), in SYS_STATUS errors_count2.
  uint32_t link_tx_dropped() const override { return tx_dropped_; }

  // Why the chip last reset, in words (for the boot STATUSTEXT).
  static const char* reset_reason();
  // PWM straight to the LEDC channels (also from the guard's timer context).
  static void write_pwm(uint16_t left_us, uint16_t right_us);

 private:
  static size_t read(HardwareSerial* port, uint8_t* buf, size_t cap);
  void write(HardwareSerial* port, const uint8_t* buf, size_t len);
  HardwareSerial* companion_ = &Serial;
  HardwareSerial* sbes_ = &Serial1;
  HardwareSerial* gnss_ = &Serial2;
  // The BNO055 on Wire (Bno055.h: probe, mode check, recovery, in the core).
  struct WireRegisters : I2cRegisters {
    bool read(uint8_t reg, uint8_t* out, size_t n) override;
    bool write(uint8_t reg, uint8_t value) override;
  } bus_;
  Bno055 compass_;
  uint32_t tx_dropped_ = 0;
  TickType_t last_wake_ = 0;
};

// Parameters in /params.json and the signing key in /signing.key on LittleFS
// (ArduinoJson stays inside the HAL). Every write goes to a temporary file
// renamed over the old one: a power cut never leaves half a file.
class LittleFsParamStore : public ParamStore {
 public:
  bool begin();
  bool load(const char* name, float* value) override;
  bool save(const char* name, float value) override;
  bool load_key(uint8_t key[32], uint64_t* timestamp) override;
  bool save_key(const uint8_t key[32], uint64_t timestamp) override;
  bool erase_key() override;

 private:
  bool mounted_ = false;
};

}  // namespace esp32
}  // namespace asv
