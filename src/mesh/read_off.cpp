// The OFF reader (soup_text.h).

#include "soup_text.h"

#include <cmath>
#include <string_view>

namespace cutflow::internal {

namespace {

long long off_count(TextCursor& c, const std::string& name, const char* what) {
  std::string_view t = c.any_token(true);
  long long n = 0;
  if (t.empty()) fail(name, std::string("truncated OFF header: missing ") + what + " count");
  if (!parse_long(t, n) || n < 0)
    fail(name, std::string("bad OFF header: ") + what + " count " + quoted(t));
  return n;
}

}  // namespace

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
        fail(name,
             at_line(c.line()) + "face has fewer indices than its count " + std::to_string(k));
      if (!parse_long(ti, idx)) fail(name, at_line(c.line()) + "bad face index " + quoted(ti));
      if (idx < 0 || idx >= nv)
        fail(name, at_line(c.line()) + "face index " + std::to_string(idx) +
                       " out of range (file has " + std::to_string(nv) + " vertices)");
      poly.push_back(static_cast<std::size_t>(idx));
    }
    soup.polygons.push_back(std::move(poly));
    c.next_line();
  }
  if (!c.any_token(true).empty())
    soup.warnings.push_back("trailing data after the last face ignored");
  return soup;
}

}  // namespace cutflow::internal
