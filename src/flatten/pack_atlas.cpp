// --uv atlas: min-area rotation per chart (a hull edge direction), one common scale found by
// bisection, skyline packing of the padded rectangles (tallest first).

#include "cutflow/flatten/pack_atlas.h"

#include "cutflow/core/errors.h"
#include "cutflow/flatten/lift_degenerate_faces.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

namespace cutflow {

namespace {

// Convex hull (Andrew's monotone chain), counter-clockwise.
std::vector<Eigen::Vector2d> hull(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (p.size() < 3) return p;
  std::vector<Eigen::Vector2d> h(2 * p.size());
  size_t k = 0;
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  h.resize(k - 1);
  return h;
}

// A chart turned to its smallest bounding rectangle (wider than tall), moved to the origin.
struct Oriented {
  Eigen::MatrixX2d uv;
  double width = 0, height = 0, area = 0;
};

Oriented orient(const Chart& ch) {
  std::vector<Eigen::Vector2d> pts;
  for (int v = 0; v < ch.uv.rows(); ++v) pts.push_back(ch.uv.row(v).transpose());
  const std::vector<Eigen::Vector2d> h = hull(pts);
  double best_area = std::numeric_limits<double>::infinity(), best_angle = 0;
  for (size_t i = 0; i < h.size(); ++i) {
    const Eigen::Vector2d e = h[(i + 1) % h.size()] - h[i];
    if (e.norm() == 0) continue;
    const double a = std::atan2(e.y(), e.x()), c = std::cos(-a), s = std::sin(-a);
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (const auto& q : h) {
      const double x = c * q.x() - s * q.y(), y = s * q.x() + c * q.y();
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
    if ((x1 - x0) * (y1 - y0) < best_area) best_area = (x1 - x0) * (y1 - y0), best_angle = -a;
  }
  Oriented o;
  const double c = std::cos(best_angle), s = std::sin(best_angle);
  o.uv.resize(ch.uv.rows(), 2);
  for (int v = 0; v < ch.uv.rows(); ++v) {
    const double x = ch.uv(v, 0), y = ch.uv(v, 1);
    o.uv(v, 0) = c * x - s * y;
    o.uv(v, 1) = s * x + c * y;
  }
  Eigen::Vector2d lo = o.uv.colwise().minCoeff().transpose(),
                  hi = o.uv.colwise().maxCoeff().transpose();
  if (hi.y() - lo.y() > hi.x() - lo.x()) {  // a quarter turn (counter-clockwise keeps orientation)
    for (int v = 0; v < o.uv.rows(); ++v) {
      const double x = o.uv(v, 0);
      o.uv(v, 0) = -o.uv(v, 1);
      o.uv(v, 1) = x;
    }
    lo = o.uv.colwise().minCoeff().transpose(), hi = o.uv.colwise().maxCoeff().transpose();
  }
  o.uv.rowwise() -= lo.transpose();
  o.width = hi.x() - lo.x(), o.height = hi.y() - lo.y();
  for (int f = 0; f < ch.disk.num_faces(); ++f) {
    const Eigen::RowVector2d a = ch.uv.row(ch.disk.F(f, 0)), b = ch.uv.row(ch.disk.F(f, 1)),
                             d = ch.uv.row(ch.disk.F(f, 2));
    o.area += 0.5 * std::abs((b - a).x() * (d - a).y() - (b - a).y() * (d - a).x());
  }
  return o;
}

// Skyline packing (bottom-left: each rectangle, tallest first, where its top is lowest) of w×h
// rectangles (texels) into a side×side square; false if they do not fit.
bool skyline_pack(const std::vector<double>& w, const std::vector<double>& h,
                  const std::vector<size_t>& order, double side, std::vector<Eigen::Vector2d>& at) {
  struct Segment {
    double x, y, width;
  };
  std::vector<Segment> sky = {{0, 0, side}};
  for (size_t i : order) {
    double best_top = std::numeric_limits<double>::infinity(), best_x = 0, best_y = 0;
    for (size_t k = 0; k < sky.size(); ++k) {
      const double x = sky[k].x;
      if (x + w[i] > side + 1e-9) break;
      double y = 0;
      for (size_t m = k; m < sky.size() && sky[m].x < x + w[i] - 1e-9; ++m)
        y = std::max(y, sky[m].y);
      if (y + h[i] <= side + 1e-9 && y + h[i] < best_top - 1e-9)
        best_top = y + h[i], best_x = x, best_y = y;
    }
    if (!std::isfinite(best_top)) return false;
    at[i] = {best_x, best_y};
    // The new segment replaces what it covers; a partly covered segment keeps its right part.
    std::vector<Segment> next;
    const double x0 = best_x, x1 = best_x + w[i];
    bool placed = false;
    for (const Segment& sg : sky) {
      const double s0 = sg.x, s1 = sg.x + sg.width;
      if (s1 <= x0 + 1e-9 || s0 >= x1 - 1e-9) {
        if (s0 >= x1 - 1e-9 && !placed) next.push_back({x0, best_top, w[i]}), placed = true;
        next.push_back(sg);
        continue;
      }
      if (s0 < x0) next.push_back({s0, sg.y, x0 - s0});
      if (!placed) next.push_back({x0, best_top, w[i]}), placed = true;
      if (s1 > x1) next.push_back({x1, sg.y, s1 - x1});
    }
    if (!placed) next.push_back({x0, best_top, w[i]});
    sky.clear();
    for (const Segment& sg : next)  // merge neighbours of equal height
      if (!sky.empty() && std::abs(sky.back().y - sg.y) < 1e-9)
        sky.back().width += sg.width;
      else
        sky.push_back(sg);
  }
  return true;
}

}  // namespace

Atlas pack_atlas(const FlattenResult& result, const AtlasOptions& options) {
  if (options.resolution < 16 || options.resolution > 65536)
    throw ArgumentError("--atlas-resolution must be 16 … 65536 texels (got " +
                        std::to_string(options.resolution) + ")");
  if (options.padding < 0 || options.padding > options.resolution / 8)
    throw ArgumentError(
        "--padding must be 0 … resolution/8 = " + std::to_string(options.resolution / 8) +
        " texels (got " + std::to_string(options.padding) + ")");
  Atlas atlas;
  atlas.resolution = options.resolution;
  atlas.padding = options.padding;
  const size_t n = result.charts.size();
  std::vector<Oriented> o(n);
  double longest = 0, total_area = 0;
  for (size_t c = 0; c < n; ++c) {
    o[c] = orient(result.charts[c]);
    longest = std::max({longest, o[c].width, o[c].height});
    total_area += o[c].area;
  }
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return o[a].height > o[b].height; });
  const double side = options.resolution, pad = options.padding;
  std::vector<double> w(n), h(n);
  std::vector<Eigen::Vector2d> at(n), best_at(n);
  auto fits = [&](double s) {
    for (size_t c = 0; c < n; ++c)
      w[c] = std::ceil(o[c].width * s) + pad, h[c] = std::ceil(o[c].height * s) + pad;
    return skyline_pack(w, h, order, side, at);
  };
  // Bisection on the scale; the largest that fits (never more than the longest chart across).
  double lo = 0, hi = longest > 0 ? side / longest : 1;
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (fits(mid)) {
      lo = mid;
      best_at = at;
    } else {
      hi = mid;
    }
  }
  if (n > 0 && (lo <= 0 || !fits(lo)))
    throw ArgumentError("--padding " + std::to_string(options.padding) + " leaves no room for " +
                        std::to_string(n) + " charts in a " + std::to_string(options.resolution) +
                        "² atlas");
  best_at = at;
  atlas.texels_per_unit = lo;
  atlas.chart_uv.resize(n);
  for (size_t c = 0; c < n; ++c) {
    Eigen::MatrixX2d uv = o[c].uv * lo;
    uv.col(0).array() += best_at[c].x() + 0.5 * pad;
    uv.col(1).array() += best_at[c].y() + 0.5 * pad;
    atlas.chart_uv[c] = uv / side;
    // Scaled to [0, 1]² and moved, the UVs round again (lift_degenerate_faces.h).
    const LiftResult lift = lift_degenerate_faces(result.charts[c].disk,
                                                  result.charts[c].boundary, atlas.chart_uv[c]);
    atlas.unsafe_uv_faces += lift.unsafe_before;
    atlas.unsafe_uv_faces_left += lift.left;
  }
  atlas.utilization = total_area * lo * lo / (side * side);
  atlas.corner_uv = Eigen::MatrixXd::Zero(result.corner_uv.rows(), 2);
  for (size_t c = 0; c < n; ++c) {
    const Chart& ch = result.charts[c];
    for (int f = 0; f < ch.disk.num_faces(); ++f)
      for (int k = 0; k < 3; ++k)
        if (3 * ch.face_to_cut[f] + k < atlas.corner_uv.rows())
          atlas.corner_uv.row(3 * ch.face_to_cut[f] + k) = atlas.chart_uv[c].row(ch.disk.F(f, k));
  }
  return atlas;
}

FlattenResult with_atlas_uv(const FlattenResult& result, const Atlas& atlas) {
  FlattenResult out = result;
  for (size_t c = 0; c < out.charts.size() && c < atlas.chart_uv.size(); ++c)
    out.charts[c].uv = atlas.chart_uv[c];
  out.corner_uv = atlas.corner_uv;
  out.sheet_size = {1, 1};
  return out;
}

}  // namespace cutflow
