// report.html: static summary, plots, options, stage times and pattern written here; the 3D view's
// mesh packed as base64 typed arrays for the inlined viewer script (src/report/report_viewer.js).

#include "cutflow/report/write_report_html.h"

#include "report_assets.h"

#include "cutflow/core/atomic_file.h"
#include "cutflow/core/errors.h"
#include "cutflow/core/json_reader.h"
#include "cutflow/core/json_writer.h"
#include "cutflow/core/markup_escape.h"
#include "cutflow/flatten/distortion_metrics.h"
#include "cutflow/flatten/write_preview.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <sstream>
#include <unordered_map>
#include <utility>

namespace cutflow {

namespace {

// ---- HTML helpers ---------------------------------------------------------------------------

std::string num(double x, int digits = 4) {
  if (!std::isfinite(x)) return "–";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return buf;
}

bool is_scalar(const JsonValue& v) {
  return v.type != JsonValue::Type::Array && v.type != JsonValue::Type::Object;
}

std::string scalar_text(const JsonValue& v) {
  switch (v.type) {
    case JsonValue::Type::Null:
      return "–";
    case JsonValue::Type::Number:
      return num(v.number, 6);
    case JsonValue::Type::String:
      return v.string;
    case JsonValue::Type::Bool:
      return v.boolean ? "true" : "false";
    default:
      return "";
  }
}

std::string hex_color(int chart) {
  const std::array<double, 3> c = chart_color_rgb(chart);
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", static_cast<int>(std::lround(c[0] * 255)),
                static_cast<int>(std::lround(c[1] * 255)),
                static_cast<int>(std::lround(c[2] * 255)));
  return buf;
}

// The unit of a report field, by its name (README: report.json).
std::string unit_of(const std::string& key, const std::string& length_unit) {
  if (key == "seconds" || key == "total_seconds" || key == "flatten_seconds") return "s";
  if (key == "seam_length" || key == "cut_length" || key == "extra_cut_length" ||
      key == "split_length")
    return length_unit.empty() ? "input units" : length_unit;
  if (key == "mm_per_unit") return "mm per input unit";
  if (key == "area_distortion_mean_abs_log") return "|ln(area ratio)|, area-weighted";
  if (key == "quasi_conformal_mean") return "σ1/σ2, 1 = conformal";
  if (key.find("over_sqrt_area") != std::string::npos) return "dimensionless";
  return "";
}

// Rows "key | value | unit" for the scalar members of an object, nested objects as "a.b".
void table_rows(std::ostringstream& os, const JsonValue& obj, const std::string& prefix,
                const std::string& length_unit, const std::vector<std::string>& skip = {}) {
  for (const auto& [k, v] : obj.object) {
    if (std::find(skip.begin(), skip.end(), k) != skip.end()) continue;
    const std::string name = prefix.empty() ? k : prefix + "." + k;
    if (v.type == JsonValue::Type::Object) {
      table_rows(os, v, name, length_unit);
    } else if (v.type == JsonValue::Type::Array) {
      bool scalars = std::all_of(v.array.begin(), v.array.end(),
                                 [](const JsonValue& x) { return is_scalar(x); });
      if (!scalars) continue;
      std::string text;
      for (size_t i = 0; i < v.array.size(); ++i) text += (i ? ", " : "") + scalar_text(v.array[i]);
      os << "<tr><th>" << markup_escape(name) << "</th><td>"
         << markup_escape(text.empty() ? "(none)" : text) << "</td><td></td></tr>\n";
    } else {
      os << "<tr><th>" << markup_escape(name) << "</th><td>" << markup_escape(scalar_text(v))
         << "</td><td>" << markup_escape(unit_of(k, length_unit)) << "</td></tr>\n";
    }
  }
}

// A line plot of (iteration, value) as inline SVG.
std::string plot_svg(const std::string& id, const std::string& title, const std::vector<double>& x,
                     const std::vector<double>& y) {
  const double W = 360, H = 200, L = 58, R = 10, T = 24, B = 30;
  std::ostringstream os;
  os << "<figure class=\"cf-plot\"><svg id=\"plot-" << id << "\" data-points=\"" << y.size()
     << "\" viewBox=\"0 0 " << W << " " << H << "\" width=\"" << W << "\" height=\"" << H
     << "\" role=\"img\" aria-label=\"" << markup_escape(title) << " over iterations\">\n";
  os << "<text x=\"" << L << "\" y=\"15\" class=\"cf-plot-title\">" << markup_escape(title)
     << "</text>\n";
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (size_t i = 0; i < y.size(); ++i) {
    if (!std::isfinite(y[i])) continue;
    x0 = std::min(x0, x[i]), x1 = std::max(x1, x[i]);
    y0 = std::min(y0, y[i]), y1 = std::max(y1, y[i]);
  }
  os << "<rect x=\"" << L << "\" y=\"" << T << "\" width=\"" << W - L - R << "\" height=\""
     << H - T - B << "\" class=\"cf-plot-frame\"/>\n";
  if (x0 > x1) {
    os << "<text x=\"" << L + 10 << "\" y=\"" << H / 2 << "\">no iterations</text>\n";
  } else {
    if (x1 == x0) x1 = x0 + 1;
    if (y1 - y0 <= 1e-12 * std::max(1.0, std::abs(y1))) {
      y0 -= 0.5 * std::max(std::abs(y0), 1e-12) * 1e-3 + 1e-12;
      y1 += 0.5 * std::max(std::abs(y1), 1e-12) * 1e-3 + 1e-12;
    }
    auto px = [&](double v) { return L + (v - x0) / (x1 - x0) * (W - L - R); };
    auto py = [&](double v) { return H - B - (v - y0) / (y1 - y0) * (H - T - B); };
    os << "<polyline class=\"cf-plot-line\" points=\"";
    for (size_t i = 0; i < y.size(); ++i)
      if (std::isfinite(y[i])) os << num(px(x[i]), 5) << "," << num(py(y[i]), 5) << " ";
    os << "\"/>\n";
    os << "<text x=\"" << L - 4 << "\" y=\"" << T + 8 << "\" class=\"cf-axis cf-right\">" << num(y1)
       << "</text>\n";
    os << "<text x=\"" << L - 4 << "\" y=\"" << H - B << "\" class=\"cf-axis cf-right\">" << num(y0)
       << "</text>\n";
    os << "<text x=\"" << L << "\" y=\"" << H - B + 14 << "\" class=\"cf-axis\">" << num(x0)
       << "</text>\n";
    os << "<text x=\"" << W - R << "\" y=\"" << H - B + 14 << "\" class=\"cf-axis cf-right\">"
       << num(x1) << "</text>\n";
    os << "<text x=\"" << (L + W - R) / 2 << "\" y=\"" << H - 4
       << "\" class=\"cf-axis cf-middle\">iteration</text>\n";
  }
  os << "</svg></figure>\n";
  return os.str();
}

// ---- The 3D view's data ---------------------------------------------------------------------

std::string base64(const std::string& bytes) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const std::uint32_t v = (std::uint8_t(bytes[i]) << 16) | (std::uint8_t(bytes[i + 1]) << 8) |
                            std::uint8_t(bytes[i + 2]);
    out += t[v >> 18], out += t[(v >> 12) & 63], out += t[(v >> 6) & 63], out += t[v & 63];
  }
  if (i + 1 == bytes.size()) {
    const std::uint32_t v = std::uint8_t(bytes[i]) << 16;
    out += t[v >> 18], out += t[(v >> 12) & 63], out += "==";
  } else if (i + 2 == bytes.size()) {
    const std::uint32_t v = (std::uint8_t(bytes[i]) << 16) | (std::uint8_t(bytes[i + 1]) << 8);
    out += t[v >> 18], out += t[(v >> 12) & 63], out += t[(v >> 6) & 63], out += '=';
  }
  return out;
}

