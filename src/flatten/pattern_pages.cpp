// The pattern on paper: the scale (declared, given, or the largest round one that fits one
// sheet), each chart's frame in millimetres, and shelf packing of the panels onto sheets; a panel
// larger than a sheet is printed on several tiles.

#include "pattern_paper.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/parse_number.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <numeric>

namespace cutflow {

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

SheetSize parse_sheet_size(const std::string& text) {
  const std::string t = lower(text);
  const struct {
    const char* name;
    double w, h;
  } kNamed[] = {{"a4", 210, 297}, {"a3", 297, 420},  {"a2", 420, 594},
                {"a1", 594, 841}, {"a0", 841, 1189}, {"letter", 215.9, 279.4}};
  for (const auto& n : kNamed)
    if (t == n.name) return {text, n.w, n.h};
  // WxHmm
  const std::string err = "--sheet: '" + text +
                          "' is not a sheet size (choices: A4, A3, A2, A1, A0, letter, WxHmm "
                          "with W, H > 0, e.g. 300x450mm)";
  if (t.size() < 5 || t.substr(t.size() - 2) != "mm") throw ArgumentError(err);
  const std::string body = t.substr(0, t.size() - 2);
  const size_t x = body.find('x');
  if (x == std::string::npos) throw ArgumentError(err);
  const std::string ws = body.substr(0, x), hs = body.substr(x + 1);
  const auto wo = parse_double(ws), ho = parse_double(hs);
  if (!wo || !ho) throw ArgumentError(err);
  const double w = *wo, h = *ho;
  // A sheet must leave room inside its margins for a panel and the footer.
  if (!(w > 40 && h > 40 && std::isfinite(w) && std::isfinite(h) && w < 1e6 && h < 1e6))
    throw ArgumentError(err + "; each side must be between 40 mm and 1 km");
  return {text, w, h};
}

double parse_length_unit(const std::string& text) {
  const std::string t = lower(text);
  if (t == "mm") return 1;
  if (t == "cm") return 10;
  if (t == "m") return 1000;
  if (t == "in") return 25.4;
  throw ArgumentError("--units: '" + text + "' is not a unit (choices: mm, cm, m, in)");
}

namespace pattern {

namespace {

constexpr double kNotchLength = 2.5;  // mm, without a seam allowance

// Extra room around an outline for the allowance and the notches, mm.
double outline_padding(double allowance_mm) {
  return (allowance_mm > 0 ? allowance_mm : kNotchLength) + 0.5;
}

void rotate_quarter(PaperPanel& p) {
  // (x, y) ↦ (h − y, x): a proper rotation by 90° in the y-down frame.
  const double h = p.size.y();
  Eigen::Matrix2d R;
  R << 0, -1, 1, 0;
  p.A = R * p.A;
  p.b = R * p.b + Eigen::Vector2d(h, 0);
  for (auto& q : p.outline) q = Eigen::Vector2d(h - q.y(), q.x());
  for (auto& q : p.allowance) q = Eigen::Vector2d(h - q.y(), q.x());
  p.size = Eigen::Vector2d(p.size.y(), p.size.x());
}

struct Shelf {
  double y = 0, height = 0, x_used = 0;
};
struct OpenPage {
  std::vector<Shelf> shelves;
  double y_used = 0;
};

// Shelf packing, tallest first, first fit over the open pages. Returns the page count and sets
// each panel's page and offset within the printable area (tiles for oversized panels).
int pack(std::vector<PaperPanel>& panels, double W, double H, double gutter, int* oversized) {
  std::vector<int> order;
  *oversized = 0;
  for (int i = 0; i < static_cast<int>(panels.size()); ++i) {
    PaperPanel& p = panels[i];
    const bool fits = p.size.x() <= W && p.size.y() <= H;
    const bool fits_turned = p.size.y() <= W && p.size.x() <= H;
    if (!fits && fits_turned) rotate_quarter(p);
    if (fits || fits_turned) {
      p.tiles_x = p.tiles_y = 1;
      order.push_back(i);
      continue;
    }
    // Larger than a sheet: the orientation with the fewest tiles.
    auto tiles = [&](double w, double h) { return std::ceil(w / W) * std::ceil(h / H); };
    if (tiles(p.size.y(), p.size.x()) < tiles(p.size.x(), p.size.y())) rotate_quarter(p);
    p.tiles_x = static_cast<int>(std::ceil(p.size.x() / W));
    p.tiles_y = static_cast<int>(std::ceil(p.size.y() / H));
    ++*oversized;
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return panels[a].size.y() > panels[b].size.y(); });
  std::vector<OpenPage> pages;
  for (int i : order) {
    PaperPanel& p = panels[i];
    const double w = p.size.x(), h = p.size.y();
    bool placed = false;
    for (size_t k = 0; k < pages.size() && !placed; ++k) {
      OpenPage& pg = pages[k];
      for (Shelf& s : pg.shelves) {
        const double x = s.x_used > 0 ? s.x_used + gutter : 0;
        if (x + w <= W && h <= s.height) {
          p.page = static_cast<int>(k);
          p.offset = Eigen::Vector2d(x, s.y);
          s.x_used = x + w;
          placed = true;
          break;
        }
      }
      if (placed) break;
      const double y = pg.shelves.empty() ? 0 : pg.y_used + gutter;
      if (y + h <= H) {
        pg.shelves.push_back({y, h, w});
        pg.y_used = y + h;
        p.page = static_cast<int>(k);
        p.offset = Eigen::Vector2d(0, y);
        placed = true;
      }
    }
    if (!placed) {
      pages.emplace_back();
      pages.back().shelves.push_back({0, h, w});
      pages.back().y_used = h;
      p.page = static_cast<int>(pages.size()) - 1;
      p.offset = Eigen::Vector2d(0, 0);
    }
  }
  return static_cast<int>(pages.size());
}

// The largest "round" scale ≤ s: 1, 1.2, 1.5, 2, 2.5, 3, 3.5, 4, 4.5, 5, 6, 7, 8, 9 × 10^k.
double round_scale_down(double s) {
  const double e = std::floor(std::log10(s));
  const double base = std::pow(10.0, e);
  const double steps[] = {9, 8, 7, 6, 5, 4.5, 4, 3.5, 3, 2.5, 2, 1.5, 1.2, 1};
  for (double m : steps)
    if (m * base <= s * (1 + 1e-12)) return m * base;
  return base;
}

}  // namespace

std::vector<PaperPanel> panels_at_scale(const FlattenResult& result, double s,
                                        const PatternSvgOptions& o) {
  const double allowance_mm =
      o.seam_allowance_units > 0 ? o.seam_allowance_units * s : o.seam_allowance;
  const double pad = outline_padding(allowance_mm);
  std::vector<PaperPanel> panels;
  for (size_t c = 0; c < result.charts.size(); ++c) {
    const Chart& ch = result.charts[c];
    PaperPanel p;
    p.chart = static_cast<int>(c);
    if (ch.method != FlattenMethod::Harmonic || ch.flipped_triangles > 0 || !ch.boundary_simple)
      p.fallback = ch.method_name();
    p.A << s, 0, 0, -s;  // y down
    Eigen::MatrixX2d poly(static_cast<Eigen::Index>(ch.boundary.size()), 2);
    for (size_t i = 0; i < ch.boundary.size(); ++i)
      poly.row(static_cast<Eigen::Index>(i)) = ch.uv.row(ch.boundary[i]);
    if (poly.rows() == 0) continue;
    Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
    for (int i = 0; i < poly.rows(); ++i) {
      const Eigen::Vector2d q = p.A * poly.row(i).transpose();
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
    p.b = Eigen::Vector2d(pad, pad) - lo;
    p.size = hi - lo + Eigen::Vector2d(2 * pad, 2 * pad);
    for (int i = 0; i < poly.rows(); ++i) p.outline.push_back(p.A * poly.row(i).transpose() + p.b);
    if (allowance_mm > 0) {
      const Eigen::MatrixX2d off = offset_polygon(poly, allowance_mm / s);
      for (int i = 0; i < off.rows(); ++i)
        p.allowance.push_back(p.A * off.row(i).transpose() + p.b);
    }
    panels.push_back(std::move(p));
  }
  return panels;
}

Paper lay_out_paper(const FlattenResult& result, const PatternSvgOptions& o) {
  Paper paper;
  paper.margin = o.margin;
  paper.footer = 9.0;
  const auto printable = [&](double w, double h) {
    return Eigen::Vector2d(w - 2 * paper.margin, h - 2 * paper.margin - paper.footer);
  };
  auto packed = [&](double s, double w, double h, int* pages, int* oversized) {
    std::vector<PaperPanel> panels = panels_at_scale(result, s, o);
    const Eigen::Vector2d P = printable(w, h);
    *pages = pack(panels, P.x(), P.y(), o.gutter, oversized);
    return panels;
  };
  auto fits_one = [&](double s, double w, double h) {
    int pages = 0, oversized = 0;
    packed(s, w, h, &pages, &oversized);
    return pages <= 1 && oversized == 0;
  };
  double s = o.mm_per_unit;
  double w = o.sheet.width, h = o.sheet.height;
  if (!(s > 0)) {
    paper.fitted = true;
    // The largest scale at which the packing fills one sheet, portrait or landscape.
    double best = 0, best_w = w, best_h = h;
    for (int turn = 0; turn < 2; ++turn) {
      const double sw = turn ? h : w, sh = turn ? w : h;
      double lo = 1.0;
      int guard = 0;
      while (fits_one(lo * 2, sw, sh) && ++guard < 200) lo *= 2;
      while (!fits_one(lo, sw, sh) && ++guard < 400) lo /= 2;
      if (!fits_one(lo, sw, sh)) continue;  // nothing fits at any scale (degenerate charts)
      double hi = lo * 2;
      for (int it = 0; it < 30; ++it) {
        const double mid = 0.5 * (lo + hi);
        (fits_one(mid, sw, sh) ? lo : hi) = mid;
      }
      double r = round_scale_down(lo);
      for (int k = 0; k < 20 && !fits_one(r, sw, sh); ++k) r = round_scale_down(r * 0.999);
      if (r > best) {
        best = r;
        best_w = sw;
        best_h = sh;
      }
    }
    if (best <= 0) {
      // Too many panels for one sheet at any scale (the gaps between them are fixed in mm):
      // the scale at which the panels' boxes cover about half a sheet, on as many as needed.
      double box_area = 0;
      for (const Chart& ch : result.charts)
        if (ch.uv.rows() > 0)
          box_area += (ch.uv.colwise().maxCoeff() - ch.uv.colwise().minCoeff()).prod();
      const Eigen::Vector2d P = printable(w, h);
      best = box_area > 0 ? round_scale_down(std::sqrt(0.5 * P.x() * P.y() / box_area)) : 1.0;
    }
    s = best;
    w = best_w;
    h = best_h;
  }
  paper.mm_per_unit = s;
  paper.sheet_w = w;
  paper.sheet_h = h;
  int pages = 0, oversized = 0;
  paper.panels = packed(s, w, h, &pages, &oversized);
  // Sheets on the board: the ordinary ones in a grid, then each oversized panel's tiles.
  const double gap = 10;
  const int cols = std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(pages)))));
  for (int k = 0; k < pages; ++k) {
    Page pg;
    pg.origin = Eigen::Vector2d((k % cols) * (w + gap), (k / cols) * (h + gap));
    paper.pages.push_back(pg);
  }
  const int rows = (pages + cols - 1) / cols;
  double y = rows * (h + gap);
  double board_w = pages > 0 ? std::min(pages, cols) * (w + gap) - gap : 0,
         board_h = rows > 0 ? y - gap : 0;
  const Eigen::Vector2d P = printable(w, h);
  for (PaperPanel& p : paper.panels) {
    if (p.tiles_x * p.tiles_y == 1) {
      p.offset += paper.pages[p.page].origin + Eigen::Vector2d(paper.margin, paper.margin);
      continue;
    }
    // Tiles abut on their printable areas, so the panel is drawn once across them.
    const Eigen::Vector2d block(0, y);
    p.page = static_cast<int>(paper.pages.size());
    p.offset = block + Eigen::Vector2d(paper.margin, paper.margin);
    for (int ty = 0; ty < p.tiles_y; ++ty)
      for (int tx = 0; tx < p.tiles_x; ++tx) {
        Page pg;
        pg.origin = block + Eigen::Vector2d(tx * P.x(), ty * P.y());
        pg.panel_tile = p.chart;
        pg.tile_x = tx;
        pg.tile_y = ty;
        paper.pages.push_back(pg);
      }
    const double bw = p.tiles_x * P.x() + 2 * paper.margin, bh = (p.tiles_y - 1) * P.y() + h;
    board_w = std::max(board_w, bw);
    board_h = y + bh;
    y += bh + gap;
  }
  paper.board = Eigen::Vector2d(std::max(board_w, w), std::max(board_h, h));
  return paper;
}

}  // namespace pattern
}  // namespace cutflow
