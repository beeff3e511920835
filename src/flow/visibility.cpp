#include "cutflow/flow/visibility.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/parse_number.h"
#include "cutflow/flow/length_smoothing.h"
#include "cutflow/geometry/closest_point.h"
#include "cutflow/geometry/operators.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>

namespace cutflow {

namespace {

[[noreturn]] void bad_spec(const std::string& spec, const std::string& why) {
  throw ArgumentError("hide_from (--hide-from) '" + spec + "' " + why);
}

bool parse_number(const std::string& t, double& x) {
  const auto v = parse_double(t);
  if (v) x = *v;
  return v && std::isfinite(*v);
}

// "views:K" → K (0 if the spec is a point).
int views_count(const std::string& spec) {
  if (spec.rfind("views:", 0) != 0) return 0;
  double k = 0;
  if (!parse_number(spec.substr(6), k) || k != std::floor(k) || k < 1 || k > 1000)
    bad_spec(spec, "must be views:K with K an integer in 1 ... 1000");
  return static_cast<int>(k);
}

Eigen::Vector3d parse_point(const std::string& spec) {
  std::vector<double> v;
  std::stringstream ss(spec);
  std::string t;
  while (std::getline(ss, t, ',')) {
    double x = 0;
    if (!parse_number(t, x)) bad_spec(spec, "must be X,Y,Z (three finite numbers) or views:K");
    v.push_back(x);
  }
  if (v.size() != 3 || spec.back() == ',')
    bad_spec(spec, "must be X,Y,Z (three finite numbers) or views:K");
  return {v[0], v[1], v[2]};
}

double mean_edge(const TriangleMesh& tm) {
  double sum = 0;
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int c = 0; c < 3; ++c)
      sum += (tm.V.row(tm.F(f, c)) - tm.V.row(tm.F(f, (c + 1) % 3))).norm();
  return tm.num_faces() > 0 ? sum / (3.0 * tm.num_faces()) : 0;
}

bool has_boundary(const TriangleMesh& tm) {
  for (char b : boundary_vertex_flags(tm))
    if (b) return true;
  return false;
}

Eigen::VectorXd visibility_on(const ClosestPointTree& tree, const Eigen::MatrixX3d& normals,
                              const Eigen::Vector3d& camera, double offset) {
  const TriangleMesh& tm = tree.mesh();
  Eigen::VectorXd v = Eigen::VectorXd::Zero(tm.num_vertices());
  for (int i = 0; i < tm.num_vertices(); ++i) {
    const Eigen::Vector3d p = tm.V.row(i);
    const Eigen::Vector3d to = camera - p;
    const double dist = to.norm();
    if (!(dist > offset)) continue;
    const Eigen::Vector3d e = to / dist;
    if (!(normals.row(i).dot(e) > 0)) continue;  // facing away
    v[i] = tree.segment_hits(p + offset * e, camera) ? 0.0 : 1.0;
  }
  return v;
}

}  // namespace

void check_camera_specs(const std::vector<std::string>& specs) {
  for (const auto& s : specs)
    if (views_count(s) == 0) parse_point(s);
}

std::vector<Eigen::Vector3d> camera_positions(const std::vector<std::string>& specs,
                                              const TriangleMesh& tm) {
  std::vector<Eigen::Vector3d> cams;
  const Eigen::Vector3d centroid = tm.V.colwise().mean();
  const double radius = (tm.V.rowwise() - centroid.transpose()).rowwise().norm().maxCoeff();
  for (const auto& s : specs) {
    const int k = views_count(s);
    if (k == 0) {
      cams.push_back(parse_point(s));
      continue;
    }
    const double golden = M_PI * (3 - std::sqrt(5.0));
    for (int j = 0; j < k; ++j) {  // Fibonacci lattice on the sphere
      const double z = k == 1 ? 0.0 : 1 - 2 * (j + 0.5) / k;
      const double r = std::sqrt(std::max(0.0, 1 - z * z)), a = golden * j;
      cams.push_back(centroid + 3 * radius * Eigen::Vector3d(r * std::cos(a), r * std::sin(a), z));
    }
  }
  return cams;
}

