#include "Esp32Hal.h"

#include <ArduinoJson.h>
#include <LittleFS.h>
#include <Wire.h>

#include "Compass.h"
#include <esp_timer.h>

namespace asv {
namespace esp32 {

namespace {
SemaphoreHandle_t g_tick = nullptr;
void IRAM_ATTR on_tick(void*) {
  BaseType_t woken = pdFALSE;
  xSemaphoreGiveFromISR(g_tick, &woken);
  if (woken) portYIELD_FROM_ISR();
}
constexpr const char* kParamsPath = "/params.json";

// Read n registers from `reg` on; false if the device did not answer them all.
bool i2c_read(uint8_t reg, uint8_t* out, size_t n) {
  Wire.beginTransmission(CompassParser::kI2cAddress);
  Wire.write(reg);
  if (Wire.endTransmission(false) != 0) return false;
  if (Wire.requestFrom(static_cast<int>(CompassParser::kI2cAddress), static_cast<int>(n)) != static_cast<int>(n)) return false;
  for (size_t i = 0; i < n; ++i) out[i] = static_cast<uint8_t>(Wire.read());
  return true;
}

bool i2c_write(uint8_t reg, uint8_t value) {
  Wire.beginTransmission(CompassParser::kI2cAddress);
  Wire.write(reg);
  Wire.write(value);
  return Wire.endTransmission() == 0;
}
}  // namespace

void Esp32Hal::begin() {
  companion_->begin(board::kCompanion.baud);
  sbes_->begin(board::kEchosounder.baud, SERIAL_8N1, board::kEchosounder.rx_pin, board::kEchosounder.tx_pin);
  gnss_->begin(board::kGnss.baud, SERIAL_8N1, board::kGnss.rx_pin, board::kGnss.tx_pin);
  ledcSetup(board::kPwmLeftChannel, board::kPwmFrequencyHz, board::kPwmResolutionBits);
  ledcSetup(board::kPwmRightChannel, board::kPwmFrequencyHz, board::kPwmResolutionBits);
  ledcAttachPin(board::kPwmLeftPin, board::kPwmLeftChannel);
  ledcAttachPin(board::kPwmRightPin, board::kPwmRightChannel);
  set_pwm(1500, 1500);  // neutral before anything else runs
  Wire.begin(board::kCompassSdaPin, board::kCompassSclPin, board::kCompassI2cHz);
  uint8_t id = 0;
  delay(700);  // the BNO055 boots in about 650 ms
  compass_ = i2c_read(CompassParser::kRegChipId, &id, 1) && id == CompassParser::kChipId &&
             i2c_write(CompassParser::kRegOprMode, CompassParser::kModeNdof);  // 9-axis fusion, heading from the magnetometer
  delay(20);  // mode switch time from CONFIGMODE
  g_tick = xSemaphoreCreateBinary();
  const esp_timer_create_args_t args = {.callback = &on_tick, .arg = nullptr, .dispatch_method = ESP_TIMER_TASK, .name = "asv_tick", .skip_unhandled_events = true};
  esp_timer_handle_t timer;
  esp_timer_create(&args, &timer);
  esp_timer_start_periodic(timer, board::kLoopTickUs);
}

void Esp32Hal::wait_tick() { xSemaphoreTake(g_tick, portMAX_DELAY); }

uint64_t Esp32Hal::now_us() { return static_cast<uint64_t>(esp_timer_get_time()); }

size_t Esp32Hal::read(HardwareSerial* port, uint8_t* buf, size_t cap) {
  const int n = port->available();
  if (n <= 0) return 0;
  return port->readBytes(buf, static_cast<size_t>(n) < cap ? static_cast<size_t>(n) : cap);
}

void Esp32Hal::set_pwm(uint16_t left_us, uint16_t right_us) {
  const uint32_t period_us = 1000000 / board::kPwmFrequencyHz;
  const uint32_t full = (1u << board::kPwmResolutionBits) - 1;
  ledcWrite(board::kPwmLeftChannel, static_cast<uint32_t>(left_us) * full / period_us);
  ledcWrite(board::kPwmRightChannel, static_cast<uint32_t>(right_us) * full / period_us);
}

size_t Esp32Hal::compass_read(uint8_t* regs, size_t cap) {
  if (!compass_ || cap < CompassParser::kRegisterBytes) return 0;
  if (!i2c_read(CompassParser::kRegEulData, regs, 6) || !i2c_read(CompassParser::kRegCalibStat, regs + 6, 1)) return 0;
  return CompassParser::kRegisterBytes;
}

bool LittleFsParamStore::begin() { return LittleFS.begin(/*formatOnFail=*/true); }

bool LittleFsParamStore::load(const char* name, float* value) {
  File f = LittleFS.open(kParamsPath, "r");
  if (!f) return false;
  JsonDocument doc;
  const bool ok = !deserializeJson(doc, f) && doc[name].is<float>();
  f.close();
  if (ok) *value = doc[name].as<float>();
  return ok;
}

bool LittleFsParamStore::save(const char* name, float value) {
  JsonDocument doc;
  if (File f = LittleFS.open(kParamsPath, "r")) {
    deserializeJson(doc, f);
    f.close();
  }
  doc[name] = value;
  File tmp = LittleFS.open("/params.tmp", "w");
  if (!tmp) return false;
  const bool ok = serializeJson(doc, tmp) > 0;
  tmp.close();
  return ok && LittleFS.rename("/params.tmp", kParamsPath);  // a power cut never leaves half a file
}

}  // namespace esp32
}  // namespace asv
