// Readers for OBJ, OFF, PLY and STL (plus gzip), written to distrust the file: every count read
// from a header is bounded by the bytes that remain before anything is allocated from it, every
// number is checked for finiteness, every index for range. Any defect throws one
// InvalidInputError line "<file>: <defect>".

#include "polygon_soup.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/parse_number.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string_view>
#include <unordered_map>

namespace cutflow::internal {

namespace {

[[noreturn]] void fail(const std::string& name, const std::string& what) {
  throw InvalidInputError(name + ": " + what);
}

std::string lowercase(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }
bool is_space(char c) { return is_blank(c) || c == '\n'; }

// Whole-token numbers, as everywhere (core/parse_number.h).
bool parse_double(std::string_view t, double& x) {
  const auto v = cutflow::parse_double(t);
  if (v) x = *v;
  return v.has_value();
}

bool parse_long(std::string_view t, long long& x) {
  const auto v = cutflow::parse_integer(t);
  if (v) x = *v;
  return v.has_value();
}

std::string quoted(std::string_view t) {
  // Garbage tokens can be huge or binary: show a short, printable prefix only.
  std::string s;
  for (char c : t.substr(0, 24)) s += (c >= 32 && c < 127) ? c : '?';
  if (t.size() > 24) s += "...";
  return "'" + s + "'";
}

/// Refuses text formats that contain control bytes: this is what random or binary data looks
/// like, and catching it up front keeps the parsers from wandering through garbage.
void check_text(std::string_view data, const std::string& name, const char* what) {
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

std::string at_line(long line) { return "line " + std::to_string(line) + ": "; }

// === OBJ =====================================================================================

PolygonSoup read_obj(std::string_view data, const std::string& name) {
  check_text(data, name, "OBJ");
  PolygonSoup soup;
  soup.format = "obj";
  TextCursor c(data);
  // Positive indices may point forward in lenient files, so they are range-checked at the end;
  // remember the worst one for the message.
  long long max_index = -1;
  long max_index_line = 0;
  while (!c.at_end()) {
    const long line = c.line();
    std::string_view kw = c.token();
    if (kw == "v") {
      double xyz[3];
      for (double& x : xyz) {
        std::string_view t = c.token();
        if (t.empty()) fail(name, at_line(line) + "vertex with fewer than 3 coordinates");
        if (!parse_double(t, x)) fail(name, at_line(line) + "bad vertex coordinate " + quoted(t));
        if (!std::isfinite(x))
          fail(name, at_line(line) + "non-finite vertex coordinate " + quoted(t));
      }
      soup.points.emplace_back(xyz[0], xyz[1], xyz[2]);
    } else if (kw == "f") {
      std::vector<std::size_t> poly;
      for (std::string_view t = c.token(); !t.empty(); t = c.token()) {
        // "i", "i/j", "i//k", "i/j/k": only the position index matters here.
        std::string_view head = t.substr(0, t.find('/'));
        long long i = 0;
        if (!parse_long(head, i)) fail(name, at_line(line) + "bad face index " + quoted(t));
        if (i == 0) fail(name, at_line(line) + "face index 0 (OBJ indices are 1-based)");
        const long long nv = static_cast<long long>(soup.points.size());
        long long idx;
        if (i < 0) {  // relative to the vertices defined so far
          idx = nv + i;
          if (idx < 0)
            fail(name, at_line(line) + "relative face index " + std::to_string(i) +
                           " out of range (only " + std::to_string(nv) + " vertices so far)");
        } else {
          idx = i - 1;
          if (idx > max_index) {
            max_index = idx;
            max_index_line = line;
          }
        }
        poly.push_back(static_cast<std::size_t>(idx));
      }
      soup.polygons.push_back(std::move(poly));
    }
    // Everything else (vt, vn, g, o, s, usemtl, mtllib, l, p, comments) is irrelevant here.
    c.next_line();
  }
  if (max_index >= static_cast<long long>(soup.points.size()))
    fail(name, at_line(max_index_line) + "face index " + std::to_string(max_index + 1) +
                   " out of range (file has " + std::to_string(soup.points.size()) +
                   " vertices)");
  return soup;
}

// === OFF =====================================================================================

long long off_count(TextCursor& c, const std::string& name, const char* what) {
  std::string_view t = c.any_token(true);
  long long n = 0;
  if (t.empty()) fail(name, std::string("truncated OFF header: missing ") + what + " count");
  if (!parse_long(t, n) || n < 0)
    fail(name, std::string("bad OFF header: ") + what + " count " + quoted(t));
  return n;
}

PolygonSoup read_off(std::string_view data, const std::string& name) {
  check_text(data, name, "OFF");
  PolygonSoup soup;
  soup.format = "off";
  TextCursor c(data);
  std::string_view kw = c.any_token(true);
  // Accept the [ST][C][N]OFF variants; the 4D/nD and binary variants are not surfaces we read.
  if (kw.size() < 3 || kw.substr(kw.size() - 3) != "OFF" ||
      kw.substr(0, kw.size() - 3).find_first_not_of("STCN") != std::string_view::npos)
    fail(name, "not an OFF file: first keyword is " + quoted(kw));
  {
    TextCursor peek = c;
    if (peek.any_token(true) == "BINARY") fail(name, "binary OFF is not supported");
  }
  const long long nv = off_count(c, name, "vertex");
  const long long nf = off_count(c, name, "face");
  off_count(c, name, "edge");
  c.next_line();
  // Smallest possible records: "0 0 0\n" (6 bytes) and "3 0 0 0\n" (8 bytes).
  const long double need = 6.0L * nv + 8.0L * nf;
  if (need > static_cast<long double>(c.remaining()))
    fail(name, "header says " + std::to_string(nv) + " vertices and " + std::to_string(nf) +
                   " faces but the file holds only " + std::to_string(c.remaining()) +
                   " bytes of data (lying header or truncated file)");
  soup.points.reserve(static_cast<std::size_t>(nv));
  soup.polygons.reserve(static_cast<std::size_t>(nf));
  for (long long i = 0; i < nv; ++i) {
    double xyz[3];
    for (double& x : xyz) {
      std::string_view t = c.any_token(true);
      if (t.empty())
        fail(name, "truncated OFF: header says " + std::to_string(nv) +
                       " vertices but the file ends after " + std::to_string(i));
      if (!parse_double(t, x)) fail(name, at_line(c.line()) + "bad vertex coordinate " + quoted(t));
      if (!std::isfinite(x))
        fail(name, at_line(c.line()) + "non-finite vertex coordinate " + quoted(t));
    }
    soup.points.emplace_back(xyz[0], xyz[1], xyz[2]);
    c.next_line();  // drop colours / normals that follow on the line
  }
  for (long long f = 0; f < nf; ++f) {
    std::string_view t = c.any_token(true);
    if (t.empty())
      fail(name, "truncated OFF: header says " + std::to_string(nf) +
                     " faces but the file ends after " + std::to_string(f));
    long long k = 0;
    if (!parse_long(t, k) || k < 0)
      fail(name, at_line(c.line()) + "bad face vertex count " + quoted(t));
    if (static_cast<std::size_t>(k) > c.remaining() / 2)
      fail(name, at_line(c.line()) + "face claims " + std::to_string(k) +
                     " vertices, more than the file holds");
    std::vector<std::size_t> poly;
    poly.reserve(static_cast<std::size_t>(k));
    for (long long j = 0; j < k; ++j) {
      std::string_view ti = c.token();  // a face stays on its line
      long long idx = 0;
      if (ti.empty())
        fail(name, at_line(c.line()) + "face has fewer indices than its count " + std::to_string(k));
      if (!parse_long(ti, idx)) fail(name, at_line(c.line()) + "bad face index " + quoted(ti));
      if (idx < 0 || idx >= nv)
        fail(name, at_line(c.line()) + "face index " + std::to_string(idx) +
                       " out of range (file has " + std::to_string(nv) + " vertices)");
      poly.push_back(static_cast<std::size_t>(idx));
    }
    soup.polygons.push_back(std::move(poly));
    c.next_line();
  }
  if (!c.any_token(true).empty()) soup.warnings.push_back("trailing data after the last face ignored");
  return soup;
}

// === PLY =====================================================================================

enum class PlyType { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

bool ply_type(std::string_view s, PlyType& t) {
  static const std::pair<const char*, PlyType> table[] = {
      {"char", PlyType::Int8},     {"int8", PlyType::Int8},      {"uchar", PlyType::UInt8},
      {"uint8", PlyType::UInt8},   {"short", PlyType::Int16},    {"int16", PlyType::Int16},
      {"ushort", PlyType::UInt16}, {"uint16", PlyType::UInt16},  {"int", PlyType::Int32},
      {"int32", PlyType::Int32},   {"uint", PlyType::UInt32},    {"uint32", PlyType::UInt32},
      {"float", PlyType::Float32}, {"float32", PlyType::Float32}, {"double", PlyType::Float64},
      {"float64", PlyType::Float64}};
  for (const auto& [n, v] : table)
    if (s == n) {
      t = v;
      return true;
    }
  return false;
}

std::size_t ply_size(PlyType t) {
  switch (t) {
    case PlyType::Int8: case PlyType::UInt8: return 1;
    case PlyType::Int16: case PlyType::UInt16: return 2;
    case PlyType::Int32: case PlyType::UInt32: case PlyType::Float32: return 4;
    case PlyType::Float64: return 8;
  }
  return 1;
}

bool ply_is_integral(PlyType t) { return t != PlyType::Float32 && t != PlyType::Float64; }

struct PlyProperty {
  std::string name;
  bool is_list = false;
  PlyType count_type = PlyType::UInt8;
  PlyType type = PlyType::Float32;
};

struct PlyElement {
  std::string name;
  long long count = 0;
  std::vector<PlyProperty> properties;
};

/// Reads values of one PLY data section, binary (either endianness) or ascii, with bounds.
class PlyValueReader {
 public:
  PlyValueReader(std::string_view data, int mode, const std::string& name)
      : data_(data), mode_(mode), cursor_(data), name_(name) {}
  std::size_t remaining() const {
    return mode_ == 0 ? cursor_.remaining() : data_.size() - pos_;
  }
  double read(PlyType t, const char* what) {
    if (mode_ == 0) {
      std::string_view tok = cursor_.any_token(false);
      if (tok.empty()) fail(name_, std::string("truncated ascii PLY while reading ") + what);
      double x = 0;
      if (!parse_double(tok, x))
        fail(name_, at_line(cursor_.line() + header_lines_) + "bad " + what + " " + quoted(tok));
      return x;
    }
    const std::size_t n = ply_size(t);
    if (data_.size() - pos_ < n) fail(name_, std::string("truncated binary PLY while reading ") + what);
    unsigned char b[8];
    std::memcpy(b, data_.data() + pos_, n);
    pos_ += n;
    const bool little_host = [] {
      const std::uint16_t one = 1;
      unsigned char c;
      std::memcpy(&c, &one, 1);
      return c == 1;
    }();
    if ((mode_ == 1) != little_host) std::reverse(b, b + n);
    switch (t) {
      case PlyType::Int8: { std::int8_t v; std::memcpy(&v, b, 1); return v; }
      case PlyType::UInt8: return b[0];
      case PlyType::Int16: { std::int16_t v; std::memcpy(&v, b, 2); return v; }
      case PlyType::UInt16: { std::uint16_t v; std::memcpy(&v, b, 2); return v; }
      case PlyType::Int32: { std::int32_t v; std::memcpy(&v, b, 4); return v; }
      case PlyType::UInt32: { std::uint32_t v; std::memcpy(&v, b, 4); return v; }
      case PlyType::Float32: { float v; std::memcpy(&v, b, 4); return v; }
      case PlyType::Float64: { double v; std::memcpy(&v, b, 8); return v; }
    }
    return 0;
  }
  void set_header_lines(long n) { header_lines_ = n; }
  bool has_trailing_data() {
    if (mode_ != 0) return pos_ < data_.size();
    return !cursor_.any_token(false).empty();
  }

 private:
  std::string_view data_;
  int mode_;  // 0 ascii, 1 little endian, 2 big endian
  std::size_t pos_ = 0;
  TextCursor cursor_;
  const std::string& name_;
  long header_lines_ = 0;
};

PolygonSoup read_ply(std::string_view data, const std::string& name,
                     const std::vector<std::string>& wanted) {
  PolygonSoup soup;
  // --- header: text lines up to end_header (its own size bounds the loop) ---
  if (data.substr(0, 3) != "ply" || data.size() < 4 || (data[3] != '\n' && data[3] != '\r'))
    fail(name, "not a PLY file: missing 'ply' magic line");
  std::size_t pos = 0;
  long line_no = 0;
  int mode = -1;
  std::vector<PlyElement> elements;
  bool ended = false;
  while (pos < data.size()) {
    std::size_t eol = data.find('\n', pos);
    if (eol == std::string_view::npos) eol = data.size();
    std::string_view line = data.substr(pos, eol - pos);
    pos = std::min(eol + 1, data.size());
    ++line_no;
    check_text(line, name, "PLY header");
    TextCursor c(line);
    std::string_view kw = c.token();
    if (line_no == 1) continue;  // "ply"
    if (kw == "end_header") {
      ended = true;
      break;
    }
    if (kw == "format") {
      std::string_view f = c.token();
      if (f == "ascii") mode = 0;
      else if (f == "binary_little_endian") mode = 1;
      else if (f == "binary_big_endian") mode = 2;
      else fail(name, at_line(line_no) + "unknown PLY format " + quoted(f));
    } else if (kw == "element") {
      PlyElement e;
      e.name = std::string(c.token());
      std::string_view t = c.token();
      if (e.name.empty() || !parse_long(t, e.count) || e.count < 0)
        fail(name, at_line(line_no) + "bad PLY element line");
      elements.push_back(std::move(e));
    } else if (kw == "property") {
      if (elements.empty()) fail(name, at_line(line_no) + "PLY property before any element");
      PlyProperty p;
      std::string_view t = c.token();
      if (t == "list") {
        p.is_list = true;
        if (!ply_type(c.token(), p.count_type) || !ply_is_integral(p.count_type) ||
            !ply_type(c.token(), p.type))
          fail(name, at_line(line_no) + "bad PLY list property types");
      } else if (!ply_type(t, p.type)) {
        fail(name, at_line(line_no) + "unknown PLY property type " + quoted(t));
      }
      p.name = std::string(c.token());
      elements.back().properties.push_back(std::move(p));
    } else if (kw != "comment" && kw != "obj_info" && !kw.empty()) {
      fail(name, at_line(line_no) + "unknown PLY header keyword " + quoted(kw));
    }
  }
  if (!ended) fail(name, "truncated PLY: no end_header");
  if (mode < 0) fail(name, "PLY header has no format line");
  soup.format = "ply";

  // --- locate what we need ---
  const PlyElement* vertex_el = nullptr;
  long long nv = 0;
  for (const auto& e : elements)
    if (e.name == "vertex") {
      vertex_el = &e;
      nv = e.count;
    }
  if (!vertex_el) fail(name, "PLY has no vertex element");
  int ix = -1, iy = -1, iz = -1;
  for (std::size_t k = 0; k < vertex_el->properties.size(); ++k) {
    const auto& p = vertex_el->properties[k];
    if (p.is_list) continue;
    if (p.name == "x") ix = static_cast<int>(k);
    if (p.name == "y") iy = static_cast<int>(k);
    if (p.name == "z") iz = static_cast<int>(k);
  }
  if (ix < 0 || iy < 0 || iz < 0) fail(name, "PLY vertex element lacks x, y or z");
  // The scalar vertex properties asked for: property index -> its values in the soup.
  std::map<std::size_t, std::vector<double>*> kept;
  for (const std::string& w : wanted) {
    std::string names;
    std::size_t found = vertex_el->properties.size();
    for (std::size_t k = 0; k < vertex_el->properties.size(); ++k) {
      const auto& p = vertex_el->properties[k];
      names += (names.empty() ? "" : ", ") + p.name;
      if (p.name == w && !p.is_list) found = k;
    }
    if (found == vertex_el->properties.size())
      fail(name, "PLY vertex element has no scalar property " + internal::quoted(w) + " (it has " + names + ")");
    kept[found] = &soup.vertex_properties[w];
    kept[found]->reserve(static_cast<std::size_t>(nv));
  }

  std::string_view body = data.substr(pos);
  PlyValueReader r(body, mode, name);
  r.set_header_lines(line_no);
  bool has_faces = false;
  for (const auto& e : elements) {
    // Bound the claimed count by the smallest possible record before allocating for it.
    long double min_bytes = 0;
    for (const auto& p : e.properties)
      min_bytes += mode == 0 ? 2 : static_cast<long double>(ply_size(p.is_list ? p.count_type : p.type));
    if (static_cast<long double>(e.count) * min_bytes > static_cast<long double>(r.remaining()) + 1)
      fail(name, "header says " + std::to_string(e.count) + " " + e.name +
                     " elements but only " + std::to_string(r.remaining()) +
                     " bytes of data remain (lying header or truncated file)");
    const bool is_vertex = &e == vertex_el;
    int face_list = -1;
    if (e.name == "face")
      for (std::size_t k = 0; k < e.properties.size(); ++k)
        if (e.properties[k].is_list &&
            (e.properties[k].name == "vertex_indices" || e.properties[k].name == "vertex_index"))
          face_list = static_cast<int>(k);
    if (e.name == "face" && face_list < 0)
      fail(name, "PLY face element has no vertex_indices list");
    if (is_vertex) soup.points.reserve(static_cast<std::size_t>(e.count));
    if (face_list >= 0) {
      soup.polygons.reserve(static_cast<std::size_t>(e.count));
      has_faces = true;
    }
    for (long long i = 0; i < e.count; ++i) {
      double xyz[3] = {0, 0, 0};
      for (std::size_t k = 0; k < e.properties.size(); ++k) {
        const auto& p = e.properties[k];
        if (!p.is_list) {
          const double x = r.read(p.type, "property value");
          if (is_vertex && !kept.empty()) {
            const auto it = kept.find(k);
            if (it != kept.end()) it->second->push_back(x);
          }
          if (is_vertex && (static_cast<int>(k) == ix || static_cast<int>(k) == iy ||
                            static_cast<int>(k) == iz)) {
            if (!std::isfinite(x))
              fail(name, "non-finite coordinate in PLY vertex " + std::to_string(i));
            xyz[static_cast<int>(k) == ix ? 0 : static_cast<int>(k) == iy ? 1 : 2] = x;
          }
          continue;
        }
        const double cnt = r.read(p.count_type, "list count");
        const std::size_t item = mode == 0 ? 2 : ply_size(p.type);
        if (cnt < 0 || cnt != std::floor(cnt) || cnt * item > r.remaining() + 1.0)
          fail(name, "bad PLY list length " + std::to_string(static_cast<long long>(cnt)) +
                         " in " + e.name + " " + std::to_string(i));
        const auto n = static_cast<std::size_t>(cnt);
        if (static_cast<int>(k) == face_list) {
          std::vector<std::size_t> poly(n);
          for (std::size_t j = 0; j < n; ++j) {
            const double v = r.read(p.type, "face index");
            if (v < 0 || v >= static_cast<double>(nv) || v != std::floor(v))
              fail(name, "face " + std::to_string(i) + " has index " +
                             std::to_string(static_cast<long long>(v)) +
                             " out of range (file has " + std::to_string(nv) + " vertices)");
            poly[j] = static_cast<std::size_t>(v);
          }
          soup.polygons.push_back(std::move(poly));
        } else {
          for (std::size_t j = 0; j < n; ++j) r.read(p.type, "list value");
        }
      }
      if (is_vertex) soup.points.emplace_back(xyz[0], xyz[1], xyz[2]);
    }
  }
  if (!has_faces) fail(name, "PLY has no face element (a point cloud, not a surface)");
  if (r.has_trailing_data()) soup.warnings.push_back("trailing data after the last PLY element ignored");
  return soup;
}

// === STL =====================================================================================

/// Welds STL corners by exact coordinates: STL stores every triangle's corners separately,
/// so welding is part of reading, not a repair.
class StlWelder {
 public:
  explicit StlWelder(PolygonSoup& soup) : soup_(soup) {}
  std::size_t add(double x, double y, double z) {
    // +0 and -0 are the same point.
    std::array<double, 3> key{{x == 0 ? 0.0 : x, y == 0 ? 0.0 : y, z == 0 ? 0.0 : z}};
    auto [it, inserted] = index_.emplace(key, soup_.points.size());
    if (inserted) soup_.points.emplace_back(key[0], key[1], key[2]);
    return it->second;
  }

 private:
  struct Hash {
    std::size_t operator()(const std::array<double, 3>& a) const {
      std::size_t h = 1469598103934665603ull;
      for (double d : a) {
        std::uint64_t u;
        std::memcpy(&u, &d, 8);
        h = (h ^ u) * 1099511628211ull;
        h ^= h >> 29;
      }
      return h;
    }
  };
  PolygonSoup& soup_;
  std::unordered_map<std::array<double, 3>, std::size_t, Hash> index_;
};

PolygonSoup read_binary_stl(std::string_view data, const std::string& name) {
  PolygonSoup soup;
  soup.format = "stl";
  if (data.size() < 84)
    fail(name, "too short for a binary STL (" + std::to_string(data.size()) + " bytes)");
  std::uint32_t n = 0;
  const auto* u = reinterpret_cast<const unsigned char*>(data.data());
  n = std::uint32_t(u[80]) | std::uint32_t(u[81]) << 8 | std::uint32_t(u[82]) << 16 |
      std::uint32_t(u[83]) << 24;
  const std::size_t held = (data.size() - 84) / 50;
  if (n > held)
    fail(name, "truncated binary STL: header says " + std::to_string(n) +
                   " triangles but file holds " + std::to_string(held));
  if (84 + 50 * static_cast<std::size_t>(n) < data.size())
    soup.warnings.push_back("trailing data after the last STL triangle ignored");
  if (n == 0) fail(name, "binary STL with 0 triangles");
  StlWelder weld(soup);
  soup.polygons.reserve(n);
  for (std::uint32_t t = 0; t < n; ++t) {
    const unsigned char* rec = u + 84 + 50 * static_cast<std::size_t>(t) + 12;  // skip normal
    std::vector<std::size_t> tri(3);
    for (int k = 0; k < 3; ++k) {
      double c[3];
      for (int d = 0; d < 3; ++d) {
        // STL is little endian by definition, whatever the host.
        const unsigned char* b = rec + 12 * k + 4 * d;
        const std::uint32_t bits = std::uint32_t(b[0]) | std::uint32_t(b[1]) << 8 |
                                   std::uint32_t(b[2]) << 16 | std::uint32_t(b[3]) << 24;
        float f;
        std::memcpy(&f, &bits, 4);
        if (!std::isfinite(f))
          fail(name, "non-finite coordinate in binary STL triangle " + std::to_string(t));
        c[d] = f;
      }
      tri[k] = weld.add(c[0], c[1], c[2]);
    }
    soup.polygons.push_back(std::move(tri));
  }
  return soup;
}

PolygonSoup read_ascii_stl(std::string_view data, const std::string& name) {
  check_text(data, name, "ASCII STL");
  PolygonSoup soup;
  soup.format = "stl";
  StlWelder weld(soup);
  TextCursor c(data);
  auto expect = [&](std::string_view want) {
    std::string_view t = c.any_token(false);
    if (t.empty()) fail(name, "truncated ASCII STL: expected '" + std::string(want) + "' at end of file");
    if (lowercase(std::string(t)) != want)
      fail(name, at_line(c.line()) + "expected '" + std::string(want) + "', got " + quoted(t));
  };
  auto number = [&]() {
    std::string_view t = c.any_token(false);
    double x = 0;
    if (t.empty()) fail(name, "truncated ASCII STL: file ends inside a facet");
    if (!parse_double(t, x)) fail(name, at_line(c.line()) + "bad number " + quoted(t));
    return x;
  };
  bool in_solid = false;
  for (;;) {
    std::string_view t = c.any_token(false);
    if (t.empty()) break;
    const std::string kw = lowercase(std::string(t));
    if (kw == "solid" && !in_solid) {
      in_solid = true;
      c.next_line();  // the solid's name
    } else if (kw == "endsolid" && in_solid) {
      in_solid = false;
      c.next_line();
    } else if (kw == "facet" && in_solid) {
      expect("normal");
      for (int k = 0; k < 3; ++k) number();  // normals are recomputed, never trusted
      expect("outer");
      expect("loop");
      std::vector<std::size_t> poly;
      for (;;) {
        std::string_view v = c.any_token(false);
        if (v.empty()) fail(name, "truncated ASCII STL: file ends inside a facet");
        const std::string vk = lowercase(std::string(v));
        if (vk == "endloop") break;
        if (vk != "vertex")
          fail(name, at_line(c.line()) + "expected 'vertex' or 'endloop', got " + quoted(v));
        double xyz[3];
        for (double& x : xyz) {
          x = number();
          if (!std::isfinite(x)) fail(name, at_line(c.line()) + "non-finite vertex coordinate");
        }
        poly.push_back(weld.add(xyz[0], xyz[1], xyz[2]));
      }
      expect("endfacet");
      soup.polygons.push_back(std::move(poly));
    } else {
      fail(name, at_line(c.line()) + "unexpected " + quoted(t) + " in ASCII STL");
    }
  }
  if (in_solid) fail(name, "truncated ASCII STL: no 'endsolid'");
  return soup;
}

PolygonSoup read_stl(std::string_view data, const std::string& name) {
  // Many binary STLs start with "solid" too, so the exact binary size decides first.
  if (data.size() >= 84) {
    const auto* u = reinterpret_cast<const unsigned char*>(data.data());
    const std::uint64_t n = std::uint32_t(u[80]) | std::uint32_t(u[81]) << 8 |
                            std::uint32_t(u[82]) << 16 | std::uint32_t(u[83]) << 24;
    if (84 + 50 * n == data.size()) return read_binary_stl(data, name);
  }
  std::size_t first = 0;
  while (first < data.size() && is_space(data[first])) ++first;
  if (lowercase(std::string(data.substr(first, 5))) == "solid") {
    // Binary STLs whose header starts with "solid" are common; a control byte anywhere means
    // binary (then with a size that disagrees with its triangle count).
    const bool binary = std::any_of(data.begin(), data.end(), [](char ch) {
      const auto c = static_cast<unsigned char>(ch);
      return (c < 32 && !is_space(ch)) || c == 127;
    });
    if (!binary) return read_ascii_stl(data, name);
  }
  return read_binary_stl(data, name);
}

std::string sniff_format(std::string_view data) {
  if (data.substr(0, 3) == "ply") return "ply";
  TextCursor c(data);
  std::string_view first = c.any_token(true);
  if (first.size() >= 3 && first.substr(first.size() - 3) == "OFF") return "off";
  if (lowercase(std::string(first)) == "solid") return "stl";
  if (first == "v" || first == "f" || first == "o" || first == "g" || first == "vn" ||
      first == "vt" || first == "mtllib" || first == "usemtl" || first == "s")
    return "obj";
  if (data.size() >= 84) {
    const auto* u = reinterpret_cast<const unsigned char*>(data.data());
    const std::uint64_t n = std::uint32_t(u[80]) | std::uint32_t(u[81]) << 8 |
                            std::uint32_t(u[82]) << 16 | std::uint32_t(u[83]) << 24;
    if (84 + 50 * n == data.size()) return "stl";
  }
  return "";
}

}  // namespace

std::string read_file_bytes(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw IoError(path + ": is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open file: " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw IoError(path + ": read error");
  std::string bytes = std::move(ss).str();
  if (bytes.empty()) throw IoError(path + ": file is empty");
  return bytes;
}

std::string gunzip_bytes(const std::string& data, const std::string& name) {
  // A safety limit against decompression bombs; real meshes are far below it.
  const std::size_t kLimit = std::size_t(2) << 30;
  std::string out;
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) fail(name, "cannot initialise zlib");
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  zs.avail_in = static_cast<uInt>(std::min<std::size_t>(data.size(), 1u << 30));
  std::size_t fed = zs.avail_in;
  std::vector<char> buf(1 << 16);
  int ret = Z_OK;
  for (;;) {
    zs.next_out = reinterpret_cast<Bytef*>(buf.data());
    zs.avail_out = static_cast<uInt>(buf.size());
    ret = inflate(&zs, Z_NO_FLUSH);
    if (ret == Z_NEED_DICT || ret == Z_DATA_ERROR || ret == Z_MEM_ERROR || ret == Z_STREAM_ERROR) {
      inflateEnd(&zs);
      fail(name, "corrupt gzip data");
    }
    out.append(buf.data(), buf.size() - zs.avail_out);
    if (out.size() > kLimit) {
      inflateEnd(&zs);
      fail(name, "gzip data inflates beyond the 2 GiB limit");
    }
    if (zs.avail_in == 0 && fed < data.size()) {  // feed the next chunk of a huge input
      const std::size_t chunk = std::min<std::size_t>(data.size() - fed, 1u << 30);
      zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data() + fed));
      zs.avail_in = static_cast<uInt>(chunk);
      fed += chunk;
    }
    if (ret == Z_STREAM_END) {
      // Concatenated gzip members are legal; stop at the end of input.
      if (zs.avail_in == 0) break;
      if (inflateReset(&zs) != Z_OK) break;
      continue;
    }
    if (ret == Z_BUF_ERROR || (zs.avail_in == 0 && zs.avail_out != 0)) {
      inflateEnd(&zs);
      fail(name, "truncated gzip stream (ends after " + std::to_string(out.size()) +
                     " decompressed bytes)");
    }
  }
  inflateEnd(&zs);
  if (out.empty()) fail(name, "gzip stream decompresses to nothing");
  return out;
}

PolygonSoup parse_polygon_soup(const std::string& bytes, const std::string& ext,
                               const std::string& name,
                               const std::vector<std::string>& vertex_properties) {
  std::string format = ext;
  if (format != "obj" && format != "off" && format != "ply" && format != "stl")
    format = sniff_format(bytes);
  std::string_view data(bytes);
  PolygonSoup soup;
  if (format == "obj") soup = read_obj(data, name);
  else if (format == "off") soup = read_off(data, name);
  else if (format == "ply") soup = read_ply(data, name, vertex_properties);
  else if (format == "stl") soup = read_stl(data, name);
  else fail(name, "unrecognised mesh format (expected OBJ, OFF, PLY or STL)");
  if (soup.polygons.empty()) fail(name, "no faces found in " + format + " file");
  if (format != "ply" && !vertex_properties.empty())
    fail(name, "vertex property " + internal::quoted(vertex_properties.front()) + " asked for, but the file is " +
                   format + ", not PLY");
  return soup;
}

PolygonSoup read_polygon_soup(const std::string& path,
                              const std::vector<std::string>& vertex_properties) {
  std::string bytes = read_file_bytes(path);
  // The extension of the file name (not of a directory), with a trailing ".gz" dropped.
  std::string base = lowercase(path.substr(path.find_last_of('/') + 1));
  if (base.size() > 3 && base.compare(base.size() - 3, 3, ".gz") == 0) base.resize(base.size() - 3);
  const auto dot = base.find_last_of('.');
  const std::string ext = dot == std::string::npos ? "" : base.substr(dot + 1);
  const bool gz = bytes.size() >= 2 && static_cast<unsigned char>(bytes[0]) == 0x1f &&
                  static_cast<unsigned char>(bytes[1]) == 0x8b;
  if (gz) bytes = gunzip_bytes(bytes, path);
  PolygonSoup soup = parse_polygon_soup(bytes, ext, path, vertex_properties);
  if (gz) soup.format += ".gz";
  return soup;
}

}  // namespace cutflow::internal