void put_u16(std::string& b, std::uint32_t v) { b += char(v & 0xff), b += char((v >> 8) & 0xff); }
void put_u32(std::string& b, std::uint32_t v) {
  for (int s = 0; s < 32; s += 8) b += char((v >> s) & 0xff);
}

// One chart as shown: positions, faces and per-face log area ratio (possibly decimated).
struct ShownChart {
  std::vector<Eigen::Vector3d> p;
  std::vector<std::array<int, 3>> f;
  std::vector<double> log_area;
  std::vector<std::array<int, 2>> cut;  // boundary edges
};

ShownChart shown_chart(const Chart& ch, double cell) {
  ShownChart out;
  const int nv = ch.disk.num_vertices(), nf = ch.disk.num_faces();
  Eigen::MatrixXd corner_uv(3 * nf, 2);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) corner_uv.row(3 * f + k) = ch.uv.row(ch.disk.F(f, k));
  const Eigen::VectorXd la = face_log_area_ratios(ch.disk, corner_uv);
  std::vector<int> rep(nv);
  if (cell <= 0) {
    for (int v = 0; v < nv; ++v) rep[v] = v, out.p.push_back(ch.disk.V.row(v));
  } else {
    // Vertex clustering: one vertex per occupied grid cell (the first one found), per chart so
    // charts never merge; boundary vertices are clustered among themselves only.
    std::vector<char> on_boundary(nv, 0);
    for (int v : ch.boundary) on_boundary[v] = 1;
    std::map<std::array<long, 4>, int> cells;
    for (int v = 0; v < nv; ++v) {
      const Eigen::Vector3d x = ch.disk.V.row(v);
      const std::array<long, 4> key = {std::lround(std::floor(x.x() / cell)),
                                       std::lround(std::floor(x.y() / cell)),
                                       std::lround(std::floor(x.z() / cell)), on_boundary[v]};
      auto [it, fresh] = cells.emplace(key, static_cast<int>(out.p.size()));
      if (fresh) out.p.push_back(x);
      rep[v] = it->second;
    }
  }
  for (int f = 0; f < nf; ++f) {
    const std::array<int, 3> t = {rep[ch.disk.F(f, 0)], rep[ch.disk.F(f, 1)], rep[ch.disk.F(f, 2)]};
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
    out.f.push_back(t);
    out.log_area.push_back(la[f]);
  }
  const size_t nb = ch.boundary.size();
  for (size_t i = 0; i < nb; ++i) {
    const int a = rep[ch.boundary[i]], b = rep[ch.boundary[(i + 1) % nb]];
    if (a != b) out.cut.push_back({a, b});
  }
  return out;
}

