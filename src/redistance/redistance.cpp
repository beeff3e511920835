#include "cutflow/redistance/redistance.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/parallel.h"

#include <Eigen/Geometry>  // cross product

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <string>
#include <utility>

namespace cutflow {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// === Adjacency ===============================================================================

/// Vertex → incident faces in compressed (CSR) form: faces of v are face_ids[offsets[v] ..
/// offsets[v+1]). Built once per call so the marching loop touches contiguous memory.
struct VertexFaces {
  std::vector<int> offsets;
  std::vector<int> face_ids;
};

void check_faces(const TriangleMesh& tm, const char* stage) {
  const int nv = tm.num_vertices();
  for (int f = 0; f < tm.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int v = tm.F(f, k);
      CUTFLOW_CHECK(v >= 0 && v < nv, std::string(stage) + ": face " + std::to_string(f) +
                                          " has vertex index " + std::to_string(v) +
                                          " outside [0, " + std::to_string(nv) + ")");
    }
  }
}

VertexFaces build_vertex_faces(const TriangleMesh& tm) {
  const int nv = tm.num_vertices();
  const int nf = tm.num_faces();
  VertexFaces vf;
  vf.offsets.assign(nv + 1, 0);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) ++vf.offsets[tm.F(f, k) + 1];
  for (int v = 0; v < nv; ++v) vf.offsets[v + 1] += vf.offsets[v];
  vf.face_ids.resize(vf.offsets[nv]);
  std::vector<int> fill(vf.offsets.begin(), vf.offsets.end() - 1);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) vf.face_ids[fill[tm.F(f, k)]++] = f;
  return vf;
}

// === Local updates ===========================================================================

/// Planar-wavefront update of C from known corners A, B (values ta ≤/≥ tb in any order).
/// Returns +inf when the update is not admissible, so the caller keeps the edge updates.
///
/// In the triangle's own plane put A at the origin and B on the +x axis, C above (y > 0). A
/// plane wave T(x) = ta + g·x with |g| = 1 through both known values has g_x = (tb − ta)/|AB|
/// and g_y = +sqrt(1 − g_x²) (it must travel toward C). This is the quadratic of Kimmel–Sethian
/// solved in closed form; it is exact for any planar distance field.
double triangle_update(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                       const Eigen::Vector3d& c, double ta, double tb) {
  const Eigen::Vector3d e = b - a;
  const Eigen::Vector3d f = c - a;
  const double len_ab = e.norm();
  const double twice_area = e.cross(f).norm();
  // Zero-length or collinear corners have no plane; the edge updates are still valid.
  if (!(len_ab > 0.0) || !(twice_area > 1e-12 * len_ab * f.norm())) return kInf;
  const double cx = e.dot(f) / len_ab;
  const double cy = twice_area / len_ab;

  const double gx = (tb - ta) / len_ab;
  // |Δt| ≥ |AB|: the front runs along AB (or the data is inconsistent); no unit gradient lies
  // strictly inside, and the edge update from the earlier corner is already exact.
  if (!(std::abs(gx) < 1.0)) return kInf;
  const double gy = std::sqrt(1.0 - gx * gx);

  // Causality (upwind) condition: the characteristic through C, traced back along −g, must hit
  // segment AB, i.e. g lies between the directions A→C and B→C. Written without division.
  if (cx * gy - cy * gx < 0.0) return kInf;
  if ((len_ab - cx) * gy + cy * gx < 0.0) return kInf;

  const double tc = ta + gx * cx + gy * cy;
  // Monotonicity: a value below a known corner would break the heap ordering.
  if (!(tc >= std::max(ta, tb))) return kInf;
  return tc;
}

}  // namespace

// === Fast marching ===========================================================================

