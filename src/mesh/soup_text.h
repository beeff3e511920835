#pragma once
// Internal to the mesh readers (src/mesh/read_*.cpp): the text helpers they share and the one
// reader per format. Every reader distrusts its file: counts read from a header are bounded by
// the bytes that remain before anything is allocated, every number is checked for finiteness,
// every index for range. Any defect throws one InvalidInputError line "<file>: <defect>".

#include "polygon_soup.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/parse_number.h"

#include <cctype>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace cutflow::internal {

PolygonSoup read_obj(std::string_view data, const std::string& name);
PolygonSoup read_off(std::string_view data, const std::string& name);
/// `wanted`: scalar vertex properties to keep in soup.vertex_properties (refused if absent).
PolygonSoup read_ply(std::string_view data, const std::string& name,
                     const std::vector<std::string>& wanted);
PolygonSoup read_stl(std::string_view data, const std::string& name);

[[noreturn]] inline void fail(const std::string& name, const std::string& what) {
  throw InvalidInputError(name + ": " + what);
}

inline std::string lowercase(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

inline bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}
inline bool is_space(char c) { return is_blank(c) || c == '\n'; }

// Whole-token numbers, as everywhere (core/parse_number.h).
inline bool parse_double(std::string_view t, double& x) {
  const auto v = cutflow::parse_double(t);
  if (v) x = *v;
  return v.has_value();
}

inline bool parse_long(std::string_view t, long long& x) {
  const auto v = cutflow::parse_integer(t);
  if (v) x = *v;
  return v.has_value();
}

inline std::string quoted(std::string_view t) {
  // Garbage tokens can be huge or binary: show a short, printable prefix only.
  std::string s;
  for (char c : t.substr(0, 24)) s += (c >= 32 && c < 127) ? c : '?';
  if (t.size() > 24) s += "...";
  return "'" + s + "'";
}

/// Refuses text formats that contain control bytes: this is what random or binary data looks
/// like, and catching it up front keeps the parsers from wandering through garbage.
inline void check_text(std::string_view data, const std::string& name, const char* what) {
  long line = 1;
  for (std::size_t i = 0; i < data.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(data[i]);
    if (c == '\n') ++line;
    if ((c < 32 && !is_space(static_cast<char>(c)) && c != 0x1a) || c == 127)
      fail(name, std::string("not a valid ") + what + " file: binary byte 0x" +
                     "0123456789abcdef"[c >> 4] + "0123456789abcdef"[c & 15] + " at line " +
                     std::to_string(line));
  }
}

/// Cursor over text with line counting; tokens are whitespace-separated views.
class TextCursor {
 public:
  explicit TextCursor(std::string_view s) : p_(s.data()), end_(s.data() + s.size()) {}
  bool at_end() const { return p_ >= end_; }
  long line() const { return line_; }
  std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }
  void skip_blanks() {
    while (p_ < end_ && is_blank(*p_)) ++p_;
  }
  bool at_eol() {
    skip_blanks();
    return p_ >= end_ || *p_ == '\n';
  }
  void next_line() {
    while (p_ < end_ && *p_ != '\n') ++p_;
    if (p_ < end_) {
      ++p_;
      ++line_;
    }
  }
  /// Next token on the current line (empty at end of line).
  std::string_view token() {
    skip_blanks();
    const char* s = p_;
    while (p_ < end_ && !is_space(*p_)) ++p_;
    return {s, static_cast<std::size_t>(p_ - s)};
  }
  /// Next token across lines, skipping '#' comments when `comments` (empty at end of data).
  std::string_view any_token(bool comments) {
    for (;;) {
      while (p_ < end_ && is_space(*p_)) {
        if (*p_ == '\n') ++line_;
        ++p_;
      }
      if (comments && p_ < end_ && *p_ == '#') {
        next_line();
        continue;
      }
      return token();
    }
  }

 private:
  const char* p_;
  const char* end_;
  long line_ = 1;
};

inline std::string at_line(long line) { return "line " + std::to_string(line) + ": "; }

}  // namespace cutflow::internal
