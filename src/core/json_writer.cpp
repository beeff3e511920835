#include "cutflow/core/json_writer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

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
    // The shortest form that reads back as the same double.
    char buf[32];
    for (int precision = 15; precision <= 17; ++precision) {
      std::snprintf(buf, sizeof buf, "%.*g", precision, x);
      if (std::strtod(buf, nullptr) == x) break;
    }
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
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\b':
        out += "\\b";
        break;
      case '\f':
        out += "\\f";
        break;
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

namespace {

// Index one past the JSON string token starting at json[i] (a quote).
size_t string_token_end(const std::string& json, size_t i) {
  size_t j = i + 1;
  while (j < json.size() && json[j] != '"') j += json[j] == '\\' ? 2 : 1;
  return std::min(j + 1, json.size());
}

// Index one past the value starting at json[i] (compact JSON).
size_t value_end(const std::string& json, size_t i) {
  if (json[i] == '"') return string_token_end(json, i);
  if (json[i] != '{' && json[i] != '[') {
    while (i < json.size() && json[i] != ',' && json[i] != '}' && json[i] != ']') ++i;
    return i;
  }
  int depth = 0;
  for (size_t j = i; j < json.size(); ++j) {
    const char c = json[j];
    if (c == '"')
      j = string_token_end(json, j) - 1;
    else if (c == '{' || c == '[')
      ++depth;
    else if ((c == '}' || c == ']') && --depth == 0)
      return j + 1;
  }
  return json.size();
}

void pretty_value(const std::string& json, size_t& i, int depth, int indent, int max_depth,
                  const std::vector<std::string>& compact_keys, std::string& out) {
  auto newline = [&](int d) {
    out += '\n';
    out.append(static_cast<size_t>(d * indent), ' ');
  };
  const size_t end = value_end(json, i);
  if (depth >= max_depth) {
    out.append(json, i, end - i);
    i = end;
    return;
  }
  if (json[i] == '{' && json[i + 1] != '}') {
    // One member a line.
    out += '{';
    ++i;
    while (i < end - 1) {
      newline(depth + 1);
      const size_t k = string_token_end(json, i);  // the key
      const std::string key = json.substr(i + 1, k - i - 2);
      out.append(json, i, k - i);
      out += ':';
      i = k + 1;
      const bool compact =
          std::find(compact_keys.begin(), compact_keys.end(), key) != compact_keys.end();
      pretty_value(json, i, compact ? max_depth : depth + 1, indent, max_depth, compact_keys, out);
      if (json[i] == ',') {
        out += ',';
        ++i;
      }
    }
    newline(depth);
    out += '}';
    i = end;
    return;
  }
  if (json[i] == '[') {
    // An array of containers: one element a line, each compact; otherwise all on one line.
    bool nested = false;
    for (size_t j = i + 1; j < end - 1; j = value_end(json, j) + 1)
      if (json[j] == '{' || json[j] == '[') nested = true;
    if (nested) {
      out += '[';
      for (size_t j = i + 1; j < end - 1;) {
        const size_t e = value_end(json, j);
        if (j > i + 1) newline(depth + 1);
        out.append(json, j, e - j);
        if (json[e] == ',') out += ',';
        j = e + 1;
      }
      out += ']';
      i = end;
      return;
    }
  }
  out.append(json, i, end - i);
  i = end;
}

}  // namespace

std::string pretty_json(const std::string& json, int indent, int max_depth,
                        const std::vector<std::string>& compact_keys) {
  // Compact input is expected (JsonWriter's); whitespace outside strings is dropped first.
  std::string compact;
  compact.reserve(json.size());
  for (size_t i = 0; i < json.size(); ++i) {
    if (json[i] == '"') {
      const size_t e = string_token_end(json, i);
      compact.append(json, i, e - i);
      i = e - 1;
    } else if (json[i] != ' ' && json[i] != '\n' && json[i] != '\t' && json[i] != '\r') {
      compact += json[i];
    }
  }
  std::string out;
  size_t i = 0;
  if (!compact.empty()) pretty_value(compact, i, 0, indent, max_depth, compact_keys, out);
  return out;
}

}  // namespace cutflow
