#include "Esp32Hal.h"

#include <ArduinoJson.h>
#include <LittleFS.h>
#include <Wire.h>
#include <esp_log.h>
#include <esp_system.h>
#include <esp_task_wdt.h>
#include <esp_timer.h>

#include "Compass.h"

namespace asv {
namespace esp32 {

namespace {
constexpr const char* kParamsPath = "/params.json";
constexpr const char* kKeyPath = "/signing.key";
constexpr uint16_t kI2cTimeoutMs = 5;           // a stuck bus costs 5 ms, not the default 50

OutputGuard* g_guard = nullptr;

// The esp_timer task (task context, not an ISR): the loop's independence from itself.
void guard_check(void*) {
  OutputGuard* g = g_guard;
  if (g && g->check(static_cast<uint64_t>(esp_timer_get_time()))) Esp32Hal::write_pwm(g->neutral_us(), g->neutral_us());
}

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

void hex(const uint8_t* in, size_t n, char* out) {
  static const char digits[] = "0123456789abcdef";
  for (size_t i = 0; i < n; ++i) {
    out[2 * i] = digits[in[i] >> 4];
    out[2 * i + 1] = digits[in[i] & 15];
  }
}

int nibble(char c) { return c >= '0' && c <= '9' ? c - '0' : (c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1); }
}  // namespace

void Esp32Hal::begin() {
  // The companion link is UART0, which the ROM, the IDF and the Arduino core also print on:
  // silence what the firmware can (the ROM's boot banner needs GPIO15 low at reset, docs/hardware.md).
  esp_log_level_set("*", ESP_LOG_NONE);
  companion_->setRxBufferSize(board::kCompanionRxBuffer);
  companion_->setTxBufferSize(board::kCompanionTxBuffer);
  companion_->begin(board::kCompanion.baud);
  companion_->setDebugOutput(false);
  sbes_->setRxBufferSize(board::kSensorRxBuffer);
  sbes_->setTxBufferSize(board::kSensorTxBuffer);
  sbes_->begin(board::kEchosounder.baud, SERIAL_8N1, board::kEchosounder.rx_pin, board::kEchosounder.tx_pin);
  gnss_->setRxBufferSize(board::kSensorRxBuffer);
  gnss_->setTxBufferSize(board::kSensorTxBuffer);
  gnss_->begin(board::kGnss.baud, SERIAL_8N1, board::kGnss.rx_pin, board::kGnss.tx_pin);
  ledcSetup(board::kPwmLeftChannel, board::kPwmFrequencyHz, board::kPwmResolutionBits);
  ledcSetup(board::kPwmRightChannel, board::kPwmFrequencyHz, board::kPwmResolutionBits);
  ledcAttachPin(board::kPwmLeftPin, board::kPwmLeftChannel);
  ledcAttachPin(board::kPwmRightPin, board::kPwmRightChannel);
  write_pwm(1500, 1500);  // neutral before anything else runs
  analogSetPinAttenuation(board::kBatterySensePin, ADC_11db);
  Wire.begin(board::kCompassSdaPin, board::kCompassSclPin, board::kCompassI2cHz);
  Wire.setTimeOut(kI2cTimeoutMs);
  delay(700);  // the BNO055 boots in about 650 ms (the driver probes it on the first compass tick)
  last_wake_ = xTaskGetTickCount();
}

void Esp32Hal::start_guard(OutputGuard* guard) {
  g_guard = guard;
  const esp_timer_create_args_t args = {.callback = &guard_check, .arg = nullptr, .dispatch_method = ESP_TIMER_TASK, .name = "asv_guard", .skip_unhandled_events = true};
  esp_timer_handle_t timer;
  // A guard that did not start is no guard: abort (and reboot) rather than run without it.
  ESP_ERROR_CHECK(esp_timer_create(&args, &timer));
  ESP_ERROR_CHECK(esp_timer_start_periodic(timer, board::kGuardPeriodUs));
}

void Esp32Hal::start_watchdog() {
  // IDF 4.4: on the running task watchdog this sets the timeout and the panic (reboot) on expiry;
  // enableLoopWDT subscribes the loop task, which Arduino feeds after every loop().
  ESP_ERROR_CHECK(esp_task_wdt_init(board::kLoopWatchdogS, true));
  enableLoopWDT();
}

void Esp32Hal::wait_tick() { vTaskDelayUntil(&last_wake_, pdMS_TO_TICKS(board::kLoopTickMs)); }

uint64_t Esp32Hal::now_us() { return static_cast<uint64_t>(esp_timer_get_time()); }

size_t Esp32Hal::read(HardwareSerial* port, uint8_t* buf, size_t cap) {
  const int n = port->available();
  if (n <= 0) return 0;
  return port->read(buf, static_cast<size_t>(n) < cap ? static_cast<size_t>(n) : cap);  // read(): no timeout, unlike readBytes
}

void Esp32Hal::write(HardwareSerial* port, const uint8_t* buf, size_t len) {
  const int room = port->availableForWrite();
  if (room < 0 || static_cast<size_t>(room) < len) {  // never wait for the UART: drop the message, count it
    tx_dropped_ += static_cast<uint32_t>(len);
    return;
  }
  port->write(buf, len);
}

bool Esp32Hal::gnss_set_baud(uint32_t baud) {
  gnss_->flush();  // a UBX message still in the FIFO goes out at the old rate first (disarmed only: it may wait ~30 ms)
  gnss_->updateBaudRate(baud);
  return true;
}

void Esp32Hal::write_pwm(uint16_t left_us, uint16_t right_us) {
  const uint32_t period_us = 1000000 / board::kPwmFrequencyHz;
  const uint32_t full = (1u << board::kPwmResolutionBits) - 1;
  ledcWrite(board::kPwmLeftChannel, static_cast<uint32_t>(left_us) * full / period_us);
  ledcWrite(board::kPwmRightChannel, static_cast<uint32_t>(right_us) * full / period_us);
}

void Esp32Hal::set_pwm(uint16_t left_us, uint16_t right_us) { write_pwm(left_us, right_us); }

size_t Esp32Hal::compass_read(uint8_t* regs, size_t cap) { return compass_.read(bus_, now_us(), regs, cap); }

bool Esp32Hal::WireRegisters::read(uint8_t reg, uint8_t* out, size_t n) { return i2c_read(reg, out, n); }
bool Esp32Hal::WireRegisters::write(uint8_t reg, uint8_t value) { return i2c_write(reg, value); }

float Esp32Hal::battery_v() {
  const float pin_v = static_cast<float>(analogReadMilliVolts(board::kBatterySensePin)) * 0.001f;
  return pin_v < board::kBatteryMinPinV ? NAN : pin_v * board::kBatteryDividerRatio;
}

const char* Esp32Hal::reset_reason() {
  switch (esp_reset_reason()) {
    case ESP_RST_POWERON: return "power on";
    case ESP_RST_EXT: return "reset pin";
    case ESP_RST_SW: return "software";
    case ESP_RST_PANIC: return "panic";
    case ESP_RST_INT_WDT: return "interrupt watchdog";
    case ESP_RST_TASK_WDT: return "task watchdog (loop hung)";
    case ESP_RST_WDT: return "watchdog";
    case ESP_RST_DEEPSLEEP: return "deep sleep";
    case ESP_RST_BROWNOUT: return "brown-out";
    case ESP_RST_SDIO: return "SDIO";
    default: return "unknown";
  }
}

bool LittleFsParamStore::begin() {
  mounted_ = LittleFS.begin(/*formatOnFail=*/true);
  return mounted_;
}

bool LittleFsParamStore::load(const char* name, float* value) {
  if (!mounted_) return false;
  File f = LittleFS.open(kParamsPath, FILE_READ);
  if (!f) return false;
  JsonDocument doc;
  const bool ok = !deserializeJson(doc, f) && doc[name].is<float>();
  f.close();
  if (ok) *value = doc[name].as<float>();
  return ok;
}

bool LittleFsParamStore::save(const char* name, float value) {
  if (!mounted_) return false;
  JsonDocument doc;
  if (File f = LittleFS.open(kParamsPath, FILE_READ)) {
    const bool unreadable = static_cast<bool>(deserializeJson(doc, f));
    f.close();
    if (unreadable) return false;  // never replace a file it cannot read with a one-key file
  }
  doc[name] = value;
  File tmp = LittleFS.open("/params.tmp", FILE_WRITE);
  if (!tmp) return false;
  const bool ok = serializeJson(doc, tmp) > 0;
  tmp.close();
  return ok && LittleFS.rename("/params.tmp", kParamsPath);
}

// /signing.key: 64 hex digits of key, a space, 16 hex digits of timestamp.
bool LittleFsParamStore::load_key(uint8_t key[32], uint64_t* timestamp) {
  if (!mounted_) return false;
  File f = LittleFS.open(kKeyPath, FILE_READ);
  if (!f) return false;
  uint8_t text[81] = {};
  const size_t n = f.read(text, sizeof text);
  f.close();
  if (n != sizeof text || text[64] != ' ') return false;
  for (size_t i = 0; i < 32; ++i) {
    const int hi = nibble(static_cast<char>(text[2 * i])), lo = nibble(static_cast<char>(text[2 * i + 1]));
    if (hi < 0 || lo < 0) return false;
    key[i] = static_cast<uint8_t>(hi << 4 | lo);
  }
  uint64_t ts = 0;
  for (size_t i = 65; i < 81; ++i) {
    const int d = nibble(static_cast<char>(text[i]));
    if (d < 0) return false;
    ts = ts << 4 | static_cast<uint64_t>(d);
  }
  *timestamp = ts;
  return true;
}

bool LittleFsParamStore::save_key(const uint8_t key[32], uint64_t timestamp) {
  if (!mounted_) return false;
  char text[81];
  hex(key, 32, text);
  text[64] = ' ';
  for (int i = 0; i < 16; ++i) text[65 + i] = "0123456789abcdef"[(timestamp >> (60 - 4 * i)) & 15];
  File tmp = LittleFS.open("/signing.tmp", FILE_WRITE);
  if (!tmp) return false;
  const bool ok = tmp.write(reinterpret_cast<const uint8_t*>(text), sizeof text) == sizeof text;
  tmp.close();
  return ok && LittleFS.rename("/signing.tmp", kKeyPath);
}

bool LittleFsParamStore::erase_key() { return mounted_ && (!LittleFS.exists(kKeyPath) || LittleFS.remove(kKeyPath)); }

}  // namespace esp32
}  // namespace asv