// The JSON the viewer reads: chart ranges and colours, and base64 little-endian typed arrays
// (positions as uint16 within the bounding box, faces and cut edges as uint32 vertex indices,
// per-face ln(area ratio) as int8 in steps of 1/50).
std::string mesh_data_json(const FlattenResult& flat, const ReportHtmlOptions& options,
                           ReportHtmlSummary& s) {
  long faces = 0;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  double area = 0;
  for (const Chart& ch : flat.charts) {
    faces += ch.disk.num_faces();
    for (int v = 0; v < ch.disk.num_vertices(); ++v) {
      lo = lo.cwiseMin(ch.disk.V.row(v).transpose());
      hi = hi.cwiseMax(ch.disk.V.row(v).transpose());
    }
    for (int f = 0; f < ch.disk.num_faces(); ++f) {
      const Eigen::Vector3d a = ch.disk.V.row(ch.disk.F(f, 0)), b = ch.disk.V.row(ch.disk.F(f, 1)),
                            c = ch.disk.V.row(ch.disk.F(f, 2));
      area += 0.5 * (b - a).cross(c - a).norm();
    }
  }
  s.faces = faces;
  // Decimate: grid cells sized so that about max_display_faces remain (a surface of area A in
  // cells of side h keeps ~2A/h² faces), grown until the budget holds.
  std::vector<ShownChart> shown;
  double cell = 0;
  if (faces > options.max_display_faces && area > 0)
    cell = std::sqrt(2.0 * area / static_cast<double>(std::max(1L, options.max_display_faces)));
  while (true) {
    shown.clear();
    long kept = 0;
    for (const Chart& ch : flat.charts) {
      shown.push_back(shown_chart(ch, cell));
      kept += static_cast<long>(shown.back().f.size());
    }
    s.faces_shown = kept;
    if (cell == 0 || kept <= options.max_display_faces) break;
    cell *= 1.25;
  }
  s.decimated = cell > 0;

  const Eigen::Vector3d ext = (hi - lo).cwiseMax(Eigen::Vector3d::Constant(1e-30));
  std::string pos, idx, la, cut;
  JsonWriter j;
  j.begin_object();
  j.key("bbox_min").begin_array().value(lo.x()).value(lo.y()).value(lo.z()).end_array();
  j.key("bbox_max").begin_array().value(hi.x()).value(hi.y()).value(hi.z()).end_array();
  j.field("faces", faces).field("faces_shown", s.faces_shown).field("decimated", s.decimated);
  j.key("charts").begin_array();
  long v0 = 0, f0 = 0, e0 = 0;
  for (size_t c = 0; c < shown.size(); ++c) {
    const ShownChart& sc = shown[c];
    for (const Eigen::Vector3d& x : sc.p)
      for (int k = 0; k < 3; ++k)
        put_u16(pos, static_cast<std::uint32_t>(
                         std::lround(std::clamp((x[k] - lo[k]) / ext[k], 0.0, 1.0) * 65535)));
    for (const auto& t : sc.f)
      for (int k = 0; k < 3; ++k) put_u32(idx, static_cast<std::uint32_t>(v0 + t[k]));
    for (double x : sc.log_area)
      la +=
          static_cast<char>(static_cast<std::int8_t>(std::lround(std::clamp(x, -2.54, 2.54) * 50)));
    for (const auto& e : sc.cut)
      put_u32(cut, static_cast<std::uint32_t>(v0 + e[0])),
          put_u32(cut, static_cast<std::uint32_t>(v0 + e[1]));
    j.begin_object();
    j.field("id", static_cast<long>(c)).field("color", hex_color(static_cast<int>(c)));
    j.field("v0", v0).field("nv", static_cast<long>(sc.p.size()));
    j.field("f0", f0).field("nf", static_cast<long>(sc.f.size()));
    j.field("e0", e0).field("ne", static_cast<long>(sc.cut.size()));
    j.field("method", flat.charts[c].method_name());
    j.end_object();
    v0 += static_cast<long>(sc.p.size()), f0 += static_cast<long>(sc.f.size()),
        e0 += static_cast<long>(sc.cut.size());
  }
  j.end_array();
  j.field("positions_u16", base64(pos)).field("faces_u32", base64(idx));
  j.field("cut_edges_u32", base64(cut)).field("log_area_i8_per_50", base64(la));
  j.end_object();
  return j.str();
}

