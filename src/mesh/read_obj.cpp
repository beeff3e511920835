// The OBJ reader (soup_text.h).

#include "soup_text.h"

#include <cmath>
#include <string_view>

namespace cutflow::internal {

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
                   " out of range (file has " + std::to_string(soup.points.size()) + " vertices)");
  return soup;
}

}  // namespace cutflow::internal
