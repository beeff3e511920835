#include "cutflow/flow/initialize.h"

#include "cutflow/core/errors.h"
#include "cutflow/levelset/init_spec.h"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <vector>

namespace cutflow {

Eigen::VectorXd plane_level_set(const TriangleMesh& tm, const Eigen::Vector3d& n, double D) {
  const double len = n.norm();
  if (!(len > 0) || !std::isfinite(len) || !std::isfinite(D))
    throw ArgumentError("plane init: the normal must be a finite nonzero vector");
  return (tm.V * n).array() / len - D / len;
}

namespace {

// The default plane of a vertex set: through its centroid, normal to the longest bounding-box
// axis, which cuts most shapes into two comparable halves.
struct AxisPlane {
  int axis = 0;
  double offset = 0;
};

template <class Rows>
AxisPlane axis_plane(const Rows& P) {
  const Eigen::Vector3d lo = P.colwise().minCoeff(), hi = P.colwise().maxCoeff();
  AxisPlane out;
  (hi - lo).maxCoeff(&out.axis);
  out.offset = P.col(out.axis).mean();
  return out;
}

const char* const kPerComponent = "plane-per-component";

}  // namespace

Eigen::VectorXd plane_per_component_level_set(const TriangleMesh& tm) {
  int count = 0;
  const std::vector<int> comp = vertex_components(tm, &count);
  std::vector<std::vector<int>> members(static_cast<size_t>(count));
  for (int v = 0; v < tm.num_vertices(); ++v) members[comp[v]].push_back(v);
  Eigen::VectorXd phi(tm.num_vertices());
  for (const auto& idx : members) {
    Eigen::MatrixX3d P(static_cast<Eigen::Index>(idx.size()), 3);
    for (size_t k = 0; k < idx.size(); ++k) P.row(static_cast<Eigen::Index>(k)) = tm.V.row(idx[k]);
    const AxisPlane plane = axis_plane(P);
    for (int v : idx) phi[v] = tm.V(v, plane.axis) - plane.offset;
  }
  return phi;
}

std::string effective_init_spec(const TriangleMesh& tm, const std::string& spec) {
  if (!spec.empty()) return spec;
  int count = 0;
  if (tm.num_vertices() > 0) vertex_components(tm, &count);
  // Several components: one global plane may miss the small ones, so each gets its own plane.
  if (count > 1) return kPerComponent;
  const AxisPlane plane = axis_plane(tm.V);
  std::ostringstream os;
  os << std::setprecision(17) << "plane:" << (plane.axis == 0) << "," << (plane.axis == 1) << ","
     << (plane.axis == 2) << "," << plane.offset;
  return os.str();
}

Eigen::VectorXd initial_level_set(const TriangleMesh& tm, const std::string& spec_in) {
  const InitSpec spec = parse_init_spec(effective_init_spec(tm, spec_in));
  if (spec.kind == InitSpec::Kind::PlanePerComponent) return plane_per_component_level_set(tm);
  if (spec.kind != InitSpec::Kind::Plane)
    throw ArgumentError(spec.name() + ": starts the N-region flow, not a two-region level set");
  const auto& x = spec.numbers;
  Eigen::VectorXd phi = plane_level_set(tm, Eigen::Vector3d(x[0], x[1], x[2]), x[3]);
  if (tm.num_vertices() > 0 && !(phi.minCoeff() < 0 && phi.maxCoeff() > 0))
    throw ArgumentError(spec.name() +
                        ": the plane misses the mesh (every vertex is on one "
                        "side), so there is nothing to cut");
  return phi;
}

}  // namespace cutflow
