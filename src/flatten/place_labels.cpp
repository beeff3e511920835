// Labels inside the panels of a pattern: a panel id at the roomiest point of each panel, then
// the seam labels, each sized to its panel and seam, placed greedily (shortest seams first)
// beside its notch, moved along the seam, moved inward and shrunk until its box lies inside the
// panel and clear of every box already placed; one that fits nowhere is skipped and counted.

#include "pattern_paper.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

namespace cutflow::pattern {

std::array<Eigen::Vector2d, 4> TextBox::corners() const {
  const Eigen::Vector2d u = axis * half_width,
                        v = Eigen::Vector2d(-axis.y(), axis.x()) * half_height;
  return {center - u - v, center + u - v, center + u + v, center - u + v};
}

bool boxes_overlap(const TextBox& a, const TextBox& b, double pad) {
  const auto ca = a.corners(), cb = b.corners();
  const Eigen::Vector2d axes[4] = {a.axis, Eigen::Vector2d(-a.axis.y(), a.axis.x()), b.axis,
                                   Eigen::Vector2d(-b.axis.y(), b.axis.x())};
  for (const Eigen::Vector2d& n : axes) {
    double lo_a = 1e300, hi_a = -1e300, lo_b = 1e300, hi_b = -1e300;
    for (const auto& p : ca) {
      lo_a = std::min(lo_a, n.dot(p));
      hi_a = std::max(hi_a, n.dot(p));
    }
    for (const auto& p : cb) {
      lo_b = std::min(lo_b, n.dot(p));
      hi_b = std::max(hi_b, n.dot(p));
    }
    if (hi_a + pad <= lo_b || hi_b + pad <= lo_a) return false;
  }
  return true;
}

Eigen::Vector2d point_at(const std::vector<Eigen::Vector2d>& q, const std::vector<double>& cum,
                         double a, int* segment) {
  const int n = static_cast<int>(q.size());
  if (n == 1) {
    if (segment) *segment = 0;
    return q[0];
  }
  a = std::clamp(a, 0.0, cum.back());
  int i = static_cast<int>(std::upper_bound(cum.begin(), cum.end(), a) - cum.begin()) - 1;
  i = std::clamp(i, 0, n - 2);
  if (segment) *segment = i;
  const double len = cum[i + 1] - cum[i];
  const double t = len > 0 ? (a - cum[i]) / len : 0;
  return q[i] + t * (q[i + 1] - q[i]);
}

SeamPath seam_path(const FlattenResult& result, const SeamLabel& seam, int side,
                   const PaperPanel& panel) {
  SeamPath sp;
  const Chart& ch = result.charts[seam.chart[side]];
  const int nb = static_cast<int>(ch.boundary.size());
  const std::vector<int>& edges = seam.edges[side];
  // Side 0 walks its boundary order; side 1 walks the same edges the other way.
  for (size_t i = 0; i < edges.size(); ++i) {
    const int e = edges[i];
    int from = ch.boundary[e], to = ch.boundary[(e + 1) % nb];
    if (side == 1) std::swap(from, to);
    if (i == 0) {
      sp.points.push_back(panel.A * ch.uv.row(from).transpose() + panel.b);
      sp.cum2d.push_back(0);
      sp.cum3d.push_back(0);
    }
    sp.points.push_back(panel.A * ch.uv.row(to).transpose() + panel.b);
    sp.cum2d.push_back(sp.cum2d.back() +
                       (sp.points.back() - sp.points[sp.points.size() - 2]).norm());
    sp.cum3d.push_back(sp.cum3d.back() + (ch.disk.V.row(to) - ch.disk.V.row(from)).norm());
  }
  return sp;
}

std::vector<double> seam_marks(const SeamLabel&, double paper_length, const PatternSvgOptions& o) {
  const int k = std::clamp(
      static_cast<int>(std::floor(paper_length / std::max(o.repeat_spacing, 1.0) + 0.5)), 1, 100);
  std::vector<double> f;
  for (int i = 0; i < k; ++i) f.push_back((i + 0.5) / k);
  return f;
}

namespace {

// Boundary segments of a panel bucketed in a uniform grid, for box and distance queries.
class SegmentGrid {
 public:
  SegmentGrid(const std::vector<Eigen::Vector2d>& loop, Eigen::Vector2d size) : loop_(loop) {
    const double area = std::max(size.x() * size.y(), 1e-12);
    cell_ = std::max(std::sqrt(area / std::max<double>(4, loop.size())), 1e-6);
    nx_ = std::clamp(static_cast<int>(std::ceil(size.x() / cell_)), 1, 512);
    ny_ = std::clamp(static_cast<int>(std::ceil(size.y() / cell_)), 1, 512);
    cell_ = std::max(size.x() / nx_, size.y() / ny_);
    cells_.resize(static_cast<size_t>(nx_) * ny_);
    stamp_.assign(loop.size(), 0);
    for (int i = 0; i < static_cast<int>(loop.size()); ++i) {
      const Eigen::Vector2d& a = loop[i];
      const Eigen::Vector2d& b = loop[(i + 1) % loop.size()];
      for_cells(a.cwiseMin(b), a.cwiseMax(b), [&](std::vector<int>& c) { c.push_back(i); });
    }
  }