// Text inside a classic <script> or an HTML comment: "</script" (any case) would end the
// element early; "<\/script" means the same inside the strings and regexps it can occur in.
std::string script_safe(std::string s) {
  for (size_t at = 0; (at = s.find("</", at)) != std::string::npos; at += 2) {
    std::string word = s.substr(at + 2, 6);
    for (char& c : word) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (word == "script") s.replace(at, 2, "<\\/");
  }
  return s;
}

// pattern.svg without its XML prolog and comments before the <svg> element.
std::string inline_svg(const std::string& svg) {
  const size_t at = svg.find("<svg");
  return at == std::string::npos ? std::string() : svg.substr(at);
}

}  // namespace

bool report_viewer_built_in() { return !report_assets::three_js().empty(); }

std::vector<std::string> report_html_warnings(const FlattenResult* flat,
                                              const ReportHtmlOptions& options) {
  std::vector<std::string> out;
  if (!flat || flat->charts.empty()) return out;
  if (!report_viewer_built_in())
    out.push_back("report.html: built without three.js (see cmake/three_js.lock): no 3D view");
  long faces = 0;
  for (const Chart& ch : flat->charts) faces += ch.disk.num_faces();
  if (faces > options.max_display_faces)
    out.push_back("report.html: the 3D view is decimated for display (" + std::to_string(faces) +
                  " faces, at most " + std::to_string(options.max_display_faces) + " shown)");
  return out;
}

