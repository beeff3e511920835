#include "cutflow/flatten/write_pattern.h"

#include "cutflow/core/atomic_file.h"
#include "cutflow/core/errors.h"
#include "cutflow/core/json_writer.h"
#include "cutflow/core/markup_escape.h"

#include "pattern_paper.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <unordered_map>

namespace cutflow {

namespace {

std::uint64_t edge_key(int a, int b) {
  return (static_cast<std::uint64_t>(std::min(a, b)) << 32) |
         static_cast<std::uint32_t>(std::max(a, b));
}

std::string fmt(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", x);
  return buf;
}

// A boundary edge occurrence: chart and position in its boundary loop.
struct Occ {
  int chart = -1, pos = -1;
};

}  // namespace

std::vector<SeamLabel> pattern_seams(const FlattenResult& result) {
  const int nc = static_cast<int>(result.charts.size());
  // Every boundary edge, keyed by its cut-mesh vertex pair: a seam edge occurs twice (both
  // panels, or both sides of an extra cut), a mesh-boundary edge once.
  std::unordered_map<std::uint64_t, std::vector<Occ>> occ;
  for (int c = 0; c < nc; ++c) {
    const Chart& ch = result.charts[c];
    const int nb = static_cast<int>(ch.boundary.size());
    for (int j = 0; j < nb; ++j)
      occ[edge_key(ch.vertex_to_cut[ch.boundary[j]], ch.vertex_to_cut[ch.boundary[(j + 1) % nb]])]
          .push_back({c, j});
  }
  std::vector<std::vector<Occ>> mate(nc);
  for (int c = 0; c < nc; ++c) {
    const Chart& ch = result.charts[c];
    const int nb = static_cast<int>(ch.boundary.size());
    mate[c].resize(nb);
    for (int j = 0; j < nb; ++j) {
      const auto& list = occ[edge_key(ch.vertex_to_cut[ch.boundary[j]],
                                      ch.vertex_to_cut[ch.boundary[(j + 1) % nb]])];
      for (const Occ& o : list)
        if (o.chart != c || o.pos != j) mate[c][j] = o;
    }
  }
  // Runs: maximal chains of consecutive edges whose mates are consecutive (in reverse, since the
  // mating panel walks the seam the other way) on one chart. run[c][j] numbers them per chart.
  auto continues = [&](int c, int j) {  // does edge j continue the run of edge j−1?
    const int nb = static_cast<int>(mate[c].size());
    const Occ a = mate[c][(j + nb - 1) % nb], b = mate[c][j];
    if (a.chart < 0 || b.chart < 0) return a.chart < 0 && b.chart < 0;
    if (b.chart == c && b.pos == (j + nb - 1) % nb) return false;  // the tip of a slit
    const int nm = static_cast<int>(mate[b.chart].size());
    return a.chart == b.chart && (b.pos + 1) % nm == a.pos;
  };
  std::vector<std::vector<int>> run(nc);
  std::vector<std::vector<std::vector<int>>> runs(nc);  // per chart, per run: edge positions
  for (int c = 0; c < nc; ++c) {
    const int nb = static_cast<int>(mate[c].size());
    run[c].assign(nb, -1);
    int start = 0;
    while (start < nb && continues(c, start)) ++start;
    if (start == nb) start = 0;  // one run around the whole loop
    for (int i = 0; i < nb; ++i) {
      const int j = (start + i) % nb;
      if (i == 0 || !continues(c, j)) runs[c].emplace_back();
      run[c][j] = static_cast<int>(runs[c].size()) - 1;
      runs[c].back().push_back(j);
    }
  }
  // Label each run with a mate, and the mate's run with the same label.
  std::vector<SeamLabel> seams;
  std::map<std::pair<int, int>, bool> labelled;
  // The anchor of both labels is the same seam edge (the run's middle edge and its mate), so the
  // two labels mark matching points of the seam.
  auto anchor = [&](int c, int j, Eigen::Vector2d& pos, Eigen::Vector2d& inward) {
    const Chart& ch = result.charts[c];
    const int nb = static_cast<int>(ch.boundary.size());
    const Eigen::Vector2d p = ch.uv.row(ch.boundary[j]).transpose(),
                          q = ch.uv.row(ch.boundary[(j + 1) % nb]).transpose();
    pos = 0.5 * (p + q);
    const Eigen::Vector2d d = q - p;
    inward = d.norm() > 0 ? Eigen::Vector2d(-d.y(), d.x()) / d.norm() : Eigen::Vector2d(0, 0);
  };
  for (int c = 0; c < nc; ++c)
    for (size_t r = 0; r < runs[c].size(); ++r) {
      const std::vector<int>& edges = runs[c][r];
      const Occ m = mate[c][edges[edges.size() / 2]];
      if (m.chart < 0 || labelled[{c, static_cast<int>(r)}]) continue;
      const int mr = run[m.chart][m.pos];
      labelled[{c, static_cast<int>(r)}] = labelled[{m.chart, mr}] = true;
      SeamLabel s;
      s.label = "A" + std::to_string(seams.size() + 1);
      s.chart[0] = c;
      s.chart[1] = m.chart;
      anchor(c, edges[edges.size() / 2], s.position[0], s.inward[0]);
      anchor(m.chart, m.pos, s.position[1], s.inward[1]);
      s.edges[0] = edges;
      for (int j : edges)
        s.edges[1].push_back(mate[c][j].chart == m.chart ? mate[c][j].pos : m.pos);
      const Chart& ch = result.charts[c];
      const int nb = static_cast<int>(ch.boundary.size());
      for (int j : edges)
        s.length +=
            (ch.disk.V.row(ch.boundary[j]) - ch.disk.V.row(ch.boundary[(j + 1) % nb])).norm();
      seams.push_back(s);
    }
  return seams;
}

Eigen::MatrixX2d offset_polygon(const Eigen::MatrixX2d& polygon, double d) {
  // Drop repeated points so that every edge has a direction.
  std::vector<Eigen::Vector2d> p;
  for (int i = 0; i < polygon.rows(); ++i) {
    const Eigen::Vector2d x = polygon.row(i).transpose();
    if (p.empty() || (x - p.back()).norm() > 1e-14) p.push_back(x);
  }
  while (p.size() > 1 && (p.front() - p.back()).norm() <= 1e-14) p.pop_back();
  const int n = static_cast<int>(p.size());
  if (n < 3) return polygon;
  std::vector<Eigen::Vector2d> normal(n);  // outward (right of the edge for a CCW polygon)
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d e = (p[(i + 1) % n] - p[i]).normalized();
    normal[i] = Eigen::Vector2d(e.y(), -e.x());
  }
  std::vector<Eigen::Vector2d> out;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d& n0 = normal[(i + n - 1) % n];
    const Eigen::Vector2d& n1 = normal[i];
    const Eigen::Vector2d m = n0 + n1;
    const double c = m.norm() > 1e-12 ? m.normalized().dot(n1) : 0.0;
    if (c >= 0.25) {
      out.push_back(p[i] + d / c * m.normalized());  // miter: length d / cos(half turn)
    } else {
      out.push_back(p[i] + d * n0);  // bevel instead of a miter longer than 4d
      out.push_back(p[i] + d * n1);
    }
  }
  Eigen::MatrixX2d r(static_cast<Eigen::Index>(out.size()), 2);
  for (size_t i = 0; i < out.size(); ++i) r.row(static_cast<Eigen::Index>(i)) = out[i].transpose();
  return r;
}

