#pragma once
// A small strict JSON reader for what cutflow itself writes (report.json, batch records): the
// batch command reads its children's reports with it, and report.html the run's own. Numbers are
// doubles; objects keep their key order.

#include <string>
#include <utility>
#include <vector>

namespace cutflow {

struct JsonValue {
  enum class Type { Null, Bool, Number, String, Array, Object };
  Type type = Type::Null;
  bool boolean = false;
  double number = 0;
  std::string string;
  std::vector<JsonValue> array;
  std::vector<std::pair<std::string, JsonValue>> object;

  /// The member `key` of an object, or nullptr (also when this is not an object).
  const JsonValue* find(const std::string& key) const;
  /// The number at `key` (fallback when absent or not a number).
  double number_at(const std::string& key, double fallback) const;
  /// The string at `key` (fallback when absent or not a string).
  std::string string_at(const std::string& key, const std::string& fallback) const;
};

/// Parses one JSON document (surrounding whitespace allowed). Throws InvalidInputError naming
/// `what` and the byte offset of the defect.
JsonValue parse_json(const std::string& text, const std::string& what);

}  // namespace cutflow
