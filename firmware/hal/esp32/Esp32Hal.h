// The ESP32 HAL: UARTs, LEDC PWM at 50 Hz, a hardware timer tick, the BNO055
// compass on I2C (register reads only; CompassParser interprets them), and the
// parameter file on LittleFS (JSON via ArduinoJson). Thin on purpose: all logic
// is in the core, tested on the host.
#pragma once
#include <Arduino.h>

#include "Board.h"
#include "Hal.h"
#include "Params.h"

namespace asv {
namespace esp32 {

class Esp32Hal : public Hal {
 public:
  void begin();
  // Block until the next hardware timer tick (1 kHz).
  void wait_tick();
  uint64_t now_us() override;
  size_t companion_read(uint8_t* buf, size_t cap) override { return read(companion_, buf, cap); }
  void companion_write(const uint8_t* buf, size_t len) override { companion_->write(buf, len); }
  size_t gnss_read(uint8_t* buf, size_t cap) override { return read(gnss_, buf, cap); }
  size_t sbes_read(uint8_t* buf, size_t cap) override { return read(sbes_, buf, cap); }
  void sbes_write(const uint8_t* buf, size_t len) override { sbes_->write(buf, len); }
  void set_pwm(uint16_t left_us, uint16_t right_us) override;
  size_t compass_read(uint8_t* regs, size_t cap) override;

 private:
  static size_t read(HardwareSerial* port, uint8_t* buf, size_t cap);
  HardwareSerial* companion_ = &Serial;
  HardwareSerial* sbes_ = &Serial1;
  HardwareSerial* gnss_ = &Serial2;
  bool compass_ = false;  // a BNO055 answered at boot
};

// Parameters in /params.json on LittleFS (ArduinoJson stays inside the HAL).
class LittleFsParamStore : public ParamStore {
 public:
  bool begin();
  bool load(const char* name, float* value) override;
  bool save(const char* name, float value) override;
};

}  // namespace esp32
}  // namespace asv
