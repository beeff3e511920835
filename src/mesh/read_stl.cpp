// The STL (ASCII and binary) reader (soup_text.h).

#include "soup_text.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string_view>
#include <unordered_map>

namespace cutflow::internal {

namespace {

/// Welds STL corners by exact coordinates: STL stores every triangle's corners separately,
/// so welding is part of reading, not a repair.
class StlWelder {
 public:
  explicit StlWelder(PolygonSoup& soup) : soup_(soup) {}
  std::size_t add(double x, double y, double z) {
    const std::array<double, 3> key = point_key(x, y, z);
    auto [it, inserted] = index_.emplace(key, soup_.points.size());
    if (inserted) soup_.points.emplace_back(key[0], key[1], key[2]);
    return it->second;
  }

 private:
  PolygonSoup& soup_;
  std::unordered_map<std::array<double, 3>, std::size_t, PointHash> index_;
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
    if (t.empty())
      fail(name, "truncated ASCII STL: expected '" + std::string(want) + "' at end of file");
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

}  // namespace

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

}  // namespace cutflow::internal
