#include "cutflow/flow/density.h"

#include "cutflow/core/errors.h"
#include "cutflow/geometry/operators.h"
#include "flow_common.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cutflow {

std::string to_string(DensityOptions::Kind kind) {
  switch (kind) {
    case DensityOptions::Kind::Curvature:
      return "curvature";
    case DensityOptions::Kind::Uniform:
      return "uniform";
    case DensityOptions::Kind::Painted:
      return "painted";
  }
  return "unknown";
}

Eigen::VectorXd yamabe_face_source(const TriangleMesh& tm, const DensityOptions& density) {
  if (density.kind == DensityOptions::Kind::Curvature)
    return internal::pointwise_face_curvature(tm);
  const Eigen::VectorXd area = face_areas(tm);
  Eigen::VectorXd rho = Eigen::VectorXd::Ones(tm.num_faces());
  if (density.kind == DensityOptions::Kind::Painted) {
    const Eigen::VectorXd& w = density.vertex_weights;
    CUTFLOW_CHECK(w.size() == tm.num_vertices(),
                  "density: " + std::to_string(w.size()) + " weights for " +
                      std::to_string(tm.num_vertices()) + " vertices");
    CUTFLOW_CHECK(w.allFinite() && w.minCoeff() >= 0, "density: weights must be finite and >= 0");
    for (int f = 0; f < tm.num_faces(); ++f)
      rho[f] = (w[tm.F(f, 0)] + w[tm.F(f, 1)] + w[tm.F(f, 2)]) / 3.0;
  }
  const double total = rho.dot(area);
  CUTFLOW_CHECK(total > 0 && std::isfinite(total),
                "density: the weights integrate to 0 over the surface (every weight is 0 or only "
                "on degenerate faces)");
  return rho * (4.0 * M_PI / total);
}

double scheduled_length_weight(double from, double to, int span, int k) {
  if (span <= 0 || k >= span || !(from > 0) || !(to > 0) || from == to) return to;
  const double t = std::max(0, k) / static_cast<double>(span);
  // The ladder from·2^(−j/8): j from the exact geometric weight, rounded.
  const double steps = std::round(8.0 * t * std::log2(from / to));
  const double alpha = from * std::exp2(-steps / 8.0);
  return from > to ? std::max(alpha, to) : std::min(alpha, to);
}

namespace {

double point_segment_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                              const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

}  // namespace

CurveSpacing curve_spacing(const TriangleMesh& tm, const std::vector<Eigen::MatrixX3d>& polylines) {
  CurveSpacing out;
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> segs;
  for (const auto& line : polylines)
    for (Eigen::Index k = 0; k + 1 < line.rows(); ++k) {
      segs.emplace_back(line.row(k).transpose(), line.row(k + 1).transpose());
      out.curve_length += (line.row(k + 1) - line.row(k)).norm();
    }
  const int n = tm.num_vertices();
  if (segs.empty() || n == 0) return out;
  Eigen::VectorXd d(n);
  for (int v = 0; v < n; ++v) {
    const Eigen::Vector3d p = tm.V.row(v).transpose();
    double best = std::numeric_limits<double>::infinity();
    for (const auto& [a, b] : segs) best = std::min(best, point_segment_distance(p, a, b));
    d[v] = best;
  }
  out.mean_distance = d.mean();
  out.std_distance = std::sqrt((d.array() - out.mean_distance).square().mean());
  out.max_distance = d.maxCoeff();
  out.cv = out.mean_distance > 0 ? out.std_distance / out.mean_distance : 0.0;
  return out;
}

double curve_length_per_area(const TriangleMesh& tm, const std::vector<Eigen::MatrixX3d>& polylines,
                             const Eigen::Vector3d& plane_normal, double offset) {
  double length = 0;
  for (const auto& line : polylines)
    for (Eigen::Index k = 0; k + 1 < line.rows(); ++k) {
      const Eigen::Vector3d mid = 0.5 * (line.row(k) + line.row(k + 1)).transpose();
      if (plane_normal.dot(mid) > offset) length += (line.row(k + 1) - line.row(k)).norm();
    }
  const Eigen::VectorXd area = face_areas(tm);
  double inside = 0;
  for (int f = 0; f < tm.num_faces(); ++f) {
    const Eigen::Vector3d c =
        (tm.V.row(tm.F(f, 0)) + tm.V.row(tm.F(f, 1)) + tm.V.row(tm.F(f, 2))).transpose() / 3.0;
    if (plane_normal.dot(c) > offset) inside += area[f];
  }
  return inside > 0 ? length / inside : 0.0;
}

}  // namespace cutflow