  // Does any boundary segment come within `clearance` of the box?
  bool touches(const TextBox& box, double clearance) {
    const double hw = box.half_width + clearance, hh = box.half_height + clearance;
    const Eigen::Vector2d u = box.axis, v(-u.y(), u.x());
    const double ex = std::abs(u.x()) * hw + std::abs(v.x()) * hh,
                 ey = std::abs(u.y()) * hw + std::abs(v.y()) * hh;
    ++tick_;
    bool hit = false;
    for_cells(box.center - Eigen::Vector2d(ex, ey), box.center + Eigen::Vector2d(ex, ey),
              [&](std::vector<int>& c) {
                for (int i : c) {
                  if (hit || stamp_[i] == tick_) continue;
                  stamp_[i] = tick_;
                  const Eigen::Vector2d a = loop_[i] - box.center,
                                        b = loop_[(i + 1) % loop_.size()] - box.center;
                  const Eigen::Vector2d p(a.dot(u), a.dot(v)), q(b.dot(u), b.dot(v));
                  if (std::max(p.x(), q.x()) < -hw || std::min(p.x(), q.x()) > hw) continue;
                  if (std::max(p.y(), q.y()) < -hh || std::min(p.y(), q.y()) > hh) continue;
                  const Eigen::Vector2d d = q - p;
                  const double len = d.norm();
                  if (len > 0) {
                    const Eigen::Vector2d n(-d.y() / len, d.x() / len);
                    if (std::abs(n.dot(p)) > hw * std::abs(n.x()) + hh * std::abs(n.y())) continue;
                  }
                  hit = true;
                }
              });
    return hit;
  }

  bool inside(const Eigen::Vector2d& p) const {
    bool in = false;
    const size_t n = loop_.size();
    for (size_t i = 0, j = n - 1; i < n; j = i++) {
      const Eigen::Vector2d &a = loop_[i], &b = loop_[j];
      if ((a.y() > p.y()) != (b.y() > p.y()) &&
          p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
        in = !in;
    }
    return in;
  }

  double distance(const Eigen::Vector2d& p) const {
    double best = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < loop_.size(); ++i) {
      const Eigen::Vector2d a = loop_[i], d = loop_[(i + 1) % loop_.size()] - a;
      const double t =
          d.squaredNorm() > 0 ? std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
      best = std::min(best, (a + t * d - p).norm());
    }
    return best;
  }

 private:
  template <class F>
  void for_cells(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, F&& f) {
    const int x0 = std::clamp(static_cast<int>(std::floor(lo.x() / cell_)), 0, nx_ - 1);
    const int x1 = std::clamp(static_cast<int>(std::floor(hi.x() / cell_)), 0, nx_ - 1);
    const int y0 = std::clamp(static_cast<int>(std::floor(lo.y() / cell_)), 0, ny_ - 1);
    const int y1 = std::clamp(static_cast<int>(std::floor(hi.y() / cell_)), 0, ny_ - 1);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) f(cells_[static_cast<size_t>(y) * nx_ + x]);
  }

