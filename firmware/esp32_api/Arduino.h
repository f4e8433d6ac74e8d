// Arduino-ESP32 2.0.17 API subset (declarations; see README.md).
#pragma once
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "esp_err.h"
#include "esp_system.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"

// Arduino.h's macros, which a board layer must survive.
#define HIGH 0x1
#define LOW 0x0
#define INPUT 0x01
#define OUTPUT 0x03
#define CHANGE 0x03
#define DEFAULT 1
#define bit(b) (1UL << (b))
#define IRAM_ATTR __attribute__((section(".iram1")))
#define SERIAL_8N1 0x800001c

typedef bool boolean;
typedef uint8_t byte;
typedef uint16_t word;

void delay(uint32_t ms);
unsigned long millis();
unsigned long micros();
void pinMode(uint8_t pin, uint8_t mode);

// esp32-hal-ledc.h (2.x: channels; 3.x replaced these with pin-based calls)
double ledcSetup(uint8_t channel, double freq, uint8_t resolution_bits);
void ledcWrite(uint8_t channel, uint32_t duty);
void ledcAttachPin(uint8_t pin, uint8_t channel);
void ledcDetachPin(uint8_t pin);

// esp32-hal-adc.h
typedef enum { ADC_0db, ADC_2_5db, ADC_6db, ADC_11db } adc_attenuation_t;
uint32_t analogReadMilliVolts(uint8_t pin);
void analogSetPinAttenuation(uint8_t pin, adc_attenuation_t attenuation);

// esp32-hal.h: the loop task's watchdog (fed after every loop())
void enableLoopWDT();
void disableLoopWDT();
void feedLoopWDT();

#include "HardwareSerial.h"