void write_pattern_obj(const std::string& path, const FlattenResult& result,
                       const TriangleMesh& positions) {
  std::ostringstream os;
  os << "# cutflow flat pattern: " << result.charts.size() << " charts\n";
  char buf[128];
  for (int i = 0; i < positions.num_vertices(); ++i) {
    std::snprintf(buf, sizeof buf, "v %.10g %.10g %.10g\n", positions.V(i, 0), positions.V(i, 1),
                  positions.V(i, 2));
    os << buf;
  }
  // One vt per face corner, in chart order, so that the faces of a group are contiguous.
  long vt = 0;
  std::ostringstream faces;
  for (size_t c = 0; c < result.charts.size(); ++c) {
    const Chart& ch = result.charts[c];
    faces << "g chart_" << c << "\n";
    for (int f = 0; f < ch.disk.num_faces(); ++f) {
      faces << "f";
      for (int k = 0; k < 3; ++k) {
        const Eigen::RowVector2d t = ch.uv.row(ch.disk.F(f, k));
        // Round-trip precision: with 10 digits a sliver at a layout offset of ~16 (artdemo, area
        // ~1e-11) read back with a negative area, a flip in the file that the report did not count.
        std::snprintf(buf, sizeof buf, "vt %.17g %.17g\n", t[0], t[1]);
        os << buf;
        faces << ' ' << ch.vertex_to_cut[ch.disk.F(f, k)] + 1 << '/' << ++vt;
      }
      faces << "\n";
    }
  }
  // Faces of skipped patches keep their place in the mesh, without texture coordinates.
  bool any_skipped = false;
  for (int f = 0; f < positions.num_faces(); ++f) {
    if (f < static_cast<int>(result.face_chart.size()) && result.face_chart[f] >= 0) continue;
    if (!any_skipped) faces << "g unflattened\n";
    any_skipped = true;
    faces << "f " << positions.F(f, 0) + 1 << ' ' << positions.F(f, 1) + 1 << ' '
          << positions.F(f, 2) + 1 << "\n";
  }
  os << faces.str();
  write_file_atomically(path, os.str());
}

