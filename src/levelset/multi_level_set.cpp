#include "cutflow/levelset/multi_level_set.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/parse_number.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/levelset/init_spec.h"
#include "cutflow/solve/linear_solver.h"

#include <Eigen/Geometry>  // cross product

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

namespace cutflow {

// === representation ==============================================================================

namespace {
// project_level_set() for two or more columns; `labels` (if given) receives each row's region,
// the column of its smallest entry, which is afterwards the row's only negative one (the others
// are at least the shift), so it equals region_labels() of the result.
void project_columns(Eigen::MatrixXd& phi, std::vector<int>* labels) {
  // Per row: the smallest value (lowest index on ties) and the smallest of the others, found
  // column by column in storage order (the same comparisons as a row-by-row scan, so the same
  // values), then every entry is shifted by their mean.
  const Eigen::Index nv = phi.rows();
  const int N = static_cast<int>(phi.cols());
  if (N == 0 || nv == 0) return;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> first(phi.col(0).data(), phi.col(0).data() + nv), second(nv, kInf);
  std::vector<int> arg(static_cast<size_t>(nv), 0);
  for (int k = 1; k < N; ++k) {
    const double* x = phi.col(k).data();
    for (Eigen::Index v = 0; v < nv; ++v) {
      if (x[v] < first[v]) {
        second[v] = first[v];
        first[v] = x[v];
        arg[v] = k;
      } else if (x[v] < second[v]) {
        second[v] = x[v];
      }
    }
  }
  std::vector<double>& shift = second;  // reused: 0.5 (smallest + second smallest)
  for (Eigen::Index v = 0; v < nv; ++v) shift[v] = 0.5 * (first[v] + second[v]);
  for (int k = 0; k < N; ++k) {
    double* x = phi.col(k).data();
    for (Eigen::Index v = 0; v < nv; ++v) x[v] -= shift[v];
  }
  // An exact tie leaves two zeros; the vertex must still belong to exactly one region.
  for (Eigen::Index v = 0; v < nv; ++v)
    if (!(phi(v, arg[v]) < 0)) phi(v, arg[v]) = -std::numeric_limits<double>::min();
  if (labels) *labels = std::move(arg);
}
}  // namespace

void project_level_set(Eigen::MatrixXd& phi) {
  if (phi.cols() == 1) {
    phi = -phi.cwiseAbs();
    return;
  }
  project_columns(phi, nullptr);
}

Eigen::MatrixXd level_set_from_labels(const TriangleMesh& tm, const std::vector<int>& labels,
                                      int num_regions) {
  const int nv = tm.num_vertices();
  CUTFLOW_CHECK(static_cast<int>(labels.size()) == nv,
                "level_set_from_labels: " + std::to_string(labels.size()) + " labels for " +
                    std::to_string(nv) + " vertices");
  CUTFLOW_CHECK(num_regions >= 1, "level_set_from_labels: need at least one region");
  for (int v = 0; v < nv; ++v)
    CUTFLOW_CHECK(labels[v] >= 0 && labels[v] < num_regions,
                  "level_set_from_labels: label " + std::to_string(labels[v]) + " of vertex " +
                      std::to_string(v) + " outside [0, " + std::to_string(num_regions) + ")");
  const Eigen::MatrixX3d len = face_edge_lengths(tm);
  const double far = std::max(len.sum(), 1.0);

  // Seeds per region: both ends of every edge whose labels differ, at half the edge length. Only
  // the two regions of the edge see a boundary there.
  constexpr double kInf = std::numeric_limits<double>::infinity();
  Eigen::MatrixXd seed(nv, num_regions);
  seed.setConstant(kInf);
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int i = tm.F(f, (c + 1) % 3), j = tm.F(f, (c + 2) % 3);  // edge opposite corner c
      if (labels[i] == labels[j]) continue;
      const double h = 0.5 * len(f, c);
      for (int r : {labels[i], labels[j]}) {
        seed(i, r) = std::min(seed(i, r), h);
        seed(j, r) = std::min(seed(j, r), h);
      }
    }
  Eigen::MatrixXd phi(nv, num_regions);
  for (int k = 0; k < num_regions; ++k) {
    std::vector<int> seeds;
    std::vector<double> values;
    for (int v = 0; v < nv; ++v)
      if (std::isfinite(seed(v, k))) seeds.push_back(v), values.push_back(seed(v, k));
    const Eigen::VectorXd d = seeds.empty() ? Eigen::VectorXd::Constant(nv, kInf)
                                            : fast_marching_distance(tm, seeds, values);
    for (int v = 0; v < nv; ++v) {
      const double dist = std::isfinite(d[v]) ? d[v] : far;
      phi(v, k) = labels[v] == k ? -dist : dist;
    }
  }
  project_level_set(phi);
  return phi;
}

