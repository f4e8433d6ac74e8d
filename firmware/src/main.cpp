// The boat's firmware entry point: wiring only (the logic is in lib/, tested on the host).
#include <Arduino.h>

#include "Esp32Hal.h"
#include "Vehicle.h"

static asv::esp32::Esp32Hal hal;
static asv::esp32::LittleFsParamStore store;
static asv::Vehicle vehicle(hal, store);

void setup() {
  hal.begin();  // neutral pulses first
  const bool store_ok = store.begin();  // the first boot formats the partition: seconds, before the watchdog
  vehicle.init(asv::esp32::Esp32Hal::reset_reason(), store_ok);
  hal.start_guard(&vehicle.guard());
  hal.start_watchdog();
}

void loop() {
  hal.wait_tick();
  vehicle.poll();
}
