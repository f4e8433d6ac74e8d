// ArduinoJson 7 API subset (declarations; see README.md): the calls the
// parameter store makes, with v7's names (JsonDocument is elastic; no
// StaticJsonDocument/DynamicJsonDocument, which 7 deprecates).
#pragma once
#include <stddef.h>
#include <stdint.h>

class DeserializationError {
 public:
  enum Code { Ok, EmptyInput, IncompleteInput, InvalidInput, NoMemory, TooDeep };
  explicit operator bool() const;  // true: an error
  Code code() const;
  const char* c_str() const;
};

class JsonVariant {
 public:
  template <typename T>
  bool is() const;
  template <typename T>
  T as() const;
  JsonVariant operator[](const char* key) const;
  template <typename T>
  JsonVariant& operator=(const T& value);
};

class JsonDocument {
 public:
  JsonDocument();
  JsonVariant operator[](const char* key);
  bool containsKey(const char* key) const;
  void remove(const char* key);
  void clear();
  bool overflowed() const;
};

template <typename TReader>
DeserializationError deserializeJson(JsonDocument& doc, TReader& input);
template <typename TWriter>
size_t serializeJson(const JsonDocument& doc, TWriter& output);