Eigen::MatrixXd redistance_multi(const TriangleMesh& tm, const Eigen::MatrixXd& phi_in,
                                 const FastMarchingOptions& options) {
  CUTFLOW_CHECK(phi_in.rows() == tm.num_vertices(),
                "redistance_multi: phi has " + std::to_string(phi_in.rows()) + " rows for " +
                    std::to_string(tm.num_vertices()) + " vertices");
  return redistance_multi(Redistancer(tm), phi_in, options);
}

Eigen::MatrixXd redistance_multi(const Redistancer& redistancer, const Eigen::MatrixXd& phi_in,
                                 const FastMarchingOptions& options) {
  CUTFLOW_CHECK(phi_in.allFinite(), "redistance_multi: phi has non-finite values");
  Eigen::MatrixXd phi = phi_in;
  std::vector<int> labels;
  if (phi.cols() >= 2) {
    project_columns(phi, &labels);  // now sign(φ_k) < 0 exactly on region k
  } else {
    project_level_set(phi);
    labels = region_labels(phi);
  }
  std::vector<char> used(static_cast<size_t>(phi.cols()), 0);
  for (int l : labels) used[static_cast<size_t>(l)] = 1;
  phi = redistancer.redistance_columns(phi, used, options);
  project_level_set(phi);
  return phi;
}

IslandRemover::IslandRemover(const TriangleMesh& tm) : area_(vertex_dual_areas(tm)) {
  const int nv = tm.num_vertices();
  // Vertex adjacency in CSR form (each edge listed from both faces; duplicates are harmless).
  start_.assign(nv + 1, 0);
  nbr_.resize(6 * static_cast<std::size_t>(tm.num_faces()));
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) start_[tm.F(f, c) + 1] += 2;
  for (int v = 0; v < nv; ++v) start_[v + 1] += start_[v];
  std::vector<int> fill(start_.begin(), start_.end() - 1);
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int v = tm.F(f, c);
      nbr_[fill[v]++] = tm.F(f, (c + 1) % 3);
      nbr_[fill[v]++] = tm.F(f, (c + 2) % 3);
    }
}

int remove_small_islands(const TriangleMesh& tm, Eigen::MatrixXd& phi, double min_area) {
  return IslandRemover(tm).remove(phi, min_area);
}