  const std::vector<Eigen::Vector2d>& loop_;
  double cell_ = 1;
  int nx_ = 1, ny_ = 1;
  std::vector<std::vector<int>> cells_;
  std::vector<int> stamp_;
  int tick_ = 0;
};

constexpr double kClearance = 0.35;  // mm between a text box and the outline
constexpr double kPad = 0.3;         // mm between two text boxes

double polygon_area(const std::vector<Eigen::Vector2d>& p) {
  double a = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector2d &x = p[i], &y = p[(i + 1) % p.size()];
    a += x.x() * y.y() - x.y() * y.x();
  }
  return 0.5 * a;
}

TextBox make_box(const Eigen::Vector2d& c, Eigen::Vector2d axis, const std::string& text,
                 double size) {
  // Upright: read left to right; vertical text reads bottom to top (y points down).
  if (axis.x() < -1e-9 || (std::abs(axis.x()) <= 1e-9 && axis.y() > 0)) axis = -axis;
  TextBox b;
  b.center = c;
  b.axis = axis.normalized();
  b.half_width = 0.5 * kGlyphAdvance * static_cast<double>(text.size()) * size;
  b.half_height = 0.5 * size;
  return b;
}

struct Instance {
  int seam = 0, side = 0;
  double arc = 0;          // target 2D arc length along the seam path
  double lo = 0, hi = 0;   // the stretch of the seam this instance may move within
  double seam_length = 0;  // 2D
  const SeamPath* path = nullptr;
  bool boundary_order = true;  // the path walks the panel's boundary order
  int panel = -1;
  double h0 = 0;  // preferred size
  std::string label;
  double ccw_sign = 1;  // inward = ccw_sign · left normal of the path direction
};

