// The boat's firmware entry point: wiring only (the logic is in lib/, tested on the host).
#include <Arduino.h>

#include "Esp32Hal.h"
#include "Vehicle.h"

static asv::esp32::Esp32Hal hal;
static asv::esp32::LittleFsParamStore store;
static asv::Vehicle vehicle(hal, store);

void setup() {
  hal.begin();
  store.begin();
  vehicle.init();
}

void loop() {
  hal.wait_tick();
  vehicle.poll();
}
