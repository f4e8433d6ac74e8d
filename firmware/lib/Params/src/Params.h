// Named float parameters with ranges and defaults, persisted through the HAL
// (on the ESP32: a JSON file on LittleFS via ArduinoJson). Served over the
// MAVLink PARAM protocol by the Vehicle.
//
// A set() takes effect at once but is only marked for storage: writing flash
// stalls the whole chip for tens of milliseconds (the cache is off), so the
// Vehicle persists marked values one at a time while disarmed (persist_one).
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace asv {

class ParamStore {
 public:
  virtual ~ParamStore() = default;
  virtual bool load(const char* name, float* value) = 0;
  virtual bool save(const char* name, float value) = 0;
  // The MAVLink signing key and its last timestamp (false: none stored / not kept).
  virtual bool load_key(uint8_t key[32], uint64_t* timestamp) {
    (void)key;
    (void)timestamp;
    return false;
  }
  virtual bool save_key(const uint8_t key[32], uint64_t timestamp) {
    (void)key;
    (void)timestamp;
    return false;
  }
  virtual bool erase_key() { return false; }
};

struct ParamDef {
  const char* name;  // <= 16 characters (MAVLink param_id)
  float min;
  float max;
  float def;
  bool while_armed;  // may be changed while armed (safety parameters may not)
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
  // Set and mark for storage; false (and unchanged) if non-finite or out of range.
  bool set(size_t i, float value);
  // Whether `value` is in parameter i's range (and finite).
  bool in_range(size_t i, float value) const;
  // Every value back to its default (marked for storage).
  void reset_to_defaults();
  bool dirty() const { return dirty_ != 0; }
  // Write the first marked value to the store. Returns the index written, -1
  // when nothing was marked, or -2 - index when the store refused it (it
  // stays marked, to be tried again).
  int persist_one();
  const float* values() const { return values_; }

 private:
  const ParamDef* defs_;
  size_t count_;
  ParamStore* store_;
  float values_[kMax] = {};
  uint32_t dirty_ = 0;  // bit i: values_[i] not yet in the store
};

}  // namespace asv
