#include "Params.h"

#include <math.h>
#include <string.h>

namespace asv {

Params::Params(const ParamDef* defs, size_t count, ParamStore* store) : defs_(defs), count_(count > kMax ? kMax : count), store_(store) {
  for (size_t i = 0; i < count_; ++i) values_[i] = defs_[i].def;
}

void Params::load() {
  for (size_t i = 0; i < count_; ++i) {
    values_[i] = defs_[i].def;
    float v;
    if (store_ && store_->load(defs_[i].name, &v) && isfinite(v) && v >= defs_[i].min && v <= defs_[i].max) values_[i] = v;
  }
}

int Params::find(const char* name, size_t max_len) const {
  for (size_t i = 0; i < count_; ++i) {
    if (strncmp(defs_[i].name, name, max_len) == 0 && (strlen(defs_[i].name) >= max_len || name[strlen(defs_[i].name)] == '\0')) return static_cast<int>(i);
  }
  return -1;
}

bool Params::in_range(size_t i, float value) const { return i < count_ && isfinite(value) && value >= defs_[i].min && value <= defs_[i].max; }

bool Params::set(size_t i, float value) {
  if (!in_range(i, value)) return false;
  if (values_[i] != value) dirty_ |= 1u << i;
  values_[i] = value;
  return true;
}

void Params::reset_to_defaults() {
  for (size_t i = 0; i < count_; ++i) {
    values_[i] = defs_[i].def;
    dirty_ |= 1u << i;
  }
}

int Params::persist_one() {
  for (size_t i = 0; i < count_; ++i) {
    if (!(dirty_ & (1u << i))) continue;
    if (!store_ || !store_->save(defs_[i].name, values_[i])) return -2 - static_cast<int>(i);
    dirty_ &= ~(1u << i);
    return static_cast<int>(i);
  }
  return -1;
}

}  // namespace asv