namespace {

using pattern::Paper;
using pattern::PaperPanel;
using pattern::PlacedText;

std::string pt(const Eigen::Vector2d& p) { return fmt(p.x()) + " " + fmt(p.y()); }

std::string loop_d(const std::vector<Eigen::Vector2d>& loop, const Eigen::Vector2d& off) {
  std::string d;
  for (size_t i = 0; i < loop.size(); ++i) d += (i ? " L " : "M ") + pt(loop[i] + off);
  return d + " Z";
}

// Shortest decimal form of a length for people: 3 significant digits, no trailing zeros.
std::string nice(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", x);
  return buf;
}

void emit_text(std::ostringstream& os, const PlacedText& t, const Eigen::Vector2d& off) {
  const Eigen::Vector2d c = t.box.center + off;
  const double angle = std::atan2(t.box.axis.y(), t.box.axis.x()) * 180.0 / M_PI;
  os << "<text class=\"" << t.css_class << "\" x=\"" << fmt(c.x()) << "\" y=\""
     << fmt(c.y() + pattern::kBaselineBelowCenter * t.size) << "\" font-size=\"" << fmt(t.size)
     << "\" textLength=\"" << fmt(2 * t.box.half_width)
     << "\" lengthAdjust=\"spacingAndGlyphs\" text-anchor=\"middle\"";
  if (std::abs(angle) > 1e-6) os << " transform=\"rotate(" << fmt(angle) << " " << pt(c) << ")\"";
  os << ">" << markup_escape(t.text) << "</text>\n";
}

// A horizontal text centred at (x, y_center), shrunk to at most `max_width` mm.
PlacedText footer_text(const std::string& text, const std::string& css, double x, double y,
                       double size, double max_width) {
  PlacedText t;
  t.text = text;
  t.css_class = css;
  t.size = std::min(size, max_width / (pattern::kGlyphAdvance * std::max<size_t>(text.size(), 1)));
  t.box.center = Eigen::Vector2d(x, y);
  t.box.half_width = 0.5 * pattern::kGlyphAdvance * text.size() * t.size;
  t.box.half_height = 0.5 * t.size;
  return t;
}

const char* kStyle =
    "<style>\n"
    "  .outline { fill: none; stroke: #000; stroke-width: 0.3; stroke-linejoin: round }\n"
    "  .fallback .outline { stroke: #c00; stroke-dasharray: 3 1.5 }\n"
    "  .allowance { fill: none; stroke: #666; stroke-width: 0.2; stroke-dasharray: 2 1 }\n"
    "  .notch { fill: none; stroke: #000; stroke-width: 0.3 }\n"
    "  .sheet { fill: none; stroke: #bbb; stroke-width: 0.3; stroke-dasharray: 4 2 }\n"
    "  .bar { fill: none; stroke: #000; stroke-width: 0.4 }\n"
    "  text { font-family: 'DejaVu Sans Mono', 'Liberation Mono', monospace; fill: #000 }\n"
    "  .seam-label { fill: #1f4e9c }\n"
    "  .panel-id { fill: #a3161a; font-weight: bold }\n"
    "  .footer, .scale-text, .page-label { fill: #333 }\n"
    "</style>\n";

struct ScaleBar {
  double length_mm = 0;  // on paper
  std::string text, scale;
};

ScaleBar scale_bar(const Paper& paper, const PatternSvgOptions& o, double max_length) {
  ScaleBar b;
  const double s = paper.mm_per_unit;
  // A round real length whose bar is at most max_length on paper.
  auto round_down = [](double x) {
    const double base = std::pow(10.0, std::floor(std::log10(x)));
    for (double m : {5.0, 2.0, 1.0})
      if (m * base <= x * (1 + 1e-12)) return m * base;
    return base;
  };
  if (o.unit_mm > 0) {
    const double ratio = o.unit_mm / s;  // real mm per paper mm
    const double real_mm = round_down(max_length * ratio);
    b.length_mm = real_mm / ratio;
    if (std::abs(ratio - 1) < 1e-9) {
      b.scale = "1:1";
      b.text = "scale 1:1 (true size), bar " + nice(b.length_mm) + " mm";
    } else {
      b.scale = ratio > 1 ? "1:" + nice(ratio) : nice(1 / ratio) + ":1";
      b.text = "scale " + b.scale + ", bar " + nice(b.length_mm) +
               " mm = " + nice(real_mm / o.unit_mm) + " " + o.unit;
    }
  } else {
    const double units = round_down(max_length / s);
    b.length_mm = units * s;
    b.scale = "1 unit = " + nice(s) + " mm";
    b.text = "bar " + nice(b.length_mm) + " mm = " + nice(units) +
             (units == 1 ? " unit" : " units") + " (1 unit = " + nice(s) + " mm" +
             (paper.fitted ? (paper.pages.size() <= 1 ? ", fitted to the sheet)"
                                                      : ", too many panels for one sheet)")
                           : ")");
  }
  return b;
}

// The footer of a sheet whose top-left corner is `o` and width w: scale bar and a note.
void emit_footer(std::ostringstream& os, const Paper& paper, const PatternSvgOptions& opt,
                 const Eigen::Vector2d& o, double w, double y_top, const std::string& note) {
  const double x0 = o.x() + paper.margin, avail = w - 2 * paper.margin;
  const ScaleBar bar = scale_bar(paper, opt, std::min(100.0, 0.4 * avail));
  const double yb = y_top + 2.5;
  os << "<g id=\"scale-bar\" data-length-mm=\"" << fmt(bar.length_mm) << "\" data-mm-per-unit=\""
     << nice(paper.mm_per_unit) << "\" data-scale=\"" << markup_escape(bar.scale) << "\">\n"
     << "<path class=\"bar\" d=\"M " << pt({x0, yb}) << " L " << pt({x0 + bar.length_mm, yb})
     << " M " << pt({x0, yb - 1.2}) << " L " << pt({x0, yb + 1.2}) << " M "
     << pt({x0 + bar.length_mm, yb - 1.2}) << " L " << pt({x0 + bar.length_mm, yb + 1.2})
     << "\"/>\n";
  const double tw = avail - bar.length_mm - 3;
  PlacedText t = footer_text(bar.text, "scale-text", 0, yb, 2.8, tw);
  t.box.center.x() = x0 + bar.length_mm + 3 + t.box.half_width;
  emit_text(os, t, {0, 0});
  os << "</g>\n";
  emit_text(os, footer_text(note, "footer", x0 + 0.5 * avail, y_top + 6.8, 2.4, avail), {0, 0});
}

// `clip_lo`/`clip_hi`: only the texts centred in this rectangle (one tile of a large panel).
void emit_panel(std::ostringstream& os, const PaperPanel& p, const Eigen::Vector2d& off,
                const Eigen::Vector2d& clip_lo = Eigen::Vector2d(-1e300, -1e300),
                const Eigen::Vector2d& clip_hi = Eigen::Vector2d(1e300, 1e300)) {
  // A chart that needed a fallback (not its conformal map) is marked: class and data-method on
  // its group, a red dashed outline.
  os << "<g id=\"panel_" << p.chart << "\" class=\"panel" << (p.fallback.empty() ? "" : " fallback")
     << (p.fallback.empty() ? "" : "\" data-method=\"" + p.fallback) << "\">\n"
     << "<path class=\"outline\" fill=\"none\" stroke=\"#000\" d=\"" << loop_d(p.outline, off)
     << "\"/>\n";
  if (!p.allowance.empty())
    os << "<path class=\"allowance\" fill=\"none\" stroke=\"#666\" d=\"" << loop_d(p.allowance, off)
       << "\"/>\n";
  if (!p.notches.empty()) {
    os << "<path class=\"notch\" fill=\"none\" stroke=\"#000\" d=\"";
    for (size_t i = 0; i < p.notches.size(); ++i)
      os << (i ? " " : "") << "M " << pt(p.notches[i][0] + off) << " L "
         << pt(p.notches[i][1] + off);
    os << "\"/>\n";
  }
  for (const PlacedText& t : p.texts) {
    const Eigen::Vector2d c = t.box.center + off;
    if (c.x() >= clip_lo.x() && c.y() >= clip_lo.y() && c.x() < clip_hi.x() && c.y() < clip_hi.y())
      emit_text(os, t, off);
  }
  os << "</g>\n";
}

std::string svg_open(double x, double y, double w, double h) {
  std::ostringstream os;
  os << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
     << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << fmt(w) << "mm\" height=\"" << fmt(h)
     << "mm\" viewBox=\"" << fmt(x) << " " << fmt(y) << " " << fmt(w) << " " << fmt(h) << "\">\n"
     << kStyle << "<rect x=\"" << fmt(x) << "\" y=\"" << fmt(y) << "\" width=\"" << fmt(w)
     << "\" height=\"" << fmt(h) << "\" fill=\"#fff\"/>\n";
  return os.str();
}

std::string comment(const Paper& paper, const PatternSvgOptions& o) {
  return "<!-- cutflow sewing pattern: " + std::to_string(paper.panels.size()) + " panels, " +
         nice(paper.mm_per_unit) + " mm per input unit" +
         (o.unit.empty() ? "" : " (input in " + o.unit + ")") + ", sheet " + o.sheet.name + " " +
         nice(paper.sheet_w) + " x " + nice(paper.sheet_h) + " mm, " +
         std::to_string(paper.pages.size()) +
         " sheet(s). Seam labels match across panels; notches on both "
         "partners of a seam are at the same arc lengths. -->\n";
}

std::string note_text(const Paper& paper, const PatternSvgOptions& o, const std::string& where) {
  return "cutflow pattern" + where + ", " + std::to_string(paper.panels.size()) +
         " panels, sheet " + o.sheet.name + ". Sew equal labels together, notches aligned.";
}

// One sheet as its own document.
std::string page_svg(const Paper& paper, const PatternSvgOptions& o, int k) {
  const pattern::Page& pg = paper.pages[k];
  const double w = paper.sheet_w, h = paper.sheet_h;
  std::ostringstream os;
  os << svg_open(pg.origin.x(), pg.origin.y(), w, h) << comment(paper, o);
  const int n = static_cast<int>(paper.pages.size());
  std::string where = n > 1 ? ", sheet " + std::to_string(k + 1) + " of " + std::to_string(n) : "";
  if (pg.panel_tile >= 0) {
    // One tile of a panel larger than a sheet: the panel clipped to the printable area.
    const Eigen::Vector2d lo = pg.origin + Eigen::Vector2d(paper.margin, paper.margin);
    const double pw = w - 2 * paper.margin, ph = h - 2 * paper.margin - paper.footer;
    os << "<defs><clipPath id=\"printable\"><rect x=\"" << fmt(lo.x()) << "\" y=\"" << fmt(lo.y())
       << "\" width=\"" << fmt(pw) << "\" height=\"" << fmt(ph) << "\"/></clipPath></defs>\n"
       << "<rect class=\"sheet\" x=\"" << fmt(lo.x()) << "\" y=\"" << fmt(lo.y()) << "\" width=\""
       << fmt(pw) << "\" height=\"" << fmt(ph) << "\"/>\n<g clip-path=\"url(#printable)\">\n";
    for (const PaperPanel& p : paper.panels)
      if (p.chart == pg.panel_tile) {
        emit_panel(os, p, p.offset, lo, lo + Eigen::Vector2d(pw, ph));
        where += ", panel P" + std::to_string(p.chart) + " tile " + std::to_string(pg.tile_x + 1) +
                 "," + std::to_string(pg.tile_y + 1) + " of " + std::to_string(p.tiles_x) + "x" +
                 std::to_string(p.tiles_y) + " (tape edge to edge)";
      }
    os << "</g>\n";
  } else {
    for (const PaperPanel& p : paper.panels)
      if (p.page == k) emit_panel(os, p, p.offset);
  }
  emit_footer(os, paper, o, pg.origin, w, pg.origin.y() + h - paper.margin - paper.footer,
              note_text(paper, o, where));
  os << "</svg>\n";
  return os.str();
}

// Every sheet side by side, the sheets outlined, one footer below.
std::string board_svg(const Paper& paper, const PatternSvgOptions& o) {
  if (paper.pages.size() <= 1) {
    if (!paper.pages.empty()) return page_svg(paper, o, 0);
  }
  const double w = paper.board.x(), h = paper.board.y() + paper.margin + paper.footer;
  std::ostringstream os;
  os << svg_open(0, 0, w, h) << comment(paper, o);
  for (size_t k = 0; k < paper.pages.size(); ++k) {
    const pattern::Page& pg = paper.pages[k];
    const double pw = paper.sheet_w - 2 * paper.margin,
                 ph = paper.sheet_h - 2 * paper.margin - paper.footer;
    if (pg.panel_tile < 0) {
      os << "<rect class=\"sheet\" x=\"" << fmt(pg.origin.x()) << "\" y=\"" << fmt(pg.origin.y())
         << "\" width=\"" << fmt(paper.sheet_w) << "\" height=\"" << fmt(paper.sheet_h) << "\"/>\n";
      emit_text(os,
                footer_text("sheet " + std::to_string(k + 1), "page-label",
                            pg.origin.x() + 0.5 * paper.sheet_w, pg.origin.y() + 0.5 * paper.margin,
                            3, pw),
                {0, 0});
    } else {
      os << "<rect class=\"sheet\" x=\"" << fmt(pg.origin.x() + paper.margin) << "\" y=\""
         << fmt(pg.origin.y() + paper.margin) << "\" width=\"" << fmt(pw) << "\" height=\""
         << fmt(ph) << "\"/>\n";
      if (pg.tile_y == 0)
        emit_text(os,
                  footer_text("sheet " + std::to_string(k + 1), "page-label",
                              pg.origin.x() + paper.margin + 0.5 * pw,
                              pg.origin.y() + 0.5 * paper.margin, 3, pw),
                  {0, 0});
    }
  }
  for (const PaperPanel& p : paper.panels) emit_panel(os, p, p.offset);
  emit_footer(os, paper, o, {0, 0}, std::max(w, 120.0), paper.board.y() + paper.margin * 0.5,
              note_text(paper, o,
                        ", all " + std::to_string(paper.pages.size()) +
                            " sheets (pattern-N.svg to print)"));
  os << "</svg>\n";
  return os.str();
}

// pattern.dxf: the whole layout in mm (DXF R12, y up): outlines and allowances as closed
// POLYLINEs, notches as LINEs, panel ids and seam labels as TEXT, on layers OUTLINE,
// ALLOWANCE, NOTCH and LABEL.
std::string pattern_dxf(const Paper& paper) {
  std::ostringstream os;
  auto g = [&](int code, const std::string& v) { os << code << "\n" << v << "\n"; };
  auto num = [&](double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4f", x);
    return std::string(buf);
  };
  const double H = paper.board.y();
  auto point = [&](int code, const Eigen::Vector2d& p) {
    g(code, num(p.x()));
    g(code + 10, num(H - p.y()));
  };
  g(0, "SECTION");
  g(2, "HEADER");
  g(9, "$ACADVER");
  g(1, "AC1009");
  g(9, "$INSUNITS");
  g(70, "4");  // millimetres
  g(0, "ENDSEC");
  g(0, "SECTION");
  g(2, "ENTITIES");
  auto polyline = [&](const std::vector<Eigen::Vector2d>& loop, const Eigen::Vector2d& off,
                      const char* layer) {
    g(0, "POLYLINE");
    g(8, layer);
    g(66, "1");
    g(70, "1");  // closed
    for (const auto& p : loop) {
      g(0, "VERTEX");
      g(8, layer);
      point(10, p + off);
    }
    g(0, "SEQEND");
    g(8, layer);
  };
  for (const PaperPanel& p : paper.panels) {
    polyline(p.outline, p.offset, "OUTLINE");
    if (!p.allowance.empty()) polyline(p.allowance, p.offset, "ALLOWANCE");
    for (const auto& n : p.notches) {
      g(0, "LINE");
      g(8, "NOTCH");
      point(10, n[0] + p.offset);
      point(11, n[1] + p.offset);
    }
    for (const PlacedText& t : p.texts) {
      // Start of the baseline, in the y-down frame, then flipped.
      const Eigen::Vector2d u = t.box.axis, v(-u.y(), u.x());
      const Eigen::Vector2d start = t.box.center + p.offset - u * t.box.half_width +
                                    v * (pattern::kBaselineBelowCenter * t.size);
      g(0, "TEXT");
      g(8, "LABEL");
      point(10, start);
      g(40, num(0.72 * t.size));  // cap height of the font size
      g(1, t.text);
      g(50, num(std::atan2(-u.y(), u.x()) * 180.0 / M_PI));
    }
  }
  g(0, "ENDSEC");
  g(0, "EOF");
  return os.str();
}

struct Laid {
  Paper paper;
  std::vector<SeamLabel> seams;
  int skipped = 0;
};

Laid lay_out(const FlattenResult& result, const PatternSvgOptions& o) {
  Laid l;
  l.paper = pattern::lay_out_paper(result, o);
  l.seams = pattern_seams(result);
  l.skipped = pattern::place_labels(result, l.seams, o, l.paper);
  return l;
}

// seams.json: every seam with both sides' boundary ranges, for cutting and sewing software.
std::string seams_json(const FlattenResult& result, const Laid& l, const PatternSvgOptions& o) {
  JsonWriter j;
  j.begin_object();
  j.field("units_note", "lengths *_mm are on paper (as printed); length_3d is in input units");
  if (o.unit.empty())
    j.key("input_unit").null();
  else
    j.field("input_unit", o.unit);
  j.field("mm_per_unit", l.paper.mm_per_unit);
  j.field("sheet", o.sheet.name).field("sheets", static_cast<long>(l.paper.pages.size()));
  std::vector<int> panel_of_chart(result.charts.size(), -1);
  std::vector<std::vector<double>> cum(result.charts.size());
  j.key("panels").begin_array();
  for (size_t i = 0; i < l.paper.panels.size(); ++i) {
    const PaperPanel& p = l.paper.panels[i];
    panel_of_chart[p.chart] = static_cast<int>(i);
    std::vector<double>& c = cum[p.chart];
    c.assign(1, 0.0);
    for (size_t v = 0; v < p.outline.size(); ++v)
      c.push_back(c.back() + (p.outline[(v + 1) % p.outline.size()] - p.outline[v]).norm());
    double area = 0;
    for (size_t v = 0; v < p.outline.size(); ++v) {
      const Eigen::Vector2d &a = p.outline[v], &b = p.outline[(v + 1) % p.outline.size()];
      area += 0.5 * (a.x() * b.y() - a.y() * b.x());
    }
    j.begin_object().field("panel", p.chart).field("id", "panel_" + std::to_string(p.chart));
    j.field("sheet", p.page + 1).field("boundary_points", static_cast<long>(p.outline.size()));
    j.field("perimeter_mm", c.back()).field("area_mm2", std::abs(area));
    j.field("flatten_method", to_string(result.charts[p.chart].method));
    j.end_object();
  }
  j.end_array();
  j.key("seams").begin_array();
  for (const SeamLabel& s : l.seams) {
    j.begin_object().field("label", s.label).field("length_3d", s.length);
    const std::vector<double> marks = pattern::seam_marks(s, 0, o);
    (void)marks;
    j.key("sides").begin_array();
    for (int side = 0; side < 2; ++side) {
      const Chart& ch = result.charts[s.chart[side]];
      const int nb = static_cast<int>(ch.boundary.size());
      const std::vector<int>& e = s.edges[side];
      if (e.empty() || panel_of_chart[s.chart[side]] < 0) continue;
      // The seam as a range of the panel's own boundary order (side 1 runs against side 0).
      const int first = side == 0 ? e.front() : e.back();
      const int last = side == 0 ? e.back() : e.front();
      const std::vector<double>& c = cum[s.chart[side]];
      double len = 0;
      for (int k : e) len += c[k + 1] - c[k];
      j.begin_object().field("panel", s.chart[side]);
      j.field("boundary_start", first)
          .field("boundary_end", (last + 1) % nb)
          .field("edges", static_cast<long>(e.size()));
      j.field("arc_start_mm", c[first])
          .field("arc_end_mm", c[(last + 1) % nb])
          .field("length_mm", len);
      j.end_object();
    }
    j.end_array();
    j.end_object();
  }
  j.end_array();
  j.field("labels_skipped", l.skipped);
  j.end_object();
  return pretty_json(j.str()) + "\n";
}

}  // namespace

