// Arduino-ESP32 2.0.17 HardwareSerial (declarations; see README.md).
#pragma once
#include <stddef.h>
#include <stdint.h>

class HardwareSerial {
 public:
  explicit HardwareSerial(int uart_nr);
  void begin(unsigned long baud, uint32_t config = 0x800001c, int8_t rxPin = -1, int8_t txPin = -1, bool invert = false, unsigned long timeout_ms = 20000UL,
             uint8_t rxfifo_full_thrhd = 112);
  void end(bool fullyTerminate = true);
  void updateBaudRate(unsigned long baud);
  // Before begin(): the driver's ring buffers (defaults 256 RX, 0 TX: a blocking write).
  size_t setRxBufferSize(size_t new_size);
  size_t setTxBufferSize(size_t new_size);
  int available(void);
  int availableForWrite(void);
  int peek(void);
  int read(void);
  size_t read(uint8_t* buffer, size_t size);
  size_t readBytes(uint8_t* buffer, size_t length);
  void flush(void);
  size_t write(uint8_t);
  size_t write(const uint8_t* buffer, size_t size);
  void setDebugOutput(bool);
  void setTimeout(unsigned long timeout);
};

extern HardwareSerial Serial;
extern HardwareSerial Serial1;
extern HardwareSerial Serial2;
