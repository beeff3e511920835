#include "cutflow/core/json_writer.h"

#include <cmath>
#include <cstdio>

namespace cutflow {

void JsonWriter::before_value() {
  if (after_key_) {
    after_key_ = false;
    return;
  }
  if (!first_.empty()) {
    if (!first_.back()) os_ << ',';
    first_.back() = false;
  }
}

JsonWriter& JsonWriter::begin_object() {
  before_value();
  os_ << '{';
  first_.push_back(true);
  return *this;
}
JsonWriter& JsonWriter::end_object() {
  os_ << '}';
  first_.pop_back();
  return *this;
}
JsonWriter& JsonWriter::begin_array() {
  before_value();
  os_ << '[';
  first_.push_back(true);
  return *this;
}
JsonWriter& JsonWriter::end_array() {
  os_ << ']';
  first_.pop_back();
  return *this;
}
JsonWriter& JsonWriter::key(const std::string& k) {
  before_value();
  os_ << escape(k) << ':';
  after_key_ = true;
  return *this;
}
JsonWriter& JsonWriter::value(double x) {
  before_value();
  if (!std::isfinite(x)) {
    os_ << "null";
  } else {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", x);
    os_ << buf;
  }
  return *this;
}
JsonWriter& JsonWriter::value(long x) {
  before_value();
  os_ << x;
  return *this;
}
JsonWriter& JsonWriter::value(bool b) {
  before_value();
  os_ << (b ? "true" : "false");
  return *this;
}
JsonWriter& JsonWriter::value(const std::string& s) {
  before_value();
  os_ << escape(s);
  return *this;
}
JsonWriter& JsonWriter::raw(const std::string& json) {
  before_value();
  os_ << json;
  return *this;
}
JsonWriter& JsonWriter::null() {
  before_value();
  os_ << "null";
  return *this;
}

std::string JsonWriter::escape(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      case '\b': out += "\\b"; break;
      case '\f': out += "\\f"; break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += static_cast<char>(c);
        }
    }
  }
  return out + "\"";
}

}  // namespace cutflow