// Labels that found no room inside their panel go just outside it, beyond the notch, where they
// touch no outline, no notch and no other text on the sheet. Returns how many fit nowhere.
int place_outside(const FlattenResult&, const PatternSvgOptions& o, Paper& paper,
                  const std::vector<Instance>& misses) {
  int left = 0;
  std::vector<std::unique_ptr<SegmentGrid>> grids(paper.panels.size());
  auto grid = [&](int i) -> SegmentGrid& {
    if (!grids[i])
      grids[i] = std::make_unique<SegmentGrid>(paper.panels[i].outline, paper.panels[i].size);
    return *grids[i];
  };
  const double allowance_mm =
      o.seam_allowance_units > 0 ? o.seam_allowance_units * paper.mm_per_unit : o.seam_allowance;
  const double notch_length = allowance_mm > 0 ? allowance_mm : 2.5;
  for (const Instance& in : misses) {
    const PaperPanel& home = paper.panels[in.panel];
    if (home.tiles_x * home.tiles_y > 1) {  // tiled panels keep to their own sheets
      ++left;
      continue;
    }
    const Eigen::Vector2d lo(paper.margin, paper.margin);
    const Eigen::Vector2d page = paper.pages[home.page].origin;
    const Eigen::Vector2d plo = page + lo,
                          phi = page + Eigen::Vector2d(paper.sheet_w - paper.margin,
                                                       paper.sheet_h - paper.margin - paper.footer);
    std::vector<int> neighbours;
    for (size_t i = 0; i < paper.panels.size(); ++i)
      if (paper.panels[i].page == home.page) neighbours.push_back(static_cast<int>(i));
    // Board coordinates: panel frame + offset.
    auto clear = [&](const TextBox& board_box) {
      for (const auto& c : board_box.corners())
        if (c.x() < plo.x() || c.y() < plo.y() || c.x() > phi.x() || c.y() > phi.y()) return false;
      for (int i : neighbours) {
        const PaperPanel& p = paper.panels[i];
        TextBox local = board_box;
        local.center -= p.offset;
        if (grid(i).touches(local, kClearance) || grid(i).inside(local.center)) return false;
        for (const PlacedText& t : p.texts) {
          TextBox tb = t.box;
          tb.center += p.offset;
          if (boxes_overlap(tb, board_box, kPad)) return false;
        }
        for (const auto& n : p.notches) {
          TextBox seg;  // the notch as a thin box
          const Eigen::Vector2d a = n[0] + p.offset, b = n[1] + p.offset;
          if ((b - a).norm() < 1e-9) continue;
          seg.center = 0.5 * (a + b);
          seg.axis = (b - a).normalized();
          seg.half_width = 0.5 * (b - a).norm();
          seg.half_height = 0.15;
          if (boxes_overlap(seg, board_box, kPad)) return false;
        }
      }
      return true;
    };
    const SeamPath& sp = *in.path;
    const double L = sp.cum2d.back();
    const std::string label = in.label;
    const double n_chars = static_cast<double>(label.size());
    const double orient = in.ccw_sign;
    bool placed = false;
    for (double h = std::max(std::min(in.h0, 2.5), o.min_label_size);
         !placed && h >= o.min_label_size * 0.999;
         h = (h > o.min_label_size * 1.0001) ? std::max(h * 0.8, o.min_label_size) : 0) {
      const double w = kGlyphAdvance * n_chars * h, step = 0.5 * w + 0.5;
      for (int k = 0; k <= 16 && !placed; ++k) {
        const double a = in.arc + (k % 2 ? 1 : -1) * ((k + 1) / 2) * step;
        if (a < 0 || a > L) continue;
        int seg = 0;
        const Eigen::Vector2d p = point_at(sp.points, sp.cum2d, a, &seg);
        Eigen::Vector2d d = point_at(sp.points, sp.cum2d, std::min(a + 0.5 * w, L)) -
                            point_at(sp.points, sp.cum2d, std::max(a - 0.5 * w, 0.0));
        if (d.norm() < 1e-9) d = sp.points[seg + 1] - sp.points[seg];
        if (d.norm() < 1e-12) continue;
        d.normalize();
        const Eigen::Vector2d inward = Eigen::Vector2d(-d.y(), d.x()) * orient;
        for (double extra : {0.4, 0.4 + 0.5 * h, 0.4 + h}) {
          TextBox b =
              make_box(p - inward * (notch_length + 0.5 * h + extra) + home.offset, d, label, h);
          if (clear(b)) {
            b.center -= home.offset;
            paper.panels[in.panel].texts.push_back({label, "seam-label", b, h});
            placed = true;
            break;
          }
        }
      }
    }
    if (!placed) ++left;
  }
  return left;
}

}  // namespace