Eigen::MatrixX3d vertex_normals(const TriangleMesh& tm) {
  Eigen::MatrixX3d n = Eigen::MatrixX3d::Zero(tm.num_vertices(), 3);
  for (int f = 0; f < tm.num_faces(); ++f) {
    const Eigen::Vector3d a = tm.V.row(tm.F(f, 0)), b = tm.V.row(tm.F(f, 1)),
                          c = tm.V.row(tm.F(f, 2));
    const Eigen::Vector3d area_normal = 0.5 * (b - a).cross(c - a);
    for (int k = 0; k < 3; ++k) n.row(tm.F(f, k)) += area_normal.transpose();
  }
  for (int i = 0; i < tm.num_vertices(); ++i) {
    const double len = n.row(i).norm();
    if (len > 0) n.row(i) /= len;
  }
  return n;
}

Eigen::VectorXd vertex_visibility(const TriangleMesh& tm, const Eigen::Vector3d& camera) {
  const ClosestPointTree tree(tm);
  return visibility_on(tree, vertex_normals(tm), camera, 1e-3 * mean_edge(tm));
}

VisibilityPenalty visibility_penalty(const TriangleMesh& tm,
                                     const std::vector<Eigen::Vector3d>& cameras, double weight,
                                     double smoothing) {
  CUTFLOW_CHECK(!cameras.empty(), "visibility penalty: no camera");
  CUTFLOW_CHECK(weight >= 0 && std::isfinite(weight), "visibility penalty: weight must be >= 0");
  VisibilityPenalty out;
  const ClosestPointTree tree(tm);
  const Eigen::MatrixX3d normals = vertex_normals(tm);
  const double h = mean_edge(tm);
  const bool closed = !has_boundary(tm);
  // (W_V + t L)⁻¹ W_V, one diffusion step over smoothing·√A: a length of the surface, not of
  // its triangulation, so η and its gradient (the divergence form's ∂η/∂n) do not steepen on
  // a finer mesh.
  const double length = smoothing * std::sqrt(face_areas(tm).sum());
  std::unique_ptr<LengthSmoother> smoother;
  if (length > 0) smoother = std::make_unique<LengthSmoother>(tm, length * length);
  out.eta = Eigen::VectorXd::Zero(tm.num_vertices());
  for (const Eigen::Vector3d& cam : cameras) {
    char where[128];
    std::snprintf(where, sizeof where, "camera (%g, %g, %g)", cam.x(), cam.y(), cam.z());
    // Inside a closed surface: an odd number of crossings along any ray (a skewed direction
    // avoids edges and vertices hit exactly).
    if (closed && tree.ray_crossings(cam, Eigen::Vector3d(0.5773, 0.5774, 0.5775)) % 2 == 1)
      out.warnings.push_back(std::string(where) +
                             " is inside the mesh: it sees only the inner side");
    Eigen::VectorXd v = visibility_on(tree, normals, cam, 1e-3 * h);
    out.visible_vertices.push_back(static_cast<int>((v.array() > 0).count()));
    if (out.visible_vertices.back() == 0)
      out.warnings.push_back(std::string(where) + " sees no vertex");
    if (smoother) v = smoother->apply(v).cwiseMax(0.0).cwiseMin(1.0);
    for (int i = 0; i < tm.num_vertices(); ++i) {
      const Eigen::Vector3d e = (cam - Eigen::Vector3d(tm.V.row(i))).normalized();
      out.eta[i] = std::max(out.eta[i], weight * v[i] * std::max(0.0, normals.row(i).dot(e)));
    }
  }
  if (*std::max_element(out.visible_vertices.begin(), out.visible_vertices.end()) == 0)
    throw InvalidInputError("hide_from (--hide-from): no vertex is visible from any of the " +
                            std::to_string(cameras.size()) + " camera(s)" +
                            (out.warnings.empty() ? "" : "; " + out.warnings.front()));
  return out;
}

double visible_length(const TriangleMesh& tm, const std::vector<Eigen::MatrixX3d>& polylines,
                      const Eigen::Vector3d& camera, int samples) {
  const ClosestPointTree tree(tm);
  const double offset = 1e-2 * mean_edge(tm);
  double total = 0;
  for (const auto& line : polylines)
    for (Eigen::Index k = 0; k + 1 < line.rows(); ++k) {
      const Eigen::Vector3d a = line.row(k), b = line.row(k + 1);
      const double len = (b - a).norm();
      int seen = 0;
      for (int s = 0; s < samples; ++s) {
        const Eigen::Vector3d p = a + (s + 0.5) / samples * (b - a);
        const Eigen::Vector3d e = (camera - p).normalized();
        seen += !tree.segment_hits(p + offset * e, camera);
      }
      total += len * seen / samples;
    }
  return total;
}

}  // namespace cutflow
