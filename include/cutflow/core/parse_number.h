#pragma once
/// \file parse_number.h
/// \brief The one number parser for option values, init specs and data files.
///
/// Locale-independent (std::from_chars), whole-token only: "1.5x", "" and " 1" are rejected.
/// A leading '+' is accepted. "inf" and "nan" parse; callers decide whether they may.

#include <charconv>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace cutflow {

namespace detail {
template <class T>
std::optional<T> parse_whole(std::string_view text) {
  if (!text.empty() && text[0] == '+') {
    text.remove_prefix(1);
    if (!text.empty() && text[0] == '-') return std::nullopt;  // "+-1"
  }
  if (text.empty()) return std::nullopt;
  T x{};
  const auto r = std::from_chars(text.data(), text.data() + text.size(), x);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size()) return std::nullopt;
  return x;
}
}  // namespace detail

/// \brief All of `text` as a double, or nullopt.
inline std::optional<double> parse_double(std::string_view text) {
  return detail::parse_whole<double>(text);
}

/// \brief All of `text` as a decimal integer, or nullopt (also when out of range).
inline std::optional<long long> parse_integer(std::string_view text) {
  return detail::parse_whole<long long>(text);
}

/// \brief `text` split at every `sep`, empty items kept: "a,,b" gives three items, "" one.
inline std::vector<std::string> split(std::string_view text, char sep) {
  std::vector<std::string> out;
  for (size_t begin = 0;;) {
    const size_t end = text.find(sep, begin);
    out.emplace_back(text.substr(begin, end == std::string_view::npos ? end : end - begin));
    if (end == std::string_view::npos) return out;
    begin = end + 1;
  }
}

}  // namespace cutflow
