#pragma once
// Text for XML and HTML (pattern.svg, report.html, the batch index): one escaper for both, valid in
// element text and in quoted attribute values.

#include <string>

namespace cutflow {

inline std::string markup_escape(const std::string& in) {
  std::string out;
  out.reserve(in.size());
  for (char c : in) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;  // &apos; is not HTML 4
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace cutflow
