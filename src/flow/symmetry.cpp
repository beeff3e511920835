#include "cutflow/flow/symmetry.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/parse_number.h"
#include "cutflow/core/types.h"
#include "cutflow/geometry/closest_point.h"
#include "cutflow/geometry/operators.h"

#include <CGAL/AABB_segment_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <sstream>

namespace cutflow {

namespace {

[[noreturn]] void bad_spec(const std::string& spec, const std::string& why) {
  throw ArgumentError("symmetry (--symmetry) '" + spec + "' " + why);
}

bool parse_numbers(const std::string& list, std::vector<double>& out) {
  out.clear();
  for (const std::string& t : split(list, ',')) {
    const auto x = parse_double(t);
    if (!x || !std::isfinite(*x)) return false;
    out.push_back(*x);
  }
  return true;
}

const char* kSpecs = "must be auto, plane:NX,NY,NZ,D or rotation:AX,AY,AZ,K";

// Parses a given (not auto) spec into a transform without a mesh (rotation point unset).
SymmetryTransform parse_given(const std::string& spec) {
  SymmetryTransform t;
  std::vector<double> x;
  if (spec.rfind("plane:", 0) == 0) {
    if (!parse_numbers(spec.substr(6), x) || x.size() != 4) bad_spec(spec, kSpecs);
    const Eigen::Vector3d n(x[0], x[1], x[2]);
    if (!(n.norm() > 0)) bad_spec(spec, "needs a nonzero normal");
    t.reflection = true;
    t.normal = n / n.norm();
    t.offset = x[3] / n.norm();
    return t;
  }
  if (spec.rfind("rotation:", 0) == 0) {
    if (!parse_numbers(spec.substr(9), x) || x.size() != 4) bad_spec(spec, kSpecs);
    const Eigen::Vector3d a(x[0], x[1], x[2]);
    if (!(a.norm() > 0)) bad_spec(spec, "needs a nonzero axis");
    if (x[3] != std::floor(x[3]) || x[3] < 2 || x[3] > 64)
      bad_spec(spec, "needs K an integer in 2 ... 64");
    t.reflection = false;
    t.axis = a / a.norm();
    t.k = static_cast<int>(x[3]);
    return t;
  }
  bad_spec(spec, kSpecs);
}

double mean_edge(const TriangleMesh& tm) {
  double sum = 0;
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int c = 0; c < 3; ++c)
      sum += (tm.V.row(tm.F(f, c)) - tm.V.row(tm.F(f, (c + 1) % 3))).norm();
  return sum / (3.0 * std::max(1, tm.num_faces()));
}

Eigen::VectorXd vertex_areas(const TriangleMesh& tm) {
  Eigen::VectorXd a = Eigen::VectorXd::Zero(tm.num_vertices());
  const Eigen::VectorXd fa = face_areas(tm);
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) a[tm.F(f, c)] += fa[f] / 3;
  return a;
}

Eigen::Vector3d area_centroid(const TriangleMesh& tm) {
  const Eigen::VectorXd a = vertex_areas(tm);
  return (tm.V.transpose() * a) / a.sum();
}

Eigen::Vector3d apply_map(const Eigen::Matrix<double, 3, 4>& g, const Eigen::Vector3d& x) {
  return g.leftCols<3>() * x + g.col(3);
}

// At most `cap` vertex indices, evenly strided.
std::vector<int> sample_vertices(int n, int cap) {
  std::vector<int> idx;
  const int stride = std::max(1, n / cap);
  for (int i = 0; i < n; i += stride) idx.push_back(i);
  return idx;
}

// The 95th percentile (as the cut's residual) of the distance from g(x_i) to the surface over
// the sampled vertices and the maps, in mean edge lengths h. A mean would forgive a part that
// does not match (hand.off's best plane: mean 0.63, 95th percentile 1.69), a maximum one bad
// vertex.
double residual_on(const ClosestPointTree& tree, const TriangleMesh& tm, const SymmetryTransform& t,
                   double h, const std::vector<int>& idx) {
  std::vector<double> dist;
  for (const auto& g : t.maps())
    for (int i : idx) dist.push_back(tree.closest(apply_map(g, tm.V.row(i).transpose())).distance);
  if (dist.empty()) return 0;
  const size_t k = static_cast<size_t>(0.95 * static_cast<double>(dist.size() - 1));
  std::nth_element(dist.begin(), dist.begin() + k, dist.end());
  return dist[k] / h;
}

}  // namespace

std::vector<Eigen::Matrix<double, 3, 4>> SymmetryTransform::maps() const {
  std::vector<Eigen::Matrix<double, 3, 4>> out;
  if (reflection) {
    Eigen::Matrix<double, 3, 4> g;
    g.leftCols<3>() = Eigen::Matrix3d::Identity() - 2 * normal * normal.transpose();
    g.col(3) = 2 * offset * normal;
    out.push_back(g);
    return out;
  }
  for (int j = 1; j < k; ++j) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(2 * M_PI * j / k, axis).toRotationMatrix();
    Eigen::Matrix<double, 3, 4> g;
    g.leftCols<3>() = R;
    g.col(3) = point - R * point;
    out.push_back(g);
  }
  return out;
}