std::string report_html(const ReportHtmlInput& in, const ReportHtmlOptions& options,
                        ReportHtmlSummary* out) {
  ReportHtmlSummary s;
  const JsonValue report = parse_json(in.report_json, "report.html: report JSON");
  const JsonValue none;
  const JsonValue* summary = report.find("summary");
  if (!summary) summary = &none;
  const JsonValue* status_v = summary->find("status");
  const std::string status =
      status_v && status_v->type == JsonValue::Type::String ? status_v->string : "unknown";
  const JsonValue* units_v = summary->find("units");
  const std::string length_unit =
      units_v && units_v->type == JsonValue::Type::String ? units_v->string : "";
  s.viewer_built_in = report_viewer_built_in();

  std::string mesh_json;
  if (in.flat && !in.flat->charts.empty()) mesh_json = mesh_data_json(*in.flat, options, s);
  s.warnings = report_html_warnings(in.flat, options);

  std::ostringstream os;
  os << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
     << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
     << "<title>cutflow report: " << markup_escape(in.title) << "</title>\n"
     << "<style>\n"
     << report_assets::report_css() << "</style>\n";
  // First of all: count console errors and uncaught errors, for people and for the tests.
  os << "<script>\n(function () {\n  var count = 0;\n  function note(msg) {\n    count += 1;\n"
        "    if (document.body) document.body.setAttribute('data-console-errors', String(count));\n"
        "    window.cutflowErrors = (window.cutflowErrors || []).concat([String(msg)]);\n  }\n"
        "  var original = console.error;\n"
        "  console.error = function () { note(Array.prototype.join.call(arguments, ' ')); "
        "return original.apply(console, arguments); };\n"
        "  window.addEventListener('error', function (e) { note(e.message); });\n"
        "  window.addEventListener('unhandledrejection', function (e) { note(e.reason); });\n"
        "  window.cutflowErrorCount = function () { return count; };\n})();\n</script>\n";
  os << "<style>\n";  // each panel of the pattern in its chart's colour, as in the 3D view
  if (in.flat)
    for (size_t c = 0; c < in.flat->charts.size(); ++c)
      os << "#panel_" << c << " .outline { fill: " << hex_color(static_cast<int>(c))
         << "; fill-opacity: 0.35 }\n";
  os << "</style>\n</head>\n";

  os << "<body data-status=\"loading\" data-console-errors=\"0\" data-report-status=\""
     << markup_escape(status) << "\" data-faces=\"" << s.faces << "\" data-faces-shown=\""
     << s.faces_shown << "\" data-decimated=\"" << (s.decimated ? "true" : "false")
     << "\" data-viewer=\""
     << (s.viewer_built_in ? "three.js " + report_assets::three_version() : std::string("none"))
     << "\">\n";
  os << "<header class=\"cf-header\"><h1>cutflow report: " << markup_escape(in.title) << "</h1>"
     << "<span id=\"run-status\" class=\"cf-badge cf-badge-" << markup_escape(status) << "\">"
     << markup_escape(status) << "</span></header>\n";
  os << "<main class=\"cf-main\">\n";

  // The 3D view and the pattern, side by side.
  os << "<section class=\"cf-views\">\n<div class=\"cf-card cf-view3d\"><h2>Mesh and cut</h2>\n";
  if (!mesh_json.empty()) {
    os << "<div id=\"viewer\" class=\"cf-viewer\"><canvas id=\"view3d\"></canvas>"
       << "<div id=\"viewer-message\" class=\"cf-viewer-message\">"
       << (s.viewer_built_in ? "Loading the 3D view…"
                             : "This cutflow was built without three.js: no 3D view.")
       << "</div></div>\n"
       << "<div class=\"cf-controls\"><button id=\"colour-mode\" type=\"button\">Colour by "
          "distortion</button>"
       << " <button id=\"reset-view\" type=\"button\">Reset view</button>"
       << " <span id=\"legend\" class=\"cf-legend\">colour: chart</span></div>\n"
       << "<p class=\"cf-note\">Drag to orbit, scroll to zoom, right-drag to pan. Dark red lines: "
          "the cut. "
       << "Hover a panel of the pattern to find it on the mesh.";
    if (s.decimated)
      os << " <strong id=\"decimated-note\">Decimated for display: " << s.faces_shown << " of "
         << s.faces << " faces shown.</strong>";
    os << "</p>\n";
  } else {
    os << "<p id=\"viewer-message\" class=\"cf-note\">No flattened charts (--no-flatten or a "
          "failed run): no 3D view.</p>\n";
  }
  os << "</div>\n<div class=\"cf-card cf-pattern\"><h2>Pattern</h2>\n";
  if (!in.pattern_svg.empty())
    os << "<div id=\"pattern\" class=\"cf-pattern-box\">\n"
       << inline_svg(in.pattern_svg) << "</div>\n"
       << "<p class=\"cf-note\">pattern.svg as written (true scale when printed from that "
          "file).</p>\n";
  else
    os << "<p id=\"pattern\" class=\"cf-note\">No pattern.</p>\n";
  os << "</div>\n</section>\n";

  // Summary: warnings first, then the metrics.
  os << "<section class=\"cf-card\" id=\"summary\"><h2>Summary</h2>\n";
  const JsonValue* warnings = summary->find("warnings");
  std::vector<std::string> all_warnings;
  if (warnings)
    for (const JsonValue& w : warnings->array) all_warnings.push_back(scalar_text(w));
  for (const std::string& w : s.warnings)
    if (std::find(all_warnings.begin(), all_warnings.end(), w) == all_warnings.end())
      all_warnings.push_back(w);
  if (const JsonValue* err = report.find("error"))
    all_warnings.insert(all_warnings.begin(), "error: " + scalar_text(*err));
  os << "<ul id=\"warnings\" class=\"cf-warnings\" data-count=\"" << all_warnings.size() << "\">\n";
  for (const std::string& w : all_warnings)
    os << "<li class=\"cf-warning\">" << markup_escape(w) << "</li>\n";
  if (all_warnings.empty()) os << "<li class=\"cf-ok\">No warnings.</li>\n";
  os << "</ul>\n<table id=\"metrics\" class=\"cf-table\"><tbody>\n";
  table_rows(os, *summary, "", length_unit, {"warnings"});
  if (const JsonValue* input = report.find("input")) {
    for (const char* k : {"path", "vertices", "faces"})
      if (const JsonValue* v = input->find(k))
        os << "<tr><th>input." << k << "</th><td>" << markup_escape(scalar_text(*v))
           << "</td><td></td></tr>\n";
  }
  os << "</tbody></table>\n</section>\n";

  // Plots over iterations.
  std::vector<double> it, e_total, e_dist, cut_len;
  if (const JsonValue* iters = report.find("iterations"))
    for (const JsonValue& r : iters->array) {
      auto get = [&](const char* k) {
        const JsonValue* v = r.find(k);
        return v && v->type == JsonValue::Type::Number ? v->number : std::nan("");
      };
      it.push_back(get("iter"));
      e_total.push_back(get("E_total"));
      e_dist.push_back(get("E_distortion"));
      cut_len.push_back(get("cut_length"));
    }
  os << "<section class=\"cf-card\" id=\"plots\"><h2>Over iterations</h2>\n<div "
        "class=\"cf-plots\">\n"
     << plot_svg("E_total", "E_total", it, e_total)
     << plot_svg("E_distortion", "E_distortion", it, e_dist)
     << plot_svg(
            "cut_length",
            "cut length (" + (length_unit.empty() ? std::string("input units") : length_unit) + ")",
            it, cut_len)
     << "</div>\n</section>\n";

  // Time per stage: the flow's stages summed over the iterations, then flattening and the total.
  os << "<section class=\"cf-card\" id=\"stages\"><h2>Time per stage</h2>\n<table "
        "class=\"cf-table\"><tbody>\n";
  std::vector<std::pair<std::string, double>> stages;
  if (const JsonValue* iters = report.find("iterations"))
    for (const JsonValue& r : iters->array)
      if (const JsonValue* st = r.find("stages"))
        for (const auto& [k, v] : st->object) {
          auto hit = std::find_if(stages.begin(), stages.end(),
                                  [&](const auto& p) { return p.first == k; });
          if (hit == stages.end())
            stages.emplace_back(k, v.number);
          else
            hit->second += v.number;
        }
  for (const auto& [k, sec] : stages)
    os << "<tr><th>flow: " << markup_escape(k) << "</th><td>" << num(sec)
       << "</td><td>s</td></tr>\n";
  if (const JsonValue* fin = report.find("final"))
    if (const JsonValue* v = fin->find("flatten_seconds"))
      os << "<tr><th>flattening</th><td>" << markup_escape(scalar_text(*v))
         << "</td><td>s</td></tr>\n";
  if (const JsonValue* v = report.find("total_seconds"))
    os << "<tr><th>total</th><td>" << markup_escape(scalar_text(*v)) << "</td><td>s</td></tr>\n";
  os << "</tbody></table>\n</section>\n";

  // Options.
  os << "<section class=\"cf-card\" id=\"options\"><h2>Options</h2>\n<table "
        "class=\"cf-table\"><tbody>\n";
  if (const JsonValue* opts = report.find("options")) table_rows(os, *opts, "", "");
  os << "</tbody></table>\n";
  if (s.viewer_built_in)
    os << "<p class=\"cf-note\">3D view: three.js " << report_assets::three_version()
       << " (MIT licence, included below in this file's source).</p>\n";
  os << "</section>\n</main>\n";

  if (!mesh_json.empty()) {
    os << "<script type=\"application/json\" id=\"mesh-data\">" << mesh_json << "</script>\n";
    if (s.viewer_built_in) {
      os << "<!-- three.js " << report_assets::three_version() << " licence:\n"
         << script_safe(report_assets::three_license()) << "\n-->\n";
      os << "<script>\n" << script_safe(report_assets::three_js()) << "\n</script>\n";
      os << "<script>\n" << script_safe(report_assets::orbit_controls_js()) << "\n</script>\n";
    }
    os << "<script>\n" << script_safe(report_assets::viewer_js()) << "\n</script>\n";
  } else {
    os << "<script>document.body.setAttribute('data-status', 'ready');</script>\n";
  }
  os << "</body>\n</html>\n";
  std::string html = os.str();
  s.bytes = html.size();
  if (out) *out = s;
  return html;
}

ReportHtmlSummary write_report_html(const std::string& path, const ReportHtmlInput& input,
                                    const ReportHtmlOptions& options) {
  ReportHtmlSummary s;
  const std::string html = report_html(input, options, &s);
  write_file_atomically(path, html);
  return s;
}

}  // namespace cutflow
