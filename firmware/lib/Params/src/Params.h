// Named float parameters with ranges and defaults, persisted through the HAL
// (on the ESP32: a JSON file on LittleFS via ArduinoJson). Served over the
// MAVLink PARAM protocol by the Vehicle.
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace asv {

class ParamStore {
 public:
  virtual ~ParamStore() = default;
  virtual bool load(const char* name, float* value) = 0;
  virtual bool save(const char* name, float value) = 0;
};

struct ParamDef {
  const char* name;  // <= 16 characters (MAVLink param_id)
  float min;
  float max;
  float def;
};

class Params {
 public:
  static constexpr size_t kMax = 32;
  Params(const ParamDef* defs, size_t count, ParamStore* store);
  // Defaults, then stored values that are in range (out-of-range stored values are ignored).
  void load();
  size_t size() const { return count_; }
  const ParamDef& def(size_t i) const { return defs_[i]; }
  float get(size_t i) const { return values_[i]; }
  // Index of `name` (a MAVLink param_id: up to 16 chars, maybe unterminated), or -1.
  int find(const char* name, size_t max_len = 16) const;
  // Set and persist; false (and unchanged) if non-finite or out of range.
  bool set(size_t i, float value);

 private:
  const ParamDef* defs_;
  size_t count_;
  ParamStore* store_;
  float values_[kMax] = {};
};

}  // namespace asv