namespace {

Eigen::VectorXd march(const TriangleMesh& tm, const VertexFaces& vf, const std::vector<int>& seeds,
                      const std::vector<double>& seed_values, const FastMarchingOptions& options) {
  const int nv = tm.num_vertices();
  CUTFLOW_CHECK(seeds.size() == seed_values.size(),
                "fast_marching_distance: " + std::to_string(seeds.size()) + " seeds but " +
                    std::to_string(seed_values.size()) + " seed values");
  CUTFLOW_CHECK(!std::isnan(options.max_distance),
                "fast_marching_distance: max_distance is NaN");

  Eigen::VectorXd dist = Eigen::VectorXd::Constant(nv, kInf);
  std::vector<char> is_known(nv, 0);
  // Min-heap of (tentative distance, vertex); ties go to the smaller index, which keeps the
  // output deterministic. Stale entries are skipped on pop (lazy deletion).
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> heap;

  for (std::size_t s = 0; s < seeds.size(); ++s) {
    const int v = seeds[s];
    const double t = seed_values[s];
    CUTFLOW_CHECK(v >= 0 && v < nv, "fast_marching_distance: seed index " + std::to_string(v) +
                                        " outside [0, " + std::to_string(nv) + ")");
    CUTFLOW_CHECK(std::isfinite(t) && t >= 0.0,
                  "fast_marching_distance: seed " + std::to_string(v) + " has value " +
                      std::to_string(t) + " (need finite, >= 0)");
    if (t < dist[v]) {
      dist[v] = t;
      heap.emplace(t, v);
    }
  }

  auto pos = [&](int v) -> Eigen::Vector3d { return tm.V.row(v).transpose(); };

  while (!heap.empty()) {
    const auto [t, v] = heap.top();
    heap.pop();
    if (is_known[v] || t > dist[v]) continue;  // stale entry
    if (t > options.max_distance) break;       // everything left is farther still
    is_known[v] = 1;
    const Eigen::Vector3d pv = pos(v);

    // Newly known v updates the unknown corners of its faces. A triangle update needs both
    // other corners known, so it is tried exactly when the second of them becomes known; the
    // edge update from v is always tried, and is the fallback for obtuse or degenerate faces.
    for (int idx = vf.offsets[v]; idx < vf.offsets[v + 1]; ++idx) {
      const int f = vf.face_ids[idx];
      for (int k = 0; k < 3; ++k) {
        const int c = tm.F(f, k);
        if (c == v || is_known[c]) continue;
        // The third corner w (not v, not c); repeated indices in a face fall back to edges.
        int w = -1;
        for (int j = 0; j < 3; ++j) {
          const int u = tm.F(f, j);
          if (u != v && u != c) w = u;
        }
        const Eigen::Vector3d pc = pos(c);
        double tc = t + (pc - pv).norm();
        if (w >= 0 && is_known[w]) tc = std::min(tc, triangle_update(pv, pos(w), pc, t, dist[w]));
        if (tc < dist[c]) {
          dist[c] = tc;
          heap.emplace(tc, c);
        }
      }
    }
  }

  // Tentative values that were never accepted (beyond max_distance) are not distances.
  for (int v = 0; v < nv; ++v)
    if (!is_known[v]) dist[v] = kInf;
  return dist;
}

// Redistancing (paper Sec. 6.4) of one column, with the adjacency and components given.
Eigen::VectorXd redistance_one(const TriangleMesh& tm, const VertexFaces& vf,
                               const std::vector<int>& component, int num_components,
                               const Eigen::VectorXd& phi, const FastMarchingOptions& options) {
  const int nv = tm.num_vertices();
  CUTFLOW_CHECK(phi.size() == nv, "redistance: phi has " + std::to_string(phi.size()) +
                                      " entries, mesh has " + std::to_string(nv) + " vertices");
  CUTFLOW_CHECK(phi.allFinite(), "redistance: phi has non-finite values");

  // Vertices adjacent to the cut: endpoints of a face edge whose ends lie on different sides.
  // Their values are kept so the zero set does not drift (paper Sec. 6.4).
  std::vector<char> is_cut_adjacent(nv, 0);
  for (int f = 0; f < tm.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int i = tm.F(f, k);
      const int j = tm.F(f, (k + 1) % 3);
      if ((phi[i] < 0.0) != (phi[j] < 0.0)) is_cut_adjacent[i] = is_cut_adjacent[j] = 1;
    }
  }

