// Arduino-ESP32 2.0.17 FS (declarations; see README.md).
#pragma once
#include <stddef.h>
#include <stdint.h>

#define FILE_READ "r"
#define FILE_WRITE "w"
#define FILE_APPEND "a"

namespace fs {

class File {
 public:
  size_t write(uint8_t);
  size_t write(const uint8_t* buf, size_t size);
  int available();
  int read();
  size_t read(uint8_t* buf, size_t size);
  int peek();
  void flush();
  size_t size() const;
  void close();
  operator bool() const;
};

class FS {
 public:
  File open(const char* path, const char* mode = FILE_READ, const bool create = false);
  bool exists(const char* path);
  bool remove(const char* path);
  bool rename(const char* pathFrom, const char* pathTo);
};

}  // namespace fs

using fs::File;
using fs::FS;
