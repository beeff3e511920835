#pragma once
/// \file json_writer.h
/// \brief A small streaming JSON writer (objects, arrays, numbers, strings), so reports are
/// always well-formed: commas and escapes are handled here, never by hand.

#include <sstream>
#include <string>
#include <vector>

namespace cutflow {

class JsonWriter {
 public:
  JsonWriter& begin_object();
  JsonWriter& end_object();
  JsonWriter& begin_array();
  JsonWriter& end_array();
  JsonWriter& key(const std::string& k);
  JsonWriter& value(double x);  ///< non-finite numbers are written as null
  JsonWriter& value(long x);
  JsonWriter& value(int x) { return value(static_cast<long>(x)); }
  JsonWriter& value(bool b);
  JsonWriter& value(const std::string& s);
  JsonWriter& value(const char* s) { return value(std::string(s)); }
  JsonWriter& raw(const std::string& json);  ///< an already serialized JSON value
  JsonWriter& null();
  template <class T>
  JsonWriter& field(const std::string& k, const T& v) {
    key(k);
    return value(v);
  }
  std::string str() const { return os_.str(); }
  static std::string escape(const std::string& s);

 private:
  void before_value();
  std::ostringstream os_;
  std::vector<bool> first_;  // per open container: no element written yet
  bool after_key_ = false;
};

/// \brief Re-indents JSON for people: one object member a line (`"key":value`, no space, so
/// `"key":value` substrings stay searchable; `indent` spaces per level); an array of objects or
/// arrays gets one compact element a line, any other array stays on one line. Containers
/// nested `max_depth` deep or more, and the values of `compact_keys`, stay compact on one line.
/// Values and member order are unchanged.
std::string pretty_json(const std::string& json, int indent = 2, int max_depth = 1000,
                        const std::vector<std::string>& compact_keys = {});

}  // namespace cutflow