std::string SymmetryTransform::spec() const {
  std::ostringstream os;
  os << std::setprecision(17);
  if (reflection)
    os << "plane:" << normal.x() << "," << normal.y() << "," << normal.z() << "," << offset;
  else
    os << "rotation:" << axis.x() << "," << axis.y() << "," << axis.z() << "," << k;
  return os.str();
}

void check_symmetry_spec(const std::string& spec) {
  if (spec.empty() || spec == "auto") return;
  parse_given(spec);
}

double surface_residual(const TriangleMesh& tm, const SymmetryTransform& t) {
  const ClosestPointTree tree(tm);
  return residual_on(tree, tm, t, mean_edge(tm), sample_vertices(tm.num_vertices(), 20000));
}

SymmetryTransform detect_reflection_plane(const TriangleMesh& tm) {
  const ClosestPointTree tree(tm);
  const double h = mean_edge(tm);
  const Eigen::Vector3d c = area_centroid(tm);
  const Eigen::VectorXd a = vertex_areas(tm);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int i = 0; i < tm.num_vertices(); ++i) {
    const Eigen::Vector3d d = tm.V.row(i).transpose() - c;
    cov += a[i] * d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const std::vector<int> fit = sample_vertices(tm.num_vertices(), 4000);
  const std::vector<int> score = sample_vertices(tm.num_vertices(), 20000);
  SymmetryTransform best;
  best.residual = std::numeric_limits<double>::infinity();
  for (int axis = 0; axis < 3; ++axis) {
    SymmetryTransform t;
    t.normal = eig.eigenvectors().col(axis).normalized();
    t.offset = t.normal.dot(c);
    t.residual = residual_on(tree, tm, t, h, score);  // the candidate as is, in case ICP drifts
    if (t.residual < best.residual) best = t;
    // ICP: pair each vertex with the surface point nearest its mirror image, refit the plane
    // to the pairs (normal: principal direction of p − m, offset: the midpoints), repeat.
    for (int it = 0; it < 30; ++it) {
      const auto g = t.maps().front();
      std::vector<Eigen::Vector3d> diff, mid;
      std::vector<double> err;
      for (int i : fit) {
        const Eigen::Vector3d p = tm.V.row(i).transpose(), q = apply_map(g, p);
        const SurfacePoint m = tree.closest(q);
        diff.push_back(p - m.position);
        mid.push_back(0.5 * (p + m.position));
        err.push_back(m.distance);
      }
      std::vector<double> sorted = err;
      std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
      const double cutoff = 3 * sorted[sorted.size() / 2] + 1e-12 * h;  // drop mismatched pairs
      Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
      for (size_t k = 0; k < diff.size(); ++k)
        if (err[k] <= cutoff) S += diff[k] * diff[k].transpose();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> e(S);
      Eigen::Vector3d n = e.eigenvectors().col(2).normalized();
      if (n.dot(t.normal) < 0) n = -n;
      double d = 0;
      int used = 0;
      for (size_t k = 0; k < mid.size(); ++k)
        if (err[k] <= cutoff) d += n.dot(mid[k]), ++used;
      if (used == 0 || !n.allFinite()) break;
      d /= used;
      const bool settled = (n - t.normal).norm() < 1e-7 && std::abs(d - t.offset) < 1e-7 * h;
      t.normal = n;
      t.offset = d;
      if (settled) break;
    }
    t.residual = residual_on(tree, tm, t, h, score);
    if (t.residual < best.residual) best = t;
  }
  return best;
}

SymmetryTransform symmetry_transform(const std::string& spec, const TriangleMesh& tm,
                                     double tolerance) {
  if (spec == "auto") {
    SymmetryTransform t = detect_reflection_plane(tm);
    if (!(t.residual <= tolerance)) {
      char buf[300];
      std::snprintf(buf, sizeof buf,
                    "symmetry (--symmetry) auto: no mirror plane within %g mean edge lengths "
                    "(best: %s, residual %.3g; --symmetry-tolerance raises the limit)",
                    tolerance, t.spec().c_str(), t.residual);
      throw InvalidInputError(buf);
    }
    return t;
  }
  SymmetryTransform t = parse_given(spec);
  if (!t.reflection) t.point = area_centroid(tm);
  t.residual = surface_residual(tm, t);
  return t;
}

