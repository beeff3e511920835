// The PLY (ASCII and binary, either endianness) reader (soup_text.h).

#include "soup_text.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <string_view>
#include <utility>

namespace cutflow::internal {

namespace {

enum class PlyType { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

bool ply_type(std::string_view s, PlyType& t) {
  static const std::pair<const char*, PlyType> table[] = {
      {"char", PlyType::Int8},      {"int8", PlyType::Int8},       {"uchar", PlyType::UInt8},
      {"uint8", PlyType::UInt8},    {"short", PlyType::Int16},     {"int16", PlyType::Int16},
      {"ushort", PlyType::UInt16},  {"uint16", PlyType::UInt16},   {"int", PlyType::Int32},
      {"int32", PlyType::Int32},    {"uint", PlyType::UInt32},     {"uint32", PlyType::UInt32},
      {"float", PlyType::Float32},  {"float32", PlyType::Float32}, {"double", PlyType::Float64},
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
    case PlyType::Int8:
    case PlyType::UInt8:
      return 1;
    case PlyType::Int16:
    case PlyType::UInt16:
      return 2;
    case PlyType::Int32:
    case PlyType::UInt32:
    case PlyType::Float32:
      return 4;
    case PlyType::Float64:
      return 8;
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
  std::size_t remaining() const { return mode_ == 0 ? cursor_.remaining() : data_.size() - pos_; }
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
    if (data_.size() - pos_ < n)
      fail(name_, std::string("truncated binary PLY while reading ") + what);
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
      case PlyType::Int8: {
        std::int8_t v;
        std::memcpy(&v, b, 1);
        return v;
      }
      case PlyType::UInt8:
        return b[0];
      case PlyType::Int16: {
        std::int16_t v;
        std::memcpy(&v, b, 2);
        return v;
      }
      case PlyType::UInt16: {
        std::uint16_t v;
        std::memcpy(&v, b, 2);
        return v;
      }
      case PlyType::Int32: {
        std::int32_t v;
        std::memcpy(&v, b, 4);
        return v;
      }
      case PlyType::UInt32: {
        std::uint32_t v;
        std::memcpy(&v, b, 4);
        return v;
      }
      case PlyType::Float32: {
        float v;
        std::memcpy(&v, b, 4);
        return v;
      }
      case PlyType::Float64: {
        double v;
        std::memcpy(&v, b, 8);
        return v;
      }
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

/// The header's content: the data mode, the elements in file order, and where the body starts.
struct PlyHeader {
  int mode = -1;  // 0 ascii, 1 little endian, 2 big endian
  std::vector<PlyElement> elements;
  std::size_t body_offset = 0;
  long lines = 0;  // header lines, so that ascii body errors name file lines
};

// The header is text lines up to end_header; its own size bounds the loop.
PlyHeader parse_ply_header(std::string_view data, const std::string& name) {
  if (data.substr(0, 3) != "ply" || data.size() < 4 || (data[3] != '\n' && data[3] != '\r'))
    fail(name, "not a PLY file: missing 'ply' magic line");
  PlyHeader h;
  std::size_t pos = 0;
  long line_no = 0;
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
      if (f == "ascii")
        h.mode = 0;
      else if (f == "binary_little_endian")
        h.mode = 1;
      else if (f == "binary_big_endian")
        h.mode = 2;
      else
        fail(name, at_line(line_no) + "unknown PLY format " + quoted(f));
    } else if (kw == "element") {
      PlyElement e;
      e.name = std::string(c.token());
      std::string_view t = c.token();
      if (e.name.empty() || !parse_long(t, e.count) || e.count < 0)
        fail(name, at_line(line_no) + "bad PLY element line");
      h.elements.push_back(std::move(e));
    } else if (kw == "property") {
      if (h.elements.empty()) fail(name, at_line(line_no) + "PLY property before any element");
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
      h.elements.back().properties.push_back(std::move(p));
    } else if (kw != "comment" && kw != "obj_info" && !kw.empty()) {
      fail(name, at_line(line_no) + "unknown PLY header keyword " + quoted(kw));
    }
  }
  if (!ended) fail(name, "truncated PLY: no end_header");
  if (h.mode < 0) fail(name, "PLY header has no format line");
  h.body_offset = pos;
  h.lines = line_no;
  return h;
}

/// What the body reader needs to know about the vertex element.
struct VertexLayout {
  const PlyElement* element = nullptr;
  long long count = 0;
  int ix = -1, iy = -1, iz = -1;  // property indices of the coordinates
  // The scalar vertex properties asked for: property index -> its values in the soup.
  std::map<std::size_t, std::vector<double>*> kept;
};

// Finds the vertex element, its coordinates and the wanted properties before any body byte is
// read, so a missing one is refused up front.
VertexLayout locate_vertex_layout(const PlyHeader& h, const std::string& name,
                                  const std::vector<std::string>& wanted, PolygonSoup& soup) {
  VertexLayout L;
  for (const auto& e : h.elements)
    if (e.name == "vertex") {
      L.element = &e;
      L.count = e.count;
    }
  if (!L.element) fail(name, "PLY has no vertex element");
  const auto& props = L.element->properties;
  for (std::size_t k = 0; k < props.size(); ++k) {
    const auto& p = props[k];
    if (p.is_list) continue;
    if (p.name == "x") L.ix = static_cast<int>(k);
    if (p.name == "y") L.iy = static_cast<int>(k);
    if (p.name == "z") L.iz = static_cast<int>(k);
  }
  if (L.ix < 0 || L.iy < 0 || L.iz < 0) fail(name, "PLY vertex element lacks x, y or z");
  for (const std::string& w : wanted) {
    std::string names;
    std::size_t found = props.size();
    for (std::size_t k = 0; k < props.size(); ++k) {
      const auto& p = props[k];
      names += (names.empty() ? "" : ", ") + p.name;
      if (p.name == w && !p.is_list) found = k;
    }
    if (found == props.size())
      fail(name, "PLY vertex element has no scalar property " + internal::quoted(w) + " (it has " +
                     names + ")");
    L.kept[found] = &soup.vertex_properties[w];
    L.kept[found]->reserve(static_cast<std::size_t>(L.count));
  }
  return L;
}

// Bound the claimed count by the smallest possible record before allocating for it.
void check_element_fits(const PlyElement& e, int mode, const PlyValueReader& r,
                        const std::string& name) {
  long double min_bytes = 0;
  for (const auto& p : e.properties)
    min_bytes +=
        mode == 0 ? 2 : static_cast<long double>(ply_size(p.is_list ? p.count_type : p.type));
  if (static_cast<long double>(e.count) * min_bytes > static_cast<long double>(r.remaining()) + 1)
    fail(name, "header says " + std::to_string(e.count) + " " + e.name + " elements but only " +
                   std::to_string(r.remaining()) +
                   " bytes of data remain (lying header or truncated file)");
}

// The index of a face element's vertex list property, -1 for other elements.
int face_list_property(const PlyElement& e, const std::string& name) {
  int face_list = -1;
  if (e.name == "face")
    for (std::size_t k = 0; k < e.properties.size(); ++k)
      if (e.properties[k].is_list &&
          (e.properties[k].name == "vertex_indices" || e.properties[k].name == "vertex_index"))
        face_list = static_cast<int>(k);
  if (e.name == "face" && face_list < 0) fail(name, "PLY face element has no vertex_indices list");
  return face_list;
}

// Reads one element's records: coordinates and kept properties of vertices, index lists of
// faces; everything else is read (to stay in step) and dropped.
void read_element_records(const PlyElement& e, int mode, const VertexLayout& L, int face_list,
                          PlyValueReader& r, const std::string& name, PolygonSoup& soup) {
  const bool is_vertex = &e == L.element;
  const int ix = L.ix, iy = L.iy, iz = L.iz;
  const long long nv = L.count;
  for (long long i = 0; i < e.count; ++i) {
    double xyz[3] = {0, 0, 0};
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
      const auto& p = e.properties[k];
      if (!p.is_list) {
        const double x = r.read(p.type, "property value");
        if (is_vertex && !L.kept.empty()) {
          const auto it = L.kept.find(k);
          if (it != L.kept.end()) it->second->push_back(x);
        }
        if (is_vertex &&
            (static_cast<int>(k) == ix || static_cast<int>(k) == iy || static_cast<int>(k) == iz)) {
          if (!std::isfinite(x))
            fail(name, "non-finite coordinate in PLY vertex " + std::to_string(i));
          xyz[static_cast<int>(k) == ix ? 0 : static_cast<int>(k) == iy ? 1 : 2] = x;
        }
        continue;
      }
      const double cnt = r.read(p.count_type, "list count");
      const std::size_t item = mode == 0 ? 2 : ply_size(p.type);
      if (cnt < 0 || cnt != std::floor(cnt) || cnt * item > r.remaining() + 1.0)
        fail(name, "bad PLY list length " + std::to_string(static_cast<long long>(cnt)) + " in " +
                       e.name + " " + std::to_string(i));
      const auto n = static_cast<std::size_t>(cnt);
      if (static_cast<int>(k) == face_list) {
        std::vector<std::size_t> poly(n);
        for (std::size_t j = 0; j < n; ++j) {
          const double v = r.read(p.type, "face index");
          if (v < 0 || v >= static_cast<double>(nv) || v != std::floor(v))
            fail(name, "face " + std::to_string(i) + " has index " +
                           std::to_string(static_cast<long long>(v)) + " out of range (file has " +
                           std::to_string(nv) + " vertices)");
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

}  // namespace

PolygonSoup read_ply(std::string_view data, const std::string& name,
                     const std::vector<std::string>& wanted) {
  PolygonSoup soup;
  const PlyHeader header = parse_ply_header(data, name);
  soup.format = "ply";
  const VertexLayout layout = locate_vertex_layout(header, name, wanted, soup);

  PlyValueReader r(data.substr(header.body_offset), header.mode, name);
  r.set_header_lines(header.lines);
  bool has_faces = false;
  for (const auto& e : header.elements) {
    check_element_fits(e, header.mode, r, name);
    const int face_list = face_list_property(e, name);
    if (&e == layout.element) soup.points.reserve(static_cast<std::size_t>(e.count));
    if (face_list >= 0) {
      soup.polygons.reserve(static_cast<std::size_t>(e.count));
      has_faces = true;
    }
    read_element_records(e, header.mode, layout, face_list, r, name, soup);
  }
  if (!has_faces) fail(name, "PLY has no face element (a point cloud, not a surface)");
  if (r.has_trailing_data())
    soup.warnings.push_back("trailing data after the last PLY element ignored");
  return soup;
}

}  // namespace cutflow::internal