int IslandRemover::remove(Eigen::MatrixXd& phi, double min_area) const {
  const int nv = static_cast<int>(area_.size());
  CUTFLOW_CHECK(phi.rows() == nv, "remove_small_islands: phi has " + std::to_string(phi.rows()) +
                                      " rows for " + std::to_string(nv) + " vertices");
  if (phi.cols() < 2 || !(min_area > 0)) return 0;
  const std::vector<int> label = region_labels(phi);
  const Eigen::VectorXd& area = area_;
  const std::vector<int>& start = start_;
  const std::vector<int>& nbr = nbr_;
  // Components of one label, each searched from its lowest vertex. Areas are non-negative, so a
  // search stops as soon as its partial sum reaches min_area (the component is no island), or
  // when it meets a vertex of a component already found to be large; its vertices are marked
  // large. Only islands are searched to the end, in the same order as a full search, so their
  // sums and the result are those of searching every component completely.
  enum : char { kUnseen = 0, kQueued = 1, kLarge = 2, kDone = 3 };
  std::vector<char> state(static_cast<size_t>(nv), kUnseen);
  std::vector<int> queue;
  int removed = 0;
  for (int s = 0; s < nv; ++s) {
    if (state[s] != kUnseen) continue;
    if (area[s] >= min_area) {  // alone already as large as an island may be
      state[s] = kLarge;
      continue;
    }
    queue.assign(1, s);
    state[s] = kQueued;
    bool touches_other = false, large = false;
    double sum = 0;
    for (std::size_t h = 0; h < queue.size() && !large; ++h) {
      const int v = queue[h];
      sum += area[v];
      if (sum >= min_area) {
        large = true;
        break;
      }
      for (int j = start[v]; j < start[v + 1]; ++j) {
        const int u = nbr[j];
        if (label[u] != label[s]) {
          touches_other = true;
        } else if (state[u] == kUnseen) {
          state[u] = kQueued, queue.push_back(u);
        } else if (state[u] == kLarge) {
          large = true;
          break;
        }
      }
    }
    for (int v : queue) state[v] = large ? kLarge : kDone;
    // A component alone on its connected component of the mesh is a whole region, not an island.
    if (large || !touches_other) continue;
    ++removed;
    const int k = label[s];
    for (int v : queue) {
      double second = std::numeric_limits<double>::infinity();
      for (int r = 0; r < phi.cols(); ++r)
        if (r != k) second = std::min(second, phi(v, r));
      // Any value above the second smallest hands v to that region; the projection below then
      // makes the row a valid Losasso row again.
      phi(v, k) = second + std::abs(second) + 1e-12;
    }
  }
  if (removed > 0) project_level_set(phi);
  return removed;
}

// === initialization ==============================================================================

namespace {

[[noreturn]] void bad_spec(const InitSpec& spec, const std::string& why) {
  throw ArgumentError(spec.name() + ": " + why);
}

// Area-weighted vertex normals (unnormalized face cross products summed, then normalized).
Eigen::MatrixX3d vertex_normals(const TriangleMesh& tm) {
  Eigen::MatrixX3d n = Eigen::MatrixX3d::Zero(tm.num_vertices(), 3);
  for (int f = 0; f < tm.num_faces(); ++f) {
    const Eigen::Vector3d a = tm.V.row(tm.F(f, 0)), b = tm.V.row(tm.F(f, 1)),
                          c = tm.V.row(tm.F(f, 2));
    const Eigen::RowVector3d fn = (b - a).cross(c - a).transpose();
    for (int k = 0; k < 3; ++k) n.row(tm.F(f, k)) += fn;
  }
  for (int v = 0; v < tm.num_vertices(); ++v) {
    const double len = n.row(v).norm();
    if (len > 0) n.row(v) /= len;
  }
  return n;
}

std::vector<int> normal_cluster_labels(const TriangleMesh& tm, int K) {
  const int nv = tm.num_vertices();
  const Eigen::MatrixX3d n = vertex_normals(tm);
  const Eigen::VectorXd area = vertex_dual_areas(tm);
  // Farthest-point sampling on the sphere: each new centre is the normal least aligned with its
  // closest centre so far.
  std::vector<Eigen::Vector3d> centre{n.row(0).transpose()};
  Eigen::VectorXd best_dot = n * centre[0];
  while (static_cast<int>(centre.size()) < K) {
    Eigen::Index far = 0;
    best_dot.minCoeff(&far);
    centre.push_back(n.row(far).transpose());
    best_dot = best_dot.cwiseMax(n * centre.back());
  }
  std::vector<int> labels(nv, 0);
  auto assign = [&] {
    for (int v = 0; v < nv; ++v) {
      int best = 0;
      double bd = -2;
      for (int k = 0; k < K; ++k) {
        const double d = n.row(v).dot(centre[k].transpose());
        if (d > bd) bd = d, best = k;
      }
      labels[v] = best;
    }
  };
  assign();
  for (int iter = 0; iter < 5; ++iter) {  // Lloyd: centre ← normalized area-weighted mean
    std::vector<Eigen::Vector3d> sum(K, Eigen::Vector3d::Zero());
    for (int v = 0; v < nv; ++v) sum[labels[v]] += area[v] * n.row(v).transpose();
    for (int k = 0; k < K; ++k)
      if (sum[k].norm() > 0) centre[k] = sum[k].normalized();  // an empty cluster keeps its centre
    assign();
  }
  // Noisy normals leave single-vertex islands whose cuts only add length: two passes of a 1-ring
  // majority vote (a vertex keeps its label on ties) remove them before the flow starts.
  std::vector<std::vector<int>> ring(nv);
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) ring[tm.F(f, c)].push_back(tm.F(f, (c + 1) % 3));
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<int> next = labels, count(K, 0);
    for (int v = 0; v < nv; ++v) {
      for (int u : ring[v]) ++count[labels[u]];
      ++count[labels[v]];
      for (int u : ring[v])
        if (count[labels[u]] > count[next[v]]) next[v] = labels[u];
      for (int u : ring[v]) count[labels[u]] = 0;
      count[labels[v]] = 0;
    }
    labels.swap(next);
  }
  return labels;
}