std::string pattern_svg(const FlattenResult& result, const PatternSvgOptions& o) {
  const Laid l = lay_out(result, o);
  return board_svg(l.paper, o);
}

void write_pattern_svg(const std::string& path, const FlattenResult& result,
                       const PatternSvgOptions& options) {
  write_file_atomically(path, pattern_svg(result, options));
}

PatternSummary write_pattern_files(const std::string& outdir, const FlattenResult& result,
                                   const PatternSvgOptions& o) {
  const Laid l = lay_out(result, o);
  PatternSummary sum;
  sum.mm_per_unit = l.paper.mm_per_unit;
  sum.scale_text = scale_bar(l.paper, o, 100).scale;
  sum.pages = static_cast<int>(l.paper.pages.size());
  sum.panels = static_cast<int>(l.paper.panels.size());
  sum.seams = static_cast<int>(l.seams.size());
  for (const PaperPanel& p : l.paper.panels) {
    sum.notches += static_cast<int>(p.notches.size());
    for (const PlacedText& t : p.texts) sum.labels_placed += t.css_class == "seam-label";
  }
  sum.labels_skipped = l.skipped;
  if (l.skipped > 0)
    sum.warnings.push_back(
        "pattern: " + std::to_string(l.skipped) + " of " +
        std::to_string(l.skipped + sum.labels_placed) +
        " seam labels found no room inside or beside their panels at " + nice(o.min_label_size) +
        " mm and were left out (their notches are drawn; seams.json lists every seam)");
  write_file_atomically(outdir + "/pattern.svg", board_svg(l.paper, o));
  sum.files.push_back("pattern.svg");
  if (sum.pages > 1)
    for (int k = 0; k < sum.pages; ++k) {
      const std::string name = "pattern-" + std::to_string(k + 1) + ".svg";
      write_file_atomically(outdir + "/" + name, page_svg(l.paper, o, k));
      sum.files.push_back(name);
    }
  // Sheets of an earlier run into the same directory would be mistaken for this one's.
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(outdir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("pattern-", 0) != 0 || name.size() < 13 ||
        name.substr(name.size() - 4) != ".svg")
      continue;
    const std::string num = name.substr(8, name.size() - 12);
    if (num.find_first_not_of("0123456789") != std::string::npos) continue;
    const int k = std::atoi(num.c_str());
    if (sum.pages <= 1 || k > sum.pages) std::filesystem::remove(entry.path(), ec);
  }
  write_file_atomically(outdir + "/pattern.dxf", pattern_dxf(l.paper));
  sum.files.push_back("pattern.dxf");
  write_file_atomically(outdir + "/seams.json", seams_json(result, l, o));
  sum.files.push_back("seams.json");
  return sum;
}

