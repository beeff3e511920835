#include "cutflow/mesh/remesh.h"

#include "cutflow/core/errors.h"
#include "cutflow/geometry/curvature.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/mesh/mesh_conversion.h"

#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <utility>
#include <vector>

namespace cutflow {

namespace PMP = CGAL::Polygon_mesh_processing;

RemeshResult remesh_isotropic(const Mesh& input, const RemeshOptions& options) {
  if (!(options.target_factor > 0) || !std::isfinite(options.target_factor))
    throw ArgumentError("remesh: the target edge length factor must be > 0");
  if (options.iterations < 1) throw ArgumentError("remesh: iterations must be >= 1");
  RemeshResult out;
  out.mesh = input;
  out.mesh.collect_garbage();
  Mesh& mesh = out.mesh;
  {
    const TriangleMesh before = to_triangle_mesh(mesh);
    out.vertices_before = before.num_vertices();
    out.faces_before = before.num_faces();
    out.mean_edge_before = before.num_faces() > 0 ? mean_edge_length(before) : 0;
  }
  if (out.faces_before == 0) return out;
  out.target_edge_length = options.target_factor * out.mean_edge_before;

  auto constrained = mesh.add_property_map<EdgeIndex, bool>("e:cutflow_constrained", false).first;
  if (options.protect_boundary) {
    std::vector<EdgeIndex> border;
    for (EdgeIndex e : mesh.edges())
      if (mesh.is_border(e)) {
        constrained[e] = true;
        border.push_back(e);
      }
    // Protected edges are never split by the remesher, so long boundary edges would leave
    // needles next to the boundary: split them first (new pieces inherit the constraint).
    if (!border.empty())
      PMP::split_long_edges(border, 4.0 / 3.0 * out.target_edge_length, mesh,
                            PMP::parameters::edge_is_constrained_map(constrained));
  }
  PMP::isotropic_remeshing(faces(mesh), out.target_edge_length, mesh,
                           PMP::parameters::number_of_iterations(options.iterations)
                               .edge_is_constrained_map(constrained)
                               .protect_constraints(options.protect_boundary));
  mesh.remove_property_map(constrained);
  mesh.collect_garbage();

  const TriangleMesh after = to_triangle_mesh(mesh);
  out.vertices_after = after.num_vertices();
  out.faces_after = after.num_faces();
  out.mean_edge_after = after.num_faces() > 0 ? mean_edge_length(after) : 0;
  return out;
}

namespace {

using EdgeKey = std::pair<int, int>;
EdgeKey edge_key(int a, int b) { return {std::min(a, b), std::max(a, b)}; }

}  // namespace

CurvatureRefineResult refine_curvature(const TriangleMesh& tm,
                                       const CurvatureRefineOptions& options) {
  if (!(options.bound > 0)) throw ArgumentError("refine-curvature: the bound must be > 0");
  CurvatureRefineResult out;
  out.mesh = tm;
  out.faces_before = tm.num_faces();
  const long cap =
      options.max_faces > 0 ? options.max_faces : std::max<long>(4 * out.faces_before, 50000);
  TriangleMesh& m = out.mesh;
  std::vector<Eigen::RowVector3d> V;
  std::vector<Eigen::RowVector3i> F;
  for (;;) {
    if (m.num_faces() == 0) {
      out.converged = true;
      break;
    }
    const Eigen::VectorXd K = face_gaussian_curvature(m);
    const double kmax = K.cwiseAbs().maxCoeff();
    if (out.rounds == 0) out.max_abs_curvature_before = kmax;
    out.max_abs_curvature_after = kmax;
    if (kmax < options.bound) {
      out.converged = true;
      break;
    }
    if (out.rounds >= options.max_rounds || m.num_faces() >= cap) {
      out.cap_hit = true;
      break;
    }
    // Each vertex's curvature share in a face is proportional to its corner angle (θ̃ − θ =
    // θ (2π/Θ − 1)); the corner with the largest share is the one whose angle to split.
    const Eigen::MatrixX3d theta = corner_angles(m);
    const Eigen::VectorXd sums = vertex_angle_sums(m);
    const std::vector<char> boundary = boundary_vertex_flags(m);
    std::vector<int> order;
    for (int f = 0; f < m.num_faces(); ++f)
      if (std::abs(K[f]) >= options.bound) order.push_back(f);
    std::sort(order.begin(), order.end(),
              [&](int a, int b) { return std::abs(K[a]) > std::abs(K[b]); });

    // Faces on both sides of a split edge are locked, so every face has at most one split
    // edge per round and the split stays conforming; the rest waits for the next round.
    std::map<EdgeKey, std::vector<int>> edge_faces;
    for (int f = 0; f < m.num_faces(); ++f)
      for (int k = 0; k < 3; ++k) edge_faces[edge_key(m.F(f, k), m.F(f, (k + 1) % 3))].push_back(f);
    std::vector<char> locked(static_cast<size_t>(m.num_faces()), 0);
    std::vector<int> split_corner(static_cast<size_t>(m.num_faces()), -1);  // corner opposite
    std::map<EdgeKey, int> midpoint;
    V.clear();
    for (int v = 0; v < m.num_vertices(); ++v) V.emplace_back(m.V.row(v));
    long budget = cap - m.num_faces();
    for (int f : order) {
      if (locked[f] || budget <= 0) continue;
      int corner = 0;
      double best = -1;
      for (int k = 0; k < 3; ++k) {
        const int v = m.F(f, k);
        const double share =
            boundary[v] || !(sums[v] > 0) ? 0 : std::abs(theta(f, k) * (2 * M_PI / sums[v] - 1));
        if (share > best) best = share, corner = k;
      }
      const EdgeKey e = edge_key(m.F(f, (corner + 1) % 3), m.F(f, (corner + 2) % 3));
      const std::vector<int>& nb = edge_faces[e];
      if (std::any_of(nb.begin(), nb.end(), [&](int g) { return locked[g] != 0; })) continue;
      midpoint[e] = static_cast<int>(V.size());
      V.push_back(0.5 * (V[e.first] + V[e.second]));
      for (int g : nb) {
        locked[g] = 1;
        for (int k = 0; k < 3; ++k)
          if (edge_key(m.F(g, (k + 1) % 3), m.F(g, (k + 2) % 3)) == e) split_corner[g] = k;
      }
      budget -= static_cast<long>(nb.size());
      ++out.splits;
    }
    if (midpoint.empty()) {  // only when the cap leaves no room
      out.cap_hit = true;
      break;
    }
    // Face (a, b, c) split across bc at m becomes (a, b, m) and (a, m, c): same orientation.
    F.clear();
    for (int f = 0; f < m.num_faces(); ++f) {
      const int k = split_corner[f];
      if (k < 0) {
        F.push_back(m.F.row(f));
        continue;
      }
      const int a = m.F(f, k), b = m.F(f, (k + 1) % 3), c = m.F(f, (k + 2) % 3);
      const int mid = midpoint.at(edge_key(b, c));
      F.emplace_back(a, b, mid);
      F.emplace_back(a, mid, c);
    }
    m.V.resize(static_cast<Eigen::Index>(V.size()), 3);
    for (size_t v = 0; v < V.size(); ++v) m.V.row(static_cast<Eigen::Index>(v)) = V[v];
    m.F.resize(static_cast<Eigen::Index>(F.size()), 3);
    for (size_t f = 0; f < F.size(); ++f) m.F.row(static_cast<Eigen::Index>(f)) = F[f];
    ++out.rounds;
  }
  out.faces_after = m.num_faces();
  return out;
}

}  // namespace cutflow