int place_labels(const FlattenResult& result, const std::vector<SeamLabel>& seams,
                 const PatternSvgOptions& o, Paper& paper) {
  std::vector<Instance> skipped;
  std::vector<int> panel_of_chart(result.charts.size(), -1);
  for (size_t i = 0; i < paper.panels.size(); ++i)
    panel_of_chart[paper.panels[i].chart] = static_cast<int>(i);
  // Seam paths per side, in each side's panel frame.
  std::vector<std::array<SeamPath, 2>> paths(seams.size());
  for (size_t s = 0; s < seams.size(); ++s)
    for (int side = 0; side < 2; ++side) {
      const int pi = panel_of_chart[seams[s].chart[side]];
      if (pi >= 0 && !seams[s].edges[side].empty())
        paths[s][side] = seam_path(result, seams[s], side, paper.panels[pi]);
    }
  for (PaperPanel& panel : paper.panels) {
    if (panel.outline.size() < 3) continue;
    SegmentGrid grid(panel.outline, panel.size);
    const double area = std::abs(polygon_area(panel.outline));
    const bool ccw = polygon_area(panel.outline) > 0;
    // Notches cross the seam allowance (the cutting line to the sewing line), or stick out
    // 2.5 mm from the outline without one.
    const double allowance_mm =
        o.seam_allowance_units > 0 ? o.seam_allowance_units * paper.mm_per_unit : o.seam_allowance;
    const double notch_length = allowance_mm > 0 ? allowance_mm : 2.5;
    // A panel larger than a sheet is printed on tiles: a text must not straddle two of them.
    const double tile_w = paper.sheet_w - 2 * paper.margin,
                 tile_h = paper.sheet_h - 2 * paper.margin - paper.footer;
    const bool tiled = panel.tiles_x * panel.tiles_y > 1;
    auto fits = [&](const TextBox& b) {
      if (grid.touches(b, kClearance) || !grid.inside(b.center)) return false;
      if (tiled) {
        Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
        for (const auto& c : b.corners()) lo = lo.cwiseMin(c), hi = hi.cwiseMax(c);
        if (std::floor(lo.x() / tile_w) != std::floor(hi.x() / tile_w) ||
            std::floor(lo.y() / tile_h) != std::floor(hi.y() / tile_h))
          return false;
      }
      for (const PlacedText& t : panel.texts)
        if (boxes_overlap(t.box, b, kPad)) return false;
      return true;
    };
    // Panel id: at the sampled point farthest from the outline, as large as fits there.
    {
      const std::string id = "P" + std::to_string(panel.chart);
      Eigen::Vector2d best(0, 0);
      double r = -1;
      const int n = 32;
      std::vector<std::pair<Eigen::Vector2d, double>> samples;
      Eigen::Vector2d centroid(0, 0);
      for (int iy = 0; iy < n; ++iy)
        for (int ix = 0; ix < n; ++ix) {
          const Eigen::Vector2d p((ix + 0.5) / n * panel.size.x(), (iy + 0.5) / n * panel.size.y());
          if (!grid.inside(p)) continue;
          samples.emplace_back(p, grid.distance(p));
          centroid += p;
          r = std::max(r, samples.back().second);
        }
      // Of the roomiest points (within 80% of the most room), the one nearest the middle.
      if (!samples.empty()) {
        centroid /= static_cast<double>(samples.size());
        double best_d = 1e300, best_r = r;
        for (const auto& [p, d] : samples)
          if (d >= 0.8 * best_r && (p - centroid).norm() < best_d) {
            best_d = (p - centroid).norm();
            best = p;
            r = d;
          }
      }
      if (r < 0) {  // no sample inside (a sliver): the centroid of the outline's vertices
        best.setZero();
        for (const auto& p : panel.outline) best += p;
        best /= static_cast<double>(panel.outline.size());
        r = grid.distance(best);
      }
      const double diag = std::sqrt(std::pow(kGlyphAdvance * id.size(), 2) + 1.0);
      double h = std::min({10.0, 0.25 * std::sqrt(area), 2 * std::max(r - kClearance, 0.0) / diag});
      h = std::max(h, 0.05);
      TextBox b = make_box(best, Eigen::Vector2d(1, 0), id, h);
      for (int k = 0; k < 30 && !fits(b) && h > 0.05; ++k)
        b = make_box(best, Eigen::Vector2d(1, 0), id, h *= 0.8);
      panel.texts.push_back({id, "panel-id", b, h});
    }
    // Notches and label instances of every seam side on this panel.
    std::vector<Instance> inst;
    for (size_t s = 0; s < seams.size(); ++s)
      for (int side = 0; side < 2; ++side) {
        if (seams[s].chart[side] != panel.chart || paths[s][side].points.size() < 2) continue;
        const SeamPath& sp = paths[s][side];
        const double L2 = sp.cum2d.back(), L3 = sp.cum3d.back();
        const std::vector<double> marks =
            seam_marks(seams[s], paths[s][0].points.size() > 1 ? paths[s][0].cum2d.back() : L2, o);
        const int k = static_cast<int>(marks.size());
        for (int m = 0; m < k; ++m) {
          // The same 3D arc length on both partners.
          const double a3 = marks[m] * L3;
          int seg = 0;
          point_at(sp.points, sp.cum3d, a3, &seg);
          const double l3 = sp.cum3d[seg + 1] - sp.cum3d[seg];
          const double t = l3 > 0 ? (a3 - sp.cum3d[seg]) / l3 : 0.5;
          const double a2 = sp.cum2d[seg] + t * (sp.cum2d[seg + 1] - sp.cum2d[seg]);
          const Eigen::Vector2d p = sp.points[seg] + t * (sp.points[seg + 1] - sp.points[seg]);
          Eigen::Vector2d d = sp.points[seg + 1] - sp.points[seg];
          if (d.norm() > 0) {
            d.normalize();
            // Inward is left of the boundary order on a counter-clockwise loop.
            Eigen::Vector2d in =
                Eigen::Vector2d(-d.y(), d.x()) * ((ccw == (side == 0)) ? 1.0 : -1.0);
            panel.notches.push_back({p, p - in * notch_length});
          }
          if (!o.seam_labels) continue;
          Instance in;
          in.seam = static_cast<int>(s);
          in.side = side;
          in.arc = a2;
          in.lo = L2 * m / k;
          in.hi = L2 * (m + 1) / k;
          in.seam_length = L2;
          in.path = &sp;
          in.boundary_order = side == 0;
          in.label = seams[s].label;
          in.ccw_sign = (ccw == (side == 0)) ? 1.0 : -1.0;
          inst.push_back(in);
        }
      }
    std::stable_sort(inst.begin(), inst.end(), [](const Instance& a, const Instance& b) {
      return a.seam_length < b.seam_length;
    });
    for (const Instance& in : inst) {
      const std::string& text = seams[in.seam].label;
      const double n_chars = static_cast<double>(text.size());
      const double window = in.hi - in.lo;
      const double h0 = std::clamp(std::min({o.label_size, window / (kGlyphAdvance * n_chars * 1.5),
                                             0.12 * std::sqrt(area)}),
                                   o.min_label_size, std::max(o.label_size, o.min_label_size));
      std::vector<double> sizes;
      for (double h = h0; h > o.min_label_size * 1.0001; h *= 0.8) sizes.push_back(h);
      sizes.push_back(o.min_label_size);
      const SeamPath& sp = *in.path;
      const double L = sp.cum2d.back();
      bool placed = false;
      for (double h : sizes) {
        if (placed) break;
        const double w = kGlyphAdvance * n_chars * h;
        const double step = 0.5 * w + 0.5;
        const int max_steps = std::clamp(static_cast<int>((in.hi - in.lo) / step) + 1, 1, 24);
        for (int k = 0; k <= 2 * max_steps && !placed; ++k) {
          const double delta = (k % 2 ? 1 : -1) * ((k + 1) / 2) * step;
          const double a = in.arc + delta;
          if (k > 0 && (a < in.lo || a > in.hi)) continue;
          // Reading direction: the chord of the seam under the label.
          const Eigen::Vector2d p0 = point_at(sp.points, sp.cum2d, std::max(a - 0.5 * w, 0.0));
          const Eigen::Vector2d p1 = point_at(sp.points, sp.cum2d, std::min(a + 0.5 * w, L));
          int seg = 0;
          const Eigen::Vector2d p = point_at(sp.points, sp.cum2d, a, &seg);
          Eigen::Vector2d d = p1 - p0;
          if (d.norm() < 1e-9) d = sp.points[seg + 1] - sp.points[seg];
          if (d.norm() < 1e-12) continue;
          d.normalize();
          const Eigen::Vector2d inward =
              Eigen::Vector2d(-d.y(), d.x()) * ((ccw == in.boundary_order) ? 1.0 : -1.0);
          for (double extra : {0.3, 0.3 + 0.5 * h, 0.3 + h, 0.3 + 2 * h}) {
            const TextBox b = make_box(p + inward * (0.5 * h + kClearance + extra), d, text, h);
            if (fits(b)) {
              panel.texts.push_back({text, "seam-label", b, h});
              placed = true;
              break;
            }
          }
        }
      }
      if (!placed) {
        Instance miss = in;
        miss.panel = static_cast<int>(&panel - paper.panels.data());
        miss.h0 = h0;
        skipped.push_back(miss);
      }
    }
  }
  return place_outside(result, o, paper, skipped);
}

}  // namespace cutflow::pattern