void write_flatten_outputs(const std::string& outdir, const FlattenResult& result,
                           const TriangleMesh& positions, const PatternSvgOptions& options) {
  std::error_code ec;
  std::filesystem::create_directories(outdir, ec);
  if (ec) throw IoError(outdir + ": cannot create directory (" + ec.message() + ")");
  write_pattern_obj(outdir + "/pattern.obj", result, positions);
  write_pattern_files(outdir, result, options);
  const DistortionMetrics& m = result.metrics;
  JsonWriter j;
  j.begin_object()
      .field("charts", static_cast<int>(result.charts.size()))
      .field("skipped_patches", result.skipped_patches)
      .field("fallbacks", result.fallbacks)
      .field("harmonic_flipped_triangles", result.harmonic_flipped_triangles)
      .field("self_overlapping_boundaries", result.self_overlapping_boundaries)
      .field("cut_length", result.cut_length)
      .field("extra_cut_length", result.extra_cut_length)
      .field("seam_length", m.seam_length)
      .field("flipped_triangles", m.flipped_triangles)
      .field("area_distortion_mean_abs_log", m.area_distortion_mean_abs_log)
      .field("area_distortion_max_abs_log", m.area_distortion_max_abs_log)
      .field("quasi_conformal_mean", m.quasi_conformal_mean)
      .field("quasi_conformal_max", m.quasi_conformal_max)
      .field("symmetric_dirichlet_mean", m.symmetric_dirichlet_mean)
      .field("area_3d", m.area_3d)
      .field("area_2d", m.area_2d);
  j.key("sheet_size")
      .begin_array()
      .value(result.sheet_size.x())
      .value(result.sheet_size.y())
      .end_array();
  j.key("report").begin_array();
  for (const std::string& line : result.report) j.value(line);
  j.end_array().end_object();
  write_file_atomically(outdir + "/flatten_report.json", j.str() + "\n");
}

}  // namespace cutflow
