#include "cutflow/redistance/redistance.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/parallel.h"

#include <Eigen/Geometry>  // cross product

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace cutflow {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Cache hint; a no-op where the builtin is unavailable.
inline void prefetch(const void* p) {
#if defined(__GNUC__) || defined(__clang__)
  __builtin_prefetch(p);
#else
  (void)p;
#endif
}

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

// === Local updates ===========================================================================
//
// Planar-wavefront update of C from known corners A, B (values ta ≤/≥ tb in any order).
// In the triangle's own plane put A at the origin and B on the +x axis, C above (y > 0). A
// plane wave T(x) = ta + g·x with |g| = 1 through both known values has g_x = (tb − ta)/|AB|
// and g_y = +sqrt(1 − g_x²) (it must travel toward C). This is the quadratic of Kimmel–Sethian
// solved in closed form; it is exact for any planar distance field.
//
// The update is split in two: triangle_frame() (C's coordinates in that frame, which depend on
// the mesh only) is evaluated once per mesh, planar_update() (the part depending on ta, tb) in
// the marching loop. The arithmetic is the same as in one function, so the results are too.

/// C's coordinates (cx, cy) in the frame above; false when A, B, C span no plane (zero-length
/// or collinear corners), where only the edge updates are valid.
bool triangle_frame(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                    double& cx, double& cy) {
  const Eigen::Vector3d e = b - a;
  const Eigen::Vector3d f = c - a;
  const double len_ab = e.norm();
  const double twice_area = e.cross(f).norm();
  if (!(len_ab > 0.0) || !(twice_area > 1e-12 * len_ab * f.norm())) return false;
  cx = e.dot(f) / len_ab;
  cy = twice_area / len_ab;
  return true;
}

/// The value at C from the frame (len_ab = |AB|, cx, cy), or +inf when the update is not
/// admissible, so the caller keeps the edge updates.
double planar_update(double len_ab, double cx, double cy, double ta, double tb) {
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

// === Per-mesh data ===========================================================================

/// Face f seen from one of its corners v: the other corners ("targets") and what a newly known
/// v needs to update them. The marching loop then reads one contiguous record per incident face
/// (one cache line) instead of gathering F and V rows and recomputing lengths and frames.
struct alignas(64) Wedge {
  int target[2] = {-1, -1};         ///< the other corners; -1 if absent (repeated indices)
  bool planar[2] = {false, false};  ///< target[k] has a triangle update from v, target[1 − k]
  double length[2] = {0.0, 0.0};    ///< |target[k] − v|: the edge update, and |AB| of the other
  double cx[2] = {0.0, 0.0};        ///< target[k] in the frame A = v, B = target[1 − k]
  double cy[2] = {0.0, 0.0};
};

/// Min-heap of the tentative vertices keyed by (distance, vertex index): ties go to the smaller
/// index, which keeps the output deterministic. Indexed (slot[v] = position in the heap), so a
/// vertex is in it at most once and a lower distance moves it up in place: no stale entries to
/// skip, and the top is always the next vertex to accept. 4-ary: shallower than binary.
class VertexHeap {
 public:
  explicit VertexHeap(int nv) : slot_(nv, -1) {}
  bool empty() const { return heap_.empty(); }
  int top() const { return heap_.front().v; }
  /// Removes and returns the minimum.
  std::pair<double, int> pop() {
    const Entry top = heap_.front();
    slot_[top.v] = -1;
    const Entry last = heap_.back();
    heap_.pop_back();
    if (!heap_.empty()) sift_down(0, last);
    return {top.t, top.v};
  }
  /// Inserts v with key t, or lowers its key to t (t must not be above its current key).
  void push_or_decrease(int v, double t) {
    if (slot_[v] < 0) {
      heap_.emplace_back();
      sift_up(heap_.size() - 1, {t, v});
    } else {
      sift_up(static_cast<std::size_t>(slot_[v]), {t, v});
    }
  }
  void clear() {
    for (const Entry& e : heap_) slot_[e.v] = -1;
    heap_.clear();
  }

 private:
  static constexpr std::size_t kArity = 4;
  struct Entry {
    double t;
    int v;
  };
  static bool less(const Entry& a, const Entry& b) {
    return a.t < b.t || (a.t == b.t && a.v < b.v);
  }
  void place(std::size_t i, const Entry& e) {
    heap_[i] = e;
    slot_[e.v] = static_cast<int>(i);
  }
  // Move the hole at i up (down) until e fits there.
  void sift_up(std::size_t i, const Entry& e) {
    while (i > 0) {
      const std::size_t parent = (i - 1) / kArity;
      if (!less(e, heap_[parent])) break;
      place(i, heap_[parent]);
      i = parent;
    }
    place(i, e);
  }
  void sift_down(std::size_t i, const Entry& e) {
    const std::size_t n = heap_.size();
    for (;;) {
      const std::size_t first = kArity * i + 1;
      if (first >= n) break;
      std::size_t best = first;
      const std::size_t end = std::min(first + kArity, n);
      for (std::size_t c = first + 1; c < end; ++c)
        if (less(heap_[c], heap_[best])) best = c;
      if (!less(heap_[best], e)) break;
      place(i, heap_[best]);
      i = best;
    }
    place(i, e);
  }
  std::vector<Entry> heap_;
  std::vector<int> slot_;  // position of v in heap_, -1 if not in it
};

/// Work arrays of one call. Between calls they are clean (dist = +inf, flags 0, heap empty),
/// and a call resets only the vertices it touched, so the marching cost is proportional to
/// the band.
struct Scratch {
  explicit Scratch(int nv) : dist(nv, kInf), known(nv, 0), cut(nv, 0), negative(nv), heap(nv) {}
  std::vector<double> dist;
  std::vector<char> known;
  std::vector<char> cut;                // redistance: vertex adjacent to the zero crossing (a seed)
  std::vector<unsigned char> negative;  // redistance: φ < 0 (overwritten by each call)
  std::vector<int> touched;             // vertices whose dist is finite
  VertexHeap heap;
};

/// What marching needs of a mesh, built once per Redistancer.
struct MeshData {
  int num_vertices = 0;
  // Wedges of vertex v: wedges[wedge_offsets[v] .. wedge_offsets[v + 1]), one per incident
  // corner, in face order.
  std::vector<int> wedge_offsets;
  std::vector<Wedge> wedges;
  std::vector<int> faces;  // F, row-major (3 per face), for the crossing scan
  std::vector<int> component;
  int num_components = 0;

  // Scratch reused across calls and threads (each in use by one call at a time); the results
  // never depend on which one a call gets.
  mutable std::mutex pool_mutex;
  mutable std::vector<std::unique_ptr<Scratch>> pool;
};

/// Everything but the components (which only redistance needs). The frames are computed with
/// the same expressions (and inputs) as a direct evaluation in the marching loop would use.
void build_wedges(const TriangleMesh& tm, MeshData& adj) {
  const int nv = tm.num_vertices();
  const int nf = tm.num_faces();
  adj.num_vertices = nv;
  adj.wedge_offsets.assign(nv + 1, 0);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) ++adj.wedge_offsets[tm.F(f, k) + 1];
  for (int v = 0; v < nv; ++v) adj.wedge_offsets[v + 1] += adj.wedge_offsets[v];
  adj.wedges.resize(adj.wedge_offsets[nv]);
  adj.faces.resize(3 * static_cast<std::size_t>(nf));

  auto pos = [&](int v) -> Eigen::Vector3d { return tm.V.row(v).transpose(); };
  std::vector<int> fill(adj.wedge_offsets.begin(), adj.wedge_offsets.end() - 1);
  for (int f = 0; f < nf; ++f) {
    for (int i = 0; i < 3; ++i) {
      const int v = tm.F(f, i);
      adj.faces[3 * static_cast<std::size_t>(f) + i] = v;
      Wedge& wedge = adj.wedges[fill[v]++];
      const Eigen::Vector3d pv = pos(v);
      int n = 0;
      for (int k = 0; k < 3; ++k) {
        const int c = tm.F(f, k);
        if (c == v) continue;
        const Eigen::Vector3d pc = pos(c);
        wedge.target[n] = c;
        wedge.length[n] = (pc - pv).norm();
        // The third corner w (not v, not c); faces with repeated indices only get edge updates.
        int w = -1;
        for (int j = 0; j < 3; ++j) {
          const int u = tm.F(f, j);
          if (u != v && u != c) w = u;
        }
        if (w >= 0) wedge.planar[n] = triangle_frame(pv, pos(w), pc, wedge.cx[n], wedge.cy[n]);
        ++n;
      }
    }
  }
}

/// Checks out a clean scratch for one call; returns it to the pool only once cleaned up, so an
/// exception mid-call just drops it.
class ScratchLease {
 public:
  explicit ScratchLease(const MeshData& adj) : adj_(adj) {
    {
      std::lock_guard<std::mutex> lock(adj_.pool_mutex);
      if (!adj_.pool.empty()) {
        scratch_ = std::move(adj_.pool.back());
        adj_.pool.pop_back();
      }
    }
    if (!scratch_) scratch_ = std::make_unique<Scratch>(adj_.num_vertices);
  }
  Scratch& operator*() { return *scratch_; }
  /// Call once the scratch is clean again.
  void give_back() {
    std::lock_guard<std::mutex> lock(adj_.pool_mutex);
    adj_.pool.push_back(std::move(scratch_));
  }

 private:
  const MeshData& adj_;
  std::unique_ptr<Scratch> scratch_;
};

// === Fast marching ===========================================================================

void check_march_input(int nv, const std::vector<int>& seeds,
                       const std::vector<double>& seed_values, const FastMarchingOptions& options) {
  CUTFLOW_CHECK(seeds.size() == seed_values.size(),
                "fast_marching_distance: " + std::to_string(seeds.size()) + " seeds but " +
                    std::to_string(seed_values.size()) + " seed values");
  CUTFLOW_CHECK(!std::isnan(options.max_distance), "fast_marching_distance: max_distance is NaN");
  for (std::size_t s = 0; s < seeds.size(); ++s) {
    const int v = seeds[s];
    const double t = seed_values[s];
    CUTFLOW_CHECK(v >= 0 && v < nv, "fast_marching_distance: seed index " + std::to_string(v) +
                                        " outside [0, " + std::to_string(nv) + ")");
    CUTFLOW_CHECK(std::isfinite(t) && t >= 0.0, "fast_marching_distance: seed " +
                                                    std::to_string(v) + " has value " +
                                                    std::to_string(t) + " (need finite, >= 0)");
  }
}

/// Lowers the tentative distance of v to t if smaller (a vertex seeded twice takes the smaller).
inline void relax(Scratch& s, int v, double t) {
  if (!(t < s.dist[v])) return;
  if (s.dist[v] == kInf) s.touched.push_back(v);
  s.dist[v] = t;
  s.heap.push_or_decrease(v, t);
}

/// Marches from the relaxed seeds. On return s.known marks the accepted vertices, whose s.dist
/// are the distances; the caller reads and resets the vertices in s.touched.
void march(const MeshData& adj, Scratch& s, double max_distance) {
  std::vector<double>& dist = s.dist;
  std::vector<char>& known = s.known;
  while (!s.heap.empty()) {
    const auto [t, v] = s.heap.pop();
    if (t > max_distance) break;  // everything left is farther still
    known[v] = 1;
    // The next vertex's wedges are usually not in cache (they are read once per call): fetch
    // them while v's are processed. This alone is worth about a third of the marching time.
    if (!s.heap.empty()) {
      const int u = s.heap.top();
      for (int i = adj.wedge_offsets[u]; i < adj.wedge_offsets[u + 1]; ++i)
        prefetch(&adj.wedges[i]);
    }

    // Newly known v updates the unknown corners of its faces. A triangle update needs both
    // other corners known, so it is tried exactly when the second of them becomes known; the
    // edge update from v is always tried, and is the fallback for obtuse or degenerate faces.
    for (int idx = adj.wedge_offsets[v]; idx < adj.wedge_offsets[v + 1]; ++idx) {
      const Wedge& wedge = adj.wedges[idx];
      for (int k = 0; k < 2; ++k) {
        const int c = wedge.target[k];
        if (c < 0 || known[c]) continue;
        double tc = t + wedge.length[k];
        const int w = wedge.target[1 - k];
        if (wedge.planar[k] && known[w])
          tc = std::min(tc,
                        planar_update(wedge.length[1 - k], wedge.cx[k], wedge.cy[k], t, dist[w]));
        relax(s, c, tc);
      }
    }
  }
  s.heap.clear();
}

Eigen::VectorXd distance_from_seeds(const MeshData& adj, const std::vector<int>& seeds,
                                    const std::vector<double>& seed_values,
                                    const FastMarchingOptions& options) {
  check_march_input(adj.num_vertices, seeds, seed_values, options);
  ScratchLease lease(adj);
  Scratch& s = *lease;
  for (std::size_t i = 0; i < seeds.size(); ++i) relax(s, seeds[i], seed_values[i]);
  march(adj, s, options.max_distance);

  // Tentative values that were never accepted (beyond max_distance) are not distances.
  Eigen::VectorXd dist = Eigen::VectorXd::Constant(adj.num_vertices, kInf);
  for (int v : s.touched) {
    if (s.known[v]) dist[v] = s.dist[v];
    s.dist[v] = kInf;
    s.known[v] = 0;
  }
  s.touched.clear();
  lease.give_back();
  return dist;
}

// Redistancing (paper Sec. 6.4) of one column phi[0 .. #V) into out[0 .. #V).
void redistance_into(const MeshData& adj, const double* phi, double* out,
                     const FastMarchingOptions& options) {
  const int nv = adj.num_vertices;
  CUTFLOW_CHECK(Eigen::Map<const Eigen::VectorXd>(phi, nv).allFinite(),
                "redistance: phi has non-finite values");
  CUTFLOW_CHECK(!std::isnan(options.max_distance), "fast_marching_distance: max_distance is NaN");
  ScratchLease lease(adj);
  Scratch& s = *lease;

  // Vertices adjacent to the cut: endpoints of a face edge whose ends lie on different sides.
  // Their values are kept so the zero set does not drift (paper Sec. 6.4). In a face whose
  // corners are not all on one side every corner is such an endpoint, so it suffices to test
  // faces. The sides go in a byte per vertex first, so the scan gathers from a small array;
  // the scan only collects (into s.touched), to keep its loop tight.
  unsigned char* negative = s.negative.data();
  for (int v = 0; v < nv; ++v) negative[v] = phi[v] < 0.0;
  char* cut = s.cut.data();
  const int* face = adj.faces.data();
  const int* const faces_end = face + adj.faces.size();
  for (; face != faces_end; face += 3) {
    const int num_negative = negative[face[0]] + negative[face[1]] + negative[face[2]];
    if (num_negative == 0 || num_negative == 3) continue;
    for (int k = 0; k < 3; ++k) {
      if (cut[face[k]]) continue;
      cut[face[k]] = 1;
      s.touched.push_back(face[k]);
    }
  }
  // They are the seeds, with |φ|.
  std::vector<char> has_crossing(adj.num_components, 0);
  for (int v : s.touched) {
    has_crossing[adj.component[v]] = 1;
    s.dist[v] = std::abs(phi[v]);
    s.heap.push_or_decrease(v, s.dist[v]);
  }
  march(adj, s, options.max_distance);

  // Components reached by no seed keep φ; those with a crossing but beyond max_distance are
  // clamped to ±max_distance; then the reached vertices get their distance.
  const double d = options.max_distance;
  if (std::find(has_crossing.begin(), has_crossing.end(), 0) == has_crossing.end()) {
    for (int v = 0; v < nv; ++v) out[v] = phi[v] < 0.0 ? -d : d;
  } else {
    for (int v = 0; v < nv; ++v)
      out[v] = !has_crossing[adj.component[v]] ? phi[v] : phi[v] < 0.0 ? -d : d;
  }
  for (int v : s.touched) {
    if (cut[v])
      out[v] = phi[v];
    else if (s.known[v])
      out[v] = (phi[v] < 0.0 ? -1.0 : 1.0) * s.dist[v];
    s.dist[v] = kInf;
    s.known[v] = 0;
    cut[v] = 0;
  }
  s.touched.clear();
  lease.give_back();
}

}  // namespace

