// output_on "input": the flow surface's chart UVs carried to the input's charts (carry_uv.h).

#include "carry_uv.h"

#include "cutflow/geometry/operators.h"

#include <map>

namespace cutflow::api {

namespace {

// The barycentric coordinates of q projected onto the plane of s's face, not clamped to the
// face: beyond the chart's boundary the map of the nearest face is extended linearly. The
// input's chart boundary (its cut, interpolated on coarser faces) runs up to an input face off
// the flow surface's; clamped to the boundary, the input vertices there would collapse onto it
// and their faces flip. Inside the chart it is the closest point's own (q on the surface).
Eigen::Vector3d extended_bary(const TriangleMesh& tm, const SurfacePoint& s,
                              const Eigen::Vector3d& q) {
  const Eigen::Vector3d p0 = tm.V.row(tm.F(s.face, 0)), e1 = tm.V.row(tm.F(s.face, 1)) - p0.transpose(),
                        e2 = tm.V.row(tm.F(s.face, 2)) - p0.transpose(), d = q - p0;
  const double a = e1.dot(e1), b = e1.dot(e2), c = e2.dot(e2), det = a * c - b * b;
  if (!(det > 1e-12 * a * c)) return s.bary;  // degenerate face: the closest point's
  const double t1 = (c * e1.dot(d) - b * e2.dot(d)) / det, t2 = (a * e2.dot(d) - b * e1.dot(d)) / det;
  return {1 - t1 - t2, t1, t2};
}

}  // namespace

CarriedUv::CarriedUv(const FlattenResult& from) : from_(from) {
  TriangleMesh merged;
  int nv = 0, nf = 0;
  for (const Chart& c : from.charts) nv += c.disk.num_vertices(), nf += c.disk.num_faces();
  merged.V.resize(nv, 3);
  merged.F.resize(nf, 3);
  nv = nf = 0;
  for (size_t k = 0; k < from.charts.size(); ++k) {
    const TriangleMesh& d = from.charts[k].disk;
    merged.V.middleRows(nv, d.num_vertices()) = d.V;
    merged.F.middleRows(nf, d.num_faces()) = d.F.array() + nv;
    chart_of_face_.insert(chart_of_face_.end(), static_cast<size_t>(d.num_faces()),
                          static_cast<int>(k));
    nv += d.num_vertices();
    nf += d.num_faces();
  }
  if (nf > 0) all_ = std::make_unique<ClosestPointTree>(merged);
  per_chart_.resize(from.charts.size());
}

int CarriedUv::matched_chart(const Chart& chart) const {
  if (!all_) return -1;
  const Eigen::VectorXd area = face_areas(chart.disk);
  std::map<int, double> votes;
  for (int f = 0; f < chart.disk.num_faces(); ++f) {
    const Eigen::Vector3d centroid = (chart.disk.V.row(chart.disk.F(f, 0)) +
                                      chart.disk.V.row(chart.disk.F(f, 1)) +
                                      chart.disk.V.row(chart.disk.F(f, 2))) /
                                     3.0;
    const int k = chart_of_face_[static_cast<size_t>(all_->closest(centroid).face)];
    if (from_.charts[static_cast<size_t>(k)].side == chart.side) votes[k] += area[f];
  }
  int best = -1;
  double most = -1;
  for (const auto& [k, a] : votes)
    if (a > most) most = a, best = k;
  return best;
}

Eigen::MatrixX2d CarriedUv::operator()(const Chart& chart) const {
  const int k = matched_chart(chart);
  if (k < 0) return {};
  const Chart& from = from_.charts[static_cast<size_t>(k)];
  auto& tree = per_chart_[static_cast<size_t>(k)];
  if (!tree) tree = std::make_unique<ClosestPointTree>(from.disk);
  Eigen::MatrixX2d uv(chart.disk.num_vertices(), 2);
  for (int v = 0; v < chart.disk.num_vertices(); ++v) {
    const Eigen::Vector3d q = chart.disk.V.row(v).transpose();
    const SurfacePoint s = tree->closest(q);
    const Eigen::Vector3d b = extended_bary(from.disk, s, q);
    Eigen::RowVector2d p = Eigen::RowVector2d::Zero();
    for (int c = 0; c < 3; ++c) p += b[c] * from.uv.row(from.disk.F(s.face, c));
    uv.row(v) = p;
  }
  return uv;
}

}  // namespace cutflow::api