std::vector<int> random_voronoi_labels(const TriangleMesh& tm, int K, unsigned seed) {
  const int nv = tm.num_vertices();
  std::mt19937 rng(seed);
  std::vector<int> seeds;
  std::vector<char> taken(nv, 0);
  while (static_cast<int>(seeds.size()) < K) {
    const int v = static_cast<int>(rng() % static_cast<unsigned>(nv));  // portable, unlike
    if (!taken[v]) taken[v] = 1, seeds.push_back(v);                    // uniform_int_distribution
  }
  std::vector<int> labels(nv, 0);
  Eigen::VectorXd best = Eigen::VectorXd::Constant(nv, std::numeric_limits<double>::infinity());
  for (int k = 0; k < K; ++k) {
    const Eigen::VectorXd d = fast_marching_distance(tm, {seeds[k]}, {0.0});
    for (int v = 0; v < nv; ++v)
      if (d[v] < best[v]) best[v] = d[v], labels[v] = k;
  }
  return labels;
}

std::vector<int> mean_curvature_labels(const TriangleMesh& tm, int K) {
  const int nv = tm.num_vertices();
  const SparseMatrix L = cotan_laplacian(tm);
  const SparseMatrix W = vertex_mass_matrix(tm);
  const Eigen::VectorXd area = vertex_dual_areas(tm);
  const Eigen::MatrixX3d n = vertex_normals(tm);
  const Eigen::MatrixX3d LX = L * tm.V;  // ≈ 2H n 𝒜 with the PSD Laplacian
  Eigen::VectorXd H0(nv);
  for (int v = 0; v < nv; ++v) H0[v] = area[v] > 0 ? LX.row(v).dot(n.row(v)) / (2 * area[v]) : 0;
  const double h = mean_edge_length(tm);
  PositiveDefiniteSolver solver;
  solver.set_context("meancurv init smoothing");
  solver.compute(SparseMatrix(W + 25.0 * h * h * L));
  const Eigen::VectorXd H = solver.solve(Eigen::VectorXd(W * H0));
  std::vector<int> order(nv);
  for (int v = 0; v < nv; ++v) order[v] = v;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return H[a] < H[b]; });
  std::vector<int> labels(nv);
  for (int r = 0; r < nv; ++r)
    labels[order[r]] = static_cast<int>(static_cast<long long>(r) * K / nv);
  return labels;
}