double cut_residual(const std::vector<Eigen::MatrixX3d>& polylines, const SymmetryTransform& t,
                    double mean_edge) {
  using Segments = std::vector<Kernel::Segment_3>;
  using Primitive = CGAL::AABB_segment_primitive<Kernel, Segments::const_iterator>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;
  Segments segments;
  std::vector<Eigen::Vector3d> samples;
  for (const auto& line : polylines)
    for (Eigen::Index k = 0; k + 1 < line.rows(); ++k) {
      const Eigen::Vector3d a = line.row(k), b = line.row(k + 1);
      if ((b - a).norm() == 0) continue;
      segments.emplace_back(Point3(a.x(), a.y(), a.z()), Point3(b.x(), b.y(), b.z()));
      const int n = std::max(1, static_cast<int>(std::ceil(4 * (b - a).norm() / mean_edge)));
      for (int s = 0; s < n; ++s) samples.push_back(a + (s + 0.5) / n * (b - a));
    }
  if (segments.empty()) return 0;
  Tree tree(segments.cbegin(), segments.cend());
  tree.accelerate_distance_queries();
  std::vector<double> dist;
  for (const auto& g : t.maps())
    for (const auto& p : samples) {
      const Eigen::Vector3d q = apply_map(g, p);
      dist.push_back(std::sqrt(tree.squared_distance(Point3(q.x(), q.y(), q.z()))));
    }
  const size_t k = static_cast<size_t>(0.95 * static_cast<double>(dist.size() - 1));
  std::nth_element(dist.begin(), dist.begin() + k, dist.end());
  return dist[k] / mean_edge;
}

LevelSetSymmetrizer::LevelSetSymmetrizer(const TriangleMesh& tm, const SymmetryTransform& t)
    : area_(vertex_areas(tm)) {
  const ClosestPointTree tree(tm);
  const int n = tm.num_vertices();
  for (const auto& g : t.maps()) {
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(3 * static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) {
      const SurfacePoint s = tree.closest(apply_map(g, tm.V.row(i).transpose()));
      for (int c = 0; c < 3; ++c)
        if (s.bary[c] > 0) trip.emplace_back(i, tm.F(s.face, c), s.bary[c]);
    }
    SparseMatrix S(n, n);
    S.setFromTriplets(trip.begin(), trip.end());
    images_.push_back(std::move(S));
  }
  perms_.assign(images_.size(), std::vector<int>{0});
}

void LevelSetSymmetrizer::choose_permutations(const Eigen::MatrixXd& phi) {
  const int N = static_cast<int>(phi.cols()), n = static_cast<int>(phi.rows());
  CUTFLOW_CHECK(n == area_.size(), "symmetry: level set size mismatch");
  perms_.clear();
  for (const SparseMatrix& S : images_) {
    const Eigen::MatrixXd img = S * phi;
    if (N == 1) {  // two regions: keep (φ∘g ≈ φ) or swap (φ∘g ≈ −φ) the sides
      const double corr = (area_.array() * phi.col(0).array() * img.col(0).array()).sum();
      perms_.push_back({corr >= 0 ? 0 : 1});
      continue;
    }
    // Region a at x_i, region b at g(x_i): g maps a to b. Greedy assignment on the overlap.
    Eigen::MatrixXd overlap = Eigen::MatrixXd::Zero(N, N);
    for (int i = 0; i < n; ++i) {
      Eigen::Index a = 0, b = 0;
      phi.row(i).minCoeff(&a);
      img.row(i).minCoeff(&b);
      overlap(a, b) += area_[i];
    }
    std::vector<int> perm(N, -1);
    std::vector<char> taken(N, 0);
    for (int step = 0; step < N; ++step) {
      double best = -1;
      int ba = -1, bb = -1;
      for (int a = 0; a < N; ++a)
        for (int b = 0; b < N; ++b)
          if (perm[a] < 0 && !taken[b] && overlap(a, b) > best)
            best = overlap(a, b), ba = a, bb = b;
      perm[ba] = bb;
      taken[bb] = 1;
    }
    perms_.push_back(perm);
  }
}

void LevelSetSymmetrizer::apply(Eigen::MatrixXd& phi) const {
  const int N = static_cast<int>(phi.cols());
  Eigen::MatrixXd sum = phi;
  for (size_t j = 0; j < images_.size(); ++j) {
    const Eigen::MatrixXd img = images_[j] * phi;
    if (N == 1) {
      sum.col(0) += perms_[j][0] == 1 ? Eigen::VectorXd(-img.col(0)) : Eigen::VectorXd(img.col(0));
      continue;
    }
    CUTFLOW_CHECK(static_cast<int>(perms_[j].size()) == N, "symmetry: permutations not chosen");
    for (int a = 0; a < N; ++a) sum.col(a) += img.col(perms_[j][a]);  // φ_a(x) = φ_π(a)(g x)
  }
  phi = sum / static_cast<double>(images_.size() + 1);
}

void LevelSetSymmetrizer::apply(Eigen::VectorXd& phi) const {
  Eigen::MatrixXd m = phi;
  apply(m);
  phi = m.col(0);
}

}  // namespace cutflow