struct Redistancer::Adjacency : MeshData {};

// === Redistancer =============================================================================

Redistancer::Redistancer(const TriangleMesh& tm) : tm_(tm) {
  check_faces(tm, "redistance");
  auto adjacency = std::make_shared<Adjacency>();
  build_wedges(tm, *adjacency);
  adjacency->component = vertex_components(tm, &adjacency->num_components);
  adjacency_ = std::move(adjacency);
}

Eigen::VectorXd Redistancer::distance(const std::vector<int>& seeds,
                                      const std::vector<double>& seed_values,
                                      const FastMarchingOptions& options) const {
  return distance_from_seeds(*adjacency_, seeds, seed_values, options);
}

Eigen::VectorXd Redistancer::redistance(const Eigen::VectorXd& phi,
                                        const FastMarchingOptions& options) const {
  const int nv = tm_.num_vertices();
  CUTFLOW_CHECK(phi.size() == nv, "redistance: phi has " + std::to_string(phi.size()) +
                                      " entries, mesh has " + std::to_string(nv) + " vertices");
  Eigen::VectorXd out(nv);
  redistance_into(*adjacency_, phi.data(), out.data(), options);
  return out;
}

Eigen::MatrixXd Redistancer::redistance_columns(const Eigen::MatrixXd& phi,
                                                const std::vector<char>& columns,
                                                const FastMarchingOptions& options) const {
  CUTFLOW_CHECK(static_cast<Eigen::Index>(columns.size()) == phi.cols(),
                "redistance: column mask has the wrong size");
  const int nv = tm_.num_vertices();
  CUTFLOW_CHECK(phi.rows() == nv, "redistance: phi has " + std::to_string(phi.rows()) +
                                      " entries, mesh has " + std::to_string(nv) + " vertices");
  Eigen::MatrixXd out(phi.rows(), phi.cols());
  std::vector<int> todo;
  for (int k = 0; k < static_cast<int>(columns.size()); ++k) {
    if (columns[k])
      todo.push_back(k);
    else
      out.col(k) = phi.col(k);
  }
  // Columns are independent: spread them over the cores. Each column is computed exactly as
  // alone, so the result does not depend on the number of threads.
  parallel_for(static_cast<int>(todo.size()), [&](int i) {
    redistance_into(*adjacency_, phi.col(todo[i]).data(), out.col(todo[i]).data(), options);
  });
  return out;
}

// === One-shot functions ======================================================================

Eigen::VectorXd fast_marching_distance(const TriangleMesh& tm, const std::vector<int>& seeds,
                                       const std::vector<double>& seed_values,
                                       const FastMarchingOptions& options) {
  check_faces(tm, "fast_marching_distance");
  MeshData mesh;
  build_wedges(tm, mesh);
  return distance_from_seeds(mesh, seeds, seed_values, options);
}

Eigen::VectorXd redistance(const TriangleMesh& tm, const Eigen::VectorXd& phi,
                           const FastMarchingOptions& options) {
  CUTFLOW_CHECK(phi.size() == tm.num_vertices(),
                "redistance: phi has " + std::to_string(phi.size()) + " entries, mesh has " +
                    std::to_string(tm.num_vertices()) + " vertices");
  return Redistancer(tm).redistance(phi, options);
}

}  // namespace cutflow