std::vector<int> patch_labels(const TriangleMesh& tm, const Eigen::Vector3d& x, double R) {
  Eigen::Index centre = 0;
  (tm.V.rowwise() - x.transpose()).rowwise().squaredNorm().minCoeff(&centre);
  const Eigen::VectorXd d = fast_marching_distance(tm, {static_cast<int>(centre)}, {0.0});
  std::vector<int> labels(tm.num_vertices());
  for (int v = 0; v < tm.num_vertices(); ++v) labels[v] = d[v] <= R ? 0 : 1;
  return labels;
}

std::vector<int> file_labels(const TriangleMesh& tm, const InitSpec& spec, int* num_regions) {
  std::ifstream in(spec.file);
  if (!in) throw IoError(spec.name() + ": cannot open it");
  std::vector<int> values;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const auto b = line.find_first_not_of(" \t\r");
    if (b == std::string::npos) continue;  // blank lines are ignored
    const auto e = line.find_last_not_of(" \t\r");
    const std::string item = line.substr(b, e - b + 1);
    const auto x = parse_integer(item);
    if (!x) bad_spec(spec, "line " + std::to_string(lineno) + ": '" + item + "' is not an integer");
    if (*x < 0 || *x > 255)
      bad_spec(spec, "label " + item + " on line " + std::to_string(lineno) + " outside [0, 255]");
    values.push_back(static_cast<int>(*x));
  }
  const int nv = tm.num_vertices(), nf = tm.num_faces();
  std::vector<int> labels;
  if (static_cast<int>(values.size()) == nv) {
    labels = values;
  } else if (static_cast<int>(values.size()) == nf) {
    const int N = *std::max_element(values.begin(), values.end()) + 1;
    std::vector<int> count(static_cast<size_t>(nv) * N, 0);
    for (int f = 0; f < nf; ++f)
      for (int c = 0; c < 3; ++c) ++count[static_cast<size_t>(tm.F(f, c)) * N + values[f]];
    labels.assign(nv, 0);
    for (int v = 0; v < nv; ++v)
      for (int k = 1; k < N; ++k)
        if (count[static_cast<size_t>(v) * N + k] > count[static_cast<size_t>(v) * N + labels[v]])
          labels[v] = k;
  } else {
    bad_spec(spec, std::to_string(values.size()) + " labels, but the mesh has " +
                       std::to_string(nv) + " vertices and " + std::to_string(nf) + " faces");
  }
  *num_regions = *std::max_element(labels.begin(), labels.end()) + 1;
  return labels;
}

}  // namespace

Eigen::MatrixXd two_region_level_sets(const Eigen::VectorXd& phi) {
  Eigen::MatrixXd out(phi.size(), 2);
  out << phi, -phi;
  return out;
}

Eigen::MatrixXd initial_multi_level_set(const TriangleMesh& tm, const std::string& text) {
  const InitSpec spec = parse_init_spec(text);
  if (tm.num_vertices() < 2 || tm.num_faces() < 1) bad_spec(spec, "the mesh is empty");
  if (!spec.multi_region()) bad_spec(spec, "starts the two-region flow, not region labels");
  if (spec.regions > tm.num_vertices())
    bad_spec(spec, "the region count must be at most the mesh's " +
                       std::to_string(tm.num_vertices()) + " vertices");
  const int K = spec.regions;
  std::vector<int> labels;
  int N = K;
  switch (spec.kind) {
    case InitSpec::Kind::Normals:
      labels = normal_cluster_labels(tm, K);
      break;
    case InitSpec::Kind::MeanCurvature:
      labels = mean_curvature_labels(tm, K);
      break;
    case InitSpec::Kind::Random:
      labels = random_voronoi_labels(tm, K, spec.seed);
      break;
    case InitSpec::Kind::Patch: {
      const auto& x = spec.numbers;
      N = 2;
      labels = patch_labels(tm, Eigen::Vector3d(x[0], x[1], x[2]), x[3]);
      break;
    }
    default:
      labels = file_labels(tm, spec, &N);
      break;  // Labels
  }
  return level_set_from_labels(tm, labels, N);
}

}  // namespace cutflow