  std::vector<int> seeds;
  std::vector<double> seed_values;
  std::vector<char> has_crossing(num_components, 0);
  for (int v = 0; v < nv; ++v) {
    if (!is_cut_adjacent[v]) continue;
    seeds.push_back(v);
    seed_values.push_back(std::abs(phi[v]));
    has_crossing[component[v]] = 1;
  }
  const Eigen::VectorXd dist = march(tm, vf, seeds, seed_values, options);

  // Components reached by no seed keep φ; those with a crossing but beyond max_distance are
  // clamped to ±max_distance.
  Eigen::VectorXd out = phi;
  for (int v = 0; v < nv; ++v) {
    if (is_cut_adjacent[v] || !has_crossing[component[v]]) continue;
    const double sign = phi[v] < 0.0 ? -1.0 : 1.0;
    out[v] = sign * (std::isfinite(dist[v]) ? dist[v] : options.max_distance);
  }
  return out;
}

}  // namespace

// === Redistancer =============================================================================

struct Redistancer::Adjacency {
  VertexFaces vertex_faces;
  std::vector<int> component;
  int num_components = 0;
};

Redistancer::Redistancer(const TriangleMesh& tm) : tm_(tm) {
  check_faces(tm, "redistance");
  auto adjacency = std::make_shared<Adjacency>();
  adjacency->vertex_faces = build_vertex_faces(tm);
  adjacency->component = vertex_components(tm, &adjacency->num_components);
  adjacency_ = std::move(adjacency);
}

Eigen::VectorXd Redistancer::distance(const std::vector<int>& seeds,
                                      const std::vector<double>& seed_values,
                                      const FastMarchingOptions& options) const {
  return march(tm_, adjacency_->vertex_faces, seeds, seed_values, options);
}

Eigen::VectorXd Redistancer::redistance(const Eigen::VectorXd& phi,
                                        const FastMarchingOptions& options) const {
  return redistance_one(tm_, adjacency_->vertex_faces, adjacency_->component,
                        adjacency_->num_components, phi, options);
}

Eigen::MatrixXd Redistancer::redistance_columns(const Eigen::MatrixXd& phi,
                                                const std::vector<char>& columns,
                                                const FastMarchingOptions& options) const {
  CUTFLOW_CHECK(static_cast<Eigen::Index>(columns.size()) == phi.cols(),
                "redistance: column mask has the wrong size");
  Eigen::MatrixXd out = phi;
  std::vector<int> todo;
  for (int k = 0; k < static_cast<int>(columns.size()); ++k)
    if (columns[k]) todo.push_back(k);
  // Columns are independent: spread them over the cores. Each column is computed exactly as
  // alone, so the result does not depend on the number of threads.
  parallel_for(static_cast<int>(todo.size()),
               [&](int i) { out.col(todo[i]) = redistance(phi.col(todo[i]), options); });
  return out;
}

// === One-shot functions ======================================================================

Eigen::VectorXd fast_marching_distance(const TriangleMesh& tm, const std::vector<int>& seeds,
                                       const std::vector<double>& seed_values,
                                       const FastMarchingOptions& options) {
  check_faces(tm, "fast_marching_distance");
  return march(tm, build_vertex_faces(tm), seeds, seed_values, options);
}

Eigen::VectorXd redistance(const TriangleMesh& tm, const Eigen::VectorXd& phi,
                           const FastMarchingOptions& options) {
  CUTFLOW_CHECK(phi.size() == tm.num_vertices(), "redistance: phi has " +
                std::to_string(phi.size()) + " entries, mesh has " +
                std::to_string(tm.num_vertices()) + " vertices");
  return Redistancer(tm).redistance(phi, options);
}

}  // namespace cutflow
